//! End-to-end tests of `cvdt mesh` on TetGen `.poly` input through the built binary: quadrilateral
//! and holed facets are triangulated, meshed, and the tetrahedra fill the enclosed volume with
//! the facet markers on the boundary; volume hole points make cavities, facets may be listed in
//! any order; a defective facet is bad input (exit 1) named by file, facet and line.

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

/// The unit cube holding the cube [0.25, 0.75]³ as a `.poly`: outer facets
/// marked 1, inner 2, each listed outwards unless `flip` names it (TetGen
/// ignores the order of a facet's corners), then `tail` (parts 3 and 4).
fn nested_poly(flip: &[usize], tail: &str) -> String {
    let mut src = "16 3 0 0\n".to_string();
    let quads = [
        [0, 3, 2, 1],
        [4, 5, 6, 7],
        [0, 1, 5, 4],
        [1, 2, 6, 5],
        [2, 3, 7, 6],
        [3, 0, 4, 7],
    ];
    let mut k = 0;
    for (lo, hi) in [(0.0, 1.0), (0.25, 0.75)] {
        for z in [lo, hi] {
            for (x, y) in [(lo, lo), (hi, lo), (hi, hi), (lo, hi)] {
                src += &format!("{k} {x} {y} {z}\n");
                k += 1;
            }
        }
    }
    src += "12 1\n";
    for f in 0..12 {
        let mut q = quads[f % 6].map(|v| v + 8 * (f / 6));
        if flip.contains(&f) {
            q.reverse();
        }
        src += &format!("1 0 {}\n4 {} {} {} {}\n", 1 + f / 6, q[0], q[1], q[2], q[3]);
    }
    src + tail
}

/// Tetrahedron volume per reference (region).
fn region_volumes(m: &VolumeMesh) -> BTreeMap<i32, f64> {
    let mut v = BTreeMap::new();
    for (t, r) in m.tets.iter().zip(&m.tet_refs) {
        let [a, b, c, d] = t.map(|v| m.points[v as usize]);
        *v.entry(*r).or_insert(0.0) += (b - a).dot((c - a).cross(d - a)) / 6.0;
    }
    v
}

/// A volume hole point at the centre makes the inner cube a cavity, as in
/// TetGen (it used to be ignored and the cavity filled as an inclusion),
/// whatever the order of the facets' corners (disagreeing orders used to be
/// refused); without it the inner cube is material, its own region.
#[test]
fn volume_holes_make_cavities_and_facet_order_is_free() {
    for flip in [&[][..], &[1, 4, 7, 8, 11]] {
        let m = mesh("hole.poly", &nested_poly(flip, "1\n1 0.5 0.5 0.5\n"));
        let v = region_volumes(&m);
        assert_eq!(v.keys().copied().collect::<Vec<_>>(), [1], "{flip:?}");
        assert!((v[&1] - 0.875).abs() < 1e-9, "{flip:?}: {v:?}");
        let (_, areas) = measure(&m);
        assert!((areas[&2] - 1.5).abs() < 1e-9, "the cavity's walls: {areas:?}");
        // Through a case naming the file, the same.
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("hole.poly"),
            nested_poly(flip, "1\n1 0.5 0.5 0.5\n"),
        )
        .unwrap();
        let case = dir.path().join("hole.ron");
        std::fs::write(
            &case,
            "Case(surface: \"hole.poly\", config: (sizing: Some(Constant(0.3))))",
        )
        .unwrap();
        let out = dir.path().join("case.mesh");
        let o = cvdt(&["mesh", s(&case), "-q", "-o", s(&out)]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let v = region_volumes(&cvdt_io::read_volume(&out).unwrap());
        assert!(v.len() == 1 && (v[&1] - 0.875).abs() < 1e-9, "{v:?}");
        let m = mesh("filled.poly", &nested_poly(flip, "0\n"));
        let v = region_volumes(&m);
        assert_eq!(v.keys().copied().collect::<Vec<_>>(), [1, 2], "{flip:?}");
        assert!(
            (v[&1] - 0.875).abs() < 1e-9 && (v[&2] - 0.125).abs() < 1e-9,
            "{v:?}"
        );
    }
}

/// What a `.poly` holds that cvdt does not use is said, not silently
/// dropped: region attributes and volume bounds, hole points outside the
/// surface; a hole point on a facet is bad input naming the facet and line.
#[test]
fn unused_poly_parts_are_warned_about_and_a_hole_on_a_facet_refused() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("parts.poly");
    std::fs::write(&input, nested_poly(&[], "1\n1 5 5 5\n1\n1 0.1 0.1 0.1 7 0.01\n")).unwrap();
    let o = cvdt(&["mesh", s(&input), "--size", "0.3", "--until", "initial", "-q"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    let file = input.display();
    assert!(
        err.contains(&format!(
            "cvdt: warning: {file}: volume hole 1 at [5.0, 5.0, 5.0] lies outside the surface and removes nothing"
        )) && err.contains(&format!(
            "cvdt: warning: {file}: part 4's 1 region (its attribute and volume bound) is ignored: cvdt numbers \
             the regions itself"
        )),
        "{err}"
    );
    std::fs::write(&input, nested_poly(&[], "1\n1 0.5 0.5 0.25\n")).unwrap();
    let out = dir.path().join("out.mesh");
    let o = cvdt(&["mesh", s(&input), "--size", "0.3", "-q", "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert_eq!(
        stderr(&o),
        format!(
            "cvdt: error: {file}: not a valid TetGen .poly file: volume hole 1 at [0.5, 0.5, 0.25] lies on \
             facet 7 (line 31): a hole point must lie inside the region it removes\n"
        )
    );
    assert!(!out.exists());
}
