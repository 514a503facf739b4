//! End-to-end tests of `cvdt mesh` on TetGen `.poly` input through the built binary: quadrilateral
//! and holed facets are triangulated, meshed, and the tetrahedra fill the enclosed volume with
//! the facet markers on the boundary; a defective facet is bad input (exit 1) named by file,
//! facet and line.

use std::collections::BTreeMap;

use cvdt_io::VolumeMesh;

mod common;
use common::*;

/// A unit cube as a `.poly`: 1-based points, six outward quadrilaterals with markers 1..6.
const CUBE: &str = "# unit cube\n8 3 0 0\n\
1 0 0 0\n2 1 0 0\n3 1 1 0\n4 0 1 0\n5 0 0 1\n6 1 0 1\n7 1 1 1\n8 0 1 1\n\
6 1\n\
1 0 1\n4 1 4 3 2\n1 0 2\n4 5 6 7 8\n1 0 3\n4 1 2 6 5\n\
1 0 4\n4 2 3 7 6\n1 0 5\n4 3 4 8 7\n1 0 6\n4 4 1 5 8\n\
0\n";

/// A unit cube with a square tunnel along z (0.5 × 0.5): top and bottom are facets with a hole.
fn tunnel() -> String {
    let sq = |lo: f64, hi: f64| [[lo, lo], [hi, lo], [hi, hi], [lo, hi]];
    let mut src = "16 3 0 0\n".to_string();
    let mut k = 0;
    for z in [0.0, 1.0] {
        for [x, y] in sq(0.0, 1.0).into_iter().chain(sq(0.25, 0.75)) {
            src += &format!("{k} {x} {y} {z}\n");
            k += 1;
        }
    }
    // Points 0-3 / 8-11 outer, 4-7 / 12-15 tunnel; bottom 1, top 2, sides 3, tunnel walls 4.
    src += "10 1\n2 1 1\n4 0 3 2 1\n4 4 5 6 7\n0 0.5 0.5 0\n2 1 2\n4 8 9 10 11\n4 12 13 14 15\n0 0.5 0.5 1\n";
    for i in 0..4 {
        let j = (i + 1) % 4;
        src += &format!("1 0 3\n4 {i} {j} {} {}\n", j + 8, i + 8);
        src += &format!("1 0 4\n4 {} {} {} {}\n", i + 4, i + 12, j + 12, j + 4);
    }
    src + "0\n"
}

/// Meshes `name` (holding `text`) in a temporary folder with H = 0.3 and reads the output.
fn mesh(name: &str, text: &str) -> VolumeMesh {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join(name);
    std::fs::write(&input, text).unwrap();
    let out = dir.path().join("out.mesh");
    let o = cvdt(&["mesh", s(&input), "--size", "0.3", "--quiet", "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    cvdt_io::read_volume(&out).unwrap()
}

/// Total tetrahedron volume (every tetrahedron positively oriented) and boundary area per ref.
fn measure(m: &VolumeMesh) -> (f64, BTreeMap<i32, f64>) {
    let p = |v: u32| m.points[v as usize];
    let mut volume = 0.0;
    for t in &m.tets {
        let [a, b, c, d] = t.map(p);
        let v = (b - a).dot((c - a).cross(d - a)) / 6.0;
        assert!(v > 0.0, "inverted tetrahedron {t:?}");
        volume += v;
    }
    let mut areas = BTreeMap::new();
    for (t, r) in m.triangles.iter().zip(&m.tri_refs) {
        let [a, b, c] = t.map(p);
        *areas.entry(*r).or_insert(0.0) += (b - a).cross(c - a).length() / 2.0;
    }
    (volume, areas)
}

#[test]
fn cube_poly_meshes_to_unit_volume() {
    let m = mesh("cube.poly", CUBE);
    assert!(m.tets.len() > 12, "{} tetrahedra", m.tets.len());
    let (volume, areas) = measure(&m);
    assert!((volume - 1.0).abs() < 1e-9, "volume {volume}");
    // Each facet marker tags exactly its unit face.
    assert_eq!(areas.keys().copied().collect::<Vec<_>>(), [1, 2, 3, 4, 5, 6]);
    for (r, a) in areas {
        assert!((a - 1.0).abs() < 1e-9, "face {r}: area {a}");
    }
}

#[test]
fn holed_facets_mesh_around_the_tunnel() {
    let (volume, areas) = measure(&mesh("tunnel.poly", &tunnel()));
    assert!((volume - 0.75).abs() < 1e-9, "volume {volume}");
    let want = [(1, 0.75), (2, 0.75), (3, 4.0), (4, 2.0)];
    assert_eq!(areas.len(), want.len(), "{areas:?}");
    for (r, a) in want {
        assert!((areas[&r] - a).abs() < 1e-9, "ref {r}: {areas:?}");
    }
}

#[test]
fn non_planar_facet_is_bad_input_naming_facet_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("bent.poly");
    std::fs::write(&input, CUBE.replace("7 1 1 1\n", "7 1 1 1.2\n")).unwrap();
    let out = dir.path().join("out.mesh");
    let o = cvdt(&["mesh", s(&input), "--size", "0.3", "--quiet", "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    let want = format!(
        "{}: not a valid TetGen .poly file: facet 2 (line 15): polygon 1 is not planar",
        input.display()
    );
    assert!(err.contains(&want), "{err}");
    assert!(!out.exists());
}
