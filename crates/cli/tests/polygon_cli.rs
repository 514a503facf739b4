//! End-to-end tests of `cvdt mesh` on OBJ and OFF files with polygon faces,
//! which are split into triangles before the surface is checked: a defect
//! is named by the file, the face (counted from 1) and its line, and the
//! vertices as the format numbers them (OBJ from 1, OFF from 0), never by
//! the split triangles' ids; exit status 1 and nothing written. Medit
//! surfaces likewise: triangles and vertices from 1, with lines.

use std::path::Path;

mod common;
use common::*;

/// The unit cube's corners, OBJ vertices 1..8 (OFF 0..7).
const CORNERS: [&str; 8] = [
    "0 0 0", "1 0 0", "1 1 0", "0 1 0", "0 0 1", "1 0 1", "1 1 1", "0 1 1",
];

/// The cube's six outward quadrilaterals, 0-based; the fifth reversed when
/// `flip` (its edges then run the same way as its neighbours').
fn quads(flip: bool) -> Vec<[usize; 4]> {
    let mut q = vec![
        [0, 3, 2, 1],
        [4, 5, 6, 7],
        [0, 1, 5, 4],
        [1, 2, 6, 5],
        [2, 3, 7, 6],
        [3, 0, 4, 7],
    ];
    if flip {
        q[4].reverse();
    }
    q
}

fn obj(flip: bool) -> String {
    let mut t = String::from("# a cube of quadrilaterals\n");
    for c in CORNERS {
        t += &format!("v {c}\n");
    }
    t += "g cube\n";
    for q in quads(flip) {
        t += &format!("f {} {} {} {}\n", q[0] + 1, q[1] + 1, q[2] + 1, q[3] + 1);
    }
    t
}

fn off(flip: bool) -> String {
    let mut t = String::from("OFF\n8 6 0\n");
    for c in CORNERS {
        t += &format!("{c}\n");
    }
    t += "# faces\n";
    for q in quads(flip) {
        t += &format!("4 {} {} {} {}\n", q[0], q[1], q[2], q[3]);
    }
    t
}

/// Runs `cvdt mesh FILE -o out.mesh` and returns its error message, after
/// checking the exit status and that nothing was written.
fn mesh_error(dir: &Path, input: &Path) -> String {
    let out = dir.join("out.mesh");
    let o = cvdt(&["mesh", s(input), "--size", "0.3", "--quiet", "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(!out.exists(), "nothing is written on bad input");
    stderr(&o)
}

#[test]
fn the_good_cubes_mesh() {
    let dir = tempfile::tempdir().unwrap();
    for (name, text) in [("cube.obj", obj(false)), ("cube.off", off(false))] {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        let o = cvdt(&["mesh", s(&p), "--size", "0.3", "--quiet"]);
        assert_eq!(o.status.code(), Some(0), "{name}: {}", stderr(&o));
    }
}

/// The reversed fifth quadrilateral (file line 15 in OBJ, 16 in OFF) is
/// named as such, with the shared edge in the file's vertex numbers; the
/// messages named the split triangles' ids ("triangles 0 and 9") and
/// counted OBJ vertices from 0.
#[test]
fn a_reversed_polygon_is_named_by_face_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let at = "(at [[0.0, 1.0, 0.0], [1.0, 1.0, 0.0]])";
    let p = dir.path().join("flip.obj");
    std::fs::write(&p, obj(true)).unwrap();
    assert_eq!(
        mesh_error(dir.path(), &p),
        format!(
            "cvdt: error: {}: invalid surface (faces count from 1 in file order, vertices from 1 as OBJ numbers \
             them): face 1 (line 11) and face 5 (line 15) both traverse edge [4, 3] {at} from 4 to 3: inconsistent \
             orientation (flip one of them)\n",
            p.display()
        )
    );
    let p = dir.path().join("flip.off");
    std::fs::write(&p, off(true)).unwrap();
    assert_eq!(
        mesh_error(dir.path(), &p),
        format!(
            "cvdt: error: {}: invalid surface (faces count from 1 in file order, vertices from 0 as OFF numbers \
             them): face 1 (line 12) and face 5 (line 16) both traverse edge [3, 2] {at} from 3 to 2: inconsistent \
             orientation (flip one of them)\n",
            p.display()
        )
    );
}

/// Through a `.ron` case, the message names the OFF file the case names,
/// in that file's terms.
#[test]
fn a_case_names_its_polygon_surface_in_its_terms() {
    let dir = tempfile::tempdir().unwrap();
    let surface = dir.path().join("flip.off");
    std::fs::write(&surface, off(true)).unwrap();
    let case = dir.path().join("flip.ron");
    std::fs::write(
        &case,
        "Case(surface: \"flip.off\", config: (sizing: Some(Constant(0.3))))\n",
    )
    .unwrap();
    let err = mesh_error(dir.path(), &case);
    assert!(
        err.starts_with(&format!(
            "cvdt: error: {} (the surface of {}): invalid surface (faces count from 1 in file order, vertices \
             from 0 as OFF numbers them): face 1 (line 12) and face 5 (line 16) both traverse edge [3, 2]",
            surface.display(),
            case.display()
        )),
        "{err}"
    );
}

/// A Medit `.mesh` surface with a reversed triangle: named by its number
/// (from 1, as Medit counts) and line, with the vertices as Medit numbers
/// them (from 1).
#[test]
fn a_reversed_medit_triangle_is_named_by_number_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("MeshVersionFormatted 2\nDimension 3\nVertices\n8\n");
    for c in CORNERS {
        text += &format!("{c} 0\n");
    }
    text += "Triangles\n12\n";
    for q in quads(true) {
        text += &format!("{} {} {} 1\n", q[0] + 1, q[1] + 1, q[2] + 1);
        text += &format!("{} {} {} 1\n", q[0] + 1, q[2] + 1, q[3] + 1);
    }
    text += "End\n";
    let p = dir.path().join("flip.mesh");
    std::fs::write(&p, text).unwrap();
    let err = mesh_error(dir.path(), &p);
    // Triangle k (from 1) is on line 14 + k; 10 is the reversed fifth
    // quadrilateral's second, against triangle 1 along the cube's edge.
    let at = "(at [[0.0, 1.0, 0.0], [1.0, 1.0, 0.0]])";
    assert_eq!(
        err,
        format!(
            "cvdt: error: {}: invalid surface (triangles count from 1 in file order, vertices from 1 as Medit \
             numbers them): triangle 1 (line 15) and triangle 10 (line 24) both traverse edge [4, 3] {at} from 4 \
             to 3: inconsistent orientation (flip one of them)\n",
            p.display()
        )
    );
}

/// The cube as a Medit surface of quadrilaterals, `flip` reversing the
/// fifth, and without the final `End` (which many writers leave out).
fn medit_quads(flip: bool) -> String {
    let mut text = String::from("MeshVersionFormatted 2\nDimension 3\nVertices\n8\n");
    for c in CORNERS {
        text += &format!("{c} 0\n");
    }
    text += "Quadrilaterals\n6\n";
    for (k, q) in quads(flip).iter().enumerate() {
        text += &format!("{} {} {} {} {}\n", q[0] + 1, q[1] + 1, q[2] + 1, q[3] + 1, k + 1);
    }
    text
}

/// A Medit `Quadrilaterals` section used to be skipped, and the cube of
/// quadrilaterals refused as "the surface has no triangles" (and a file
/// without `End` as cut short): each quadrilateral is now two triangles
/// with its reference, meshed like the OBJ cube, and a defect is named by
/// the quadrilateral and its line.
#[test]
fn medit_quadrilaterals_are_meshed_and_named() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("quads.mesh");
    std::fs::write(&p, medit_quads(false)).unwrap();
    let out = dir.path().join("out.mesh");
    let o = cvdt(&["mesh", s(&p), "--size", "0.3", "--quiet", "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let m = cvdt_io::read_volume(&out).unwrap();
    let volume: f64 = m
        .tets
        .iter()
        .map(|t| {
            let [a, b, c, d] = t.map(|v| m.points[v as usize]);
            (b - a).dot((c - a).cross(d - a)) / 6.0
        })
        .sum();
    assert!((volume - 1.0).abs() < 1e-12, "{volume}");
    let mut refs = m.tri_refs.clone();
    refs.sort_unstable();
    refs.dedup();
    assert_eq!(refs, [1, 2, 3, 4, 5, 6]);
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("flip.mesh");
    std::fs::write(&p, medit_quads(true)).unwrap();
    let err = mesh_error(dir.path(), &p);
    assert!(
        err.contains(
            "invalid surface (triangles and quadrilaterals count from 1 in file order, vertices from 1 as Medit \
             numbers them): quadrilateral 1 (line 15) and quadrilateral 5 (line 19) both traverse edge [4, 3]"
        ),
        "{err}"
    );
}
