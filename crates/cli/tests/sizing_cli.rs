//! `cvdt mesh` and a sizing field that grows fast: where the size grows by
//! more than half itself over its own length between neighbouring vertices
//! and the mesh shows it (a dihedral angle under 20°), a warning names the
//! growth, the angles and `--gradation`; the same field graded by the
//! advice is not warned about.

use std::path::{Path, PathBuf};

mod common;
use common::*;

/// `text` written to `dir/name`, and its path.
fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// The box `[0, x] x [0, y] x [0, z]` as twelve outward triangles (OFF).
fn box_off(x: f64, y: f64, z: f64) -> String {
    let mut off = String::from("OFF\n8 12 0\n");
    for [a, b, c] in [
        [0, 0, 0],
        [1, 0, 0],
        [1, 1, 0],
        [0, 1, 0],
        [0, 0, 1],
        [1, 0, 1],
        [1, 1, 1],
        [0, 1, 1],
    ] {
        off.push_str(&format!("{} {} {}\n", x * a as f64, y * b as f64, z * c as f64));
    }
    off.push_str(
        "3 0 2 1\n3 0 3 2\n3 4 5 6\n3 4 6 7\n3 0 1 5\n3 0 5 4\n\
         3 1 2 6\n3 1 6 5\n3 2 3 7\n3 2 7 6\n3 3 0 4\n3 3 4 7\n",
    );
    off
}

/// A unit cube of twelve triangles (OFF) and a case meshing it with a size
/// growing from 0.05 at the plane x = 0.5 by 3 per unit length, to 0.3,
/// with its surface vertices fixed and without the insertions for poor
/// tetrahedra (`fixed_boundary`, `split_poor: 0`): these tests are about
/// the warning, and the vertices sliding in the cube's faces or the
/// insertions each mend most of what the growth does to this cube (no
/// dihedral angle under 20° is left, and no warning is due).
fn steep_case(dir: &Path) -> PathBuf {
    write(dir, "cube.off", &box_off(1.0, 1.0, 1.0));
    write(
        dir,
        "steep.ron",
        "Case(surface: \"cube.off\", config: (split_poor: 0, lloyd: (fixed_boundary: true), sizing: Some(Analytic(Ramp(\
         from: Plane(point: (0.5, 0.5, 0.5), normal: (1, 0, 0)), h_min: 0.05, slope: 3.0, h_max: 0.3)))))",
    )
}

/// `cvdt mesh CASE --lloyd-iters 5 -q --stats-json JSON EXTRA...` (the
/// steep case's run), checked to succeed; its standard error.
fn mesh_steep(case: &Path, json: &Path, extra: &[&str]) -> String {
    let mut args = vec![
        "mesh",
        s(case),
        "--lloyd-iters",
        "5",
        "-q",
        "--stats-json",
        s(json),
    ];
    args.extend_from_slice(extra);
    mesh_ok(&args)
}

/// Run `cvdt` with `args`, check it succeeded, and give its standard error.
fn mesh_ok(args: &[&str]) -> String {
    let o = cvdt(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    err
}

/// A `--stats-json` file, parsed.
fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn a_sizing_growing_fast_is_warned_about_and_its_graded_form_is_not() {
    let dir = tempfile::tempdir().unwrap();
    let case = steep_case(dir.path());
    let json = dir.path().join("s.json");
    let err = mesh_steep(&case, &json, &[]);
    let stats = read_json(&json);
    let last = &stats["ccvdt_local"];
    // The growth measured along the edges: at most the ramp's slope, near
    // it where edges cross the plane's neighbourhood along x.
    let growth = last["sizing_growth"].as_f64().unwrap();
    assert!(growth > 2.4 && growth <= 3.0 + 1e-9, "{growth}");
    let min_angle = last["dihedral_min_deg"].as_f64().unwrap();
    assert!(
        min_angle < 20.0,
        "{min_angle}: the case no longer shows the growth"
    );
    let out = last["angles_out_after"].as_u64().unwrap();
    let expected = format!(
        "cvdt: warning: the sizing field grows by up to {growth:.2} per unit length between neighbouring \
         vertices: a size that grows by more than about half itself over its own length stretches the \
         elements across the growth (here the smallest dihedral angle is {min_angle:.1}°, and {out} \
         tetrahedra have one outside [25°, 150°]). --gradation 0.3 limits the growth, with more elements \
         where the size grew faster\n"
    );
    assert!(err.contains(&expected), "{err}");

    let err = mesh_steep(&case, &json, &["--gradation", "0.3"]);
    assert!(!err.contains("grows by up to"), "{err}");
    let stats = read_json(&json);
    // Graded on a grid (`cvdt_sizing::Graded`: about 1.13 g along grid
    // diagonals, the field's own slope within a cell of its smallest
    // sizes): near 0.3, below the warning's 0.5.
    let growth = stats["ccvdt_local"]["sizing_growth"].as_f64().unwrap();
    assert!(growth < 0.45, "{growth}");
}

/// With a growth limit already given (here above the field's own slope, so
/// the field is meshed as it is), the warning does not repeat the advice.
#[test]
fn the_growth_warning_does_not_repeat_a_gradation_already_given() {
    let dir = tempfile::tempdir().unwrap();
    let case = steep_case(dir.path());
    let err = mesh_steep(&case, &dir.path().join("s.json"), &["--gradation", "4"]);
    assert!(err.contains("grows by up to 2."), "{err}");
    assert!(err.contains("--gradation 4 is set"), "{err}");
    assert!(!err.contains("--gradation 0.3 limits"), "{err}");
}

/// A plate thinner than its surface's edges (size above its thickness) is
/// warned about, naming the edges and the thickness; at a size below the
/// thickness it is not.
#[test]
fn a_plate_thinner_than_its_surface_edges_is_warned_about() {
    let dir = tempfile::tempdir().unwrap();
    let plate = write(dir.path(), "plate.off", &box_off(1.0, 1.0, 0.02));
    let err = mesh_ok(&["mesh", s(&plate), "--size", "0.08", "--until", "initial", "-q"]);
    assert!(
        err.contains("times the domain's smallest extent (0.0200, the smallest side of its bounding box)"),
        "{err}"
    );
    let err = mesh_ok(&["mesh", s(&plate), "--size", "0.015", "--until", "initial", "-q"]);
    assert!(!err.contains("smallest extent"), "{err}");
}

/// The warnings are about the mesh -o writes, whether or not --baseline
/// adds its column last (they were judged on the last column: on paper3
/// the surface-sliver warning of the output went missing with --baseline).
/// The growth warning quotes the output's smallest dihedral angle, which
/// the LOCAL baseline's column does not share.
#[test]
fn baseline_keeps_the_output_warnings() {
    let dir = tempfile::tempdir().unwrap();
    let case = steep_case(dir.path());
    let json = dir.path().join("s.json");
    let warnings = |extra: &[&str]| {
        let err = mesh_steep(&case, &json, extra);
        err.lines()
            .filter(|l| l.starts_with("cvdt: warning:"))
            .map(str::to_string)
            .collect::<Vec<_>>()
    };
    let plain = warnings(&[]);
    let with_baseline = warnings(&["--baseline"]);
    let stats = read_json(&json);
    let angle = |stage: &str| {
        format!(
            "smallest dihedral angle is {:.1}°",
            stats[stage]["dihedral_min_deg"].as_f64().unwrap()
        )
    };
    assert_ne!(
        angle("ccvdt_local"),
        angle("local"),
        "the columns no longer differ"
    );
    assert!(
        plain
            .iter()
            .any(|w| w.contains("the sizing field grows") && w.contains(&angle("ccvdt_local"))),
        "{plain:?}"
    );
    assert_eq!(with_baseline, plain);
}

/// A slab one element thick (10 x 1 x 0.05 at --size 0.05, the new-user
/// trial's): the flips and smoothing left a tetrahedron of volume 6.6e-20
/// between its two faces (Q 0.000); it is split by a vertex in the middle
/// of the thickness, and no element under Q 0.1 is left.
#[test]
fn a_flat_tetrahedron_across_a_slab_is_split() {
    let dir = tempfile::tempdir().unwrap();
    // The trial's ASCII STL: corner i at (10 x, y, 0.05 z) for i = 4x + 2y + z,
    // two triangles per face in its order (the welded vertices follow it).
    let corner = |i: usize| [10.0 * (i / 4) as f64, ((i / 2) % 2) as f64, 0.05 * (i % 2) as f64];
    let mut stl = String::from("solid slab\n");
    for [a, b, c, d] in [
        [0, 1, 3, 2],
        [4, 6, 7, 5],
        [0, 4, 5, 1],
        [2, 3, 7, 6],
        [0, 2, 6, 4],
        [1, 5, 7, 3],
    ] {
        for tri in [[a, b, c], [a, c, d]] {
            stl.push_str(" facet normal 0 0 0\n  outer loop\n");
            for v in tri {
                let p = corner(v);
                stl.push_str(&format!("   vertex {} {} {}\n", p[0], p[1], p[2]));
            }
            stl.push_str("  endloop\n endfacet\n");
        }
    }
    stl.push_str("endsolid slab\n");
    let slab = write(dir.path(), "slab.stl", &stl);
    let stats = dir.path().join("stats.json");
    // With the surface vertices fixed, the flat tetrahedron stays until it
    // is split; by default the angle clean-up slides the vertices of the
    // slab's faces and none is left to split.
    split_when_fixed(&slab, "0.05", &stats, |last, _| {
        assert!(last["q_min"].as_f64().unwrap() >= 0.1, "{last}");
        assert_eq!(last["bins"]["q_0.0_0.1"].as_u64(), Some(0), "{last}");
    });
}

/// Mesh `input` at `size` with `--fixed-boundary` and without: with it, a
/// flat tetrahedron is split (stat `flat_split`); then `check` on both
/// runs' local-stage stats and stderr.
fn split_when_fixed(input: &Path, size: &str, stats: &Path, check: impl Fn(&serde_json::Value, &str)) {
    for fixed in [true, false] {
        let mut args = vec!["mesh", s(input), "--size", size, "-q", "--stats-json", s(stats)];
        if fixed {
            args.push("--fixed-boundary");
        }
        let err = mesh_ok(&args);
        let last = &read_json(stats)["ccvdt_local"];
        if fixed {
            assert!(last["flat_split"].as_u64().unwrap_or(0) >= 1, "{last}");
        }
        check(last, &err);
    }
}

/// A CAD-style cylinder (48 tall side facets, fan caps) meshed without a
/// size gets sizes from its short rim edges to its cap centres, and a poor
/// mesh: the warning names the range and a size to give; with a size it
/// is not printed.
#[test]
fn a_default_size_that_varies_widely_is_warned_about() {
    let dir = tempfile::tempdir().unwrap();
    let n = 48;
    let mut off = format!("OFF\n{} {} 0\n", 2 * n + 2, 4 * n);
    for z in [0.0, 2.0] {
        for i in 0..n {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            off.push_str(&format!("{} {} {z}\n", a.cos(), a.sin()));
        }
    }
    off.push_str("0 0 0\n0 0 2\n");
    let (cb, ct) = (2 * n, 2 * n + 1);
    for i in 0..n {
        let j = (i + 1) % n;
        off.push_str(&format!("3 {i} {j} {}\n3 {i} {} {}\n", n + j, n + j, n + i));
        off.push_str(&format!("3 {cb} {j} {i}\n3 {ct} {} {}\n", n + i, n + j));
    }
    let cylinder = write(dir.path(), "cylinder.off", &off);
    let err = mesh_ok(&["mesh", s(&cylinder), "-q"]);
    assert!(
        err.contains("no size was given, so the sizes follow the surface's own edges: from"),
        "{err}"
    );
    assert!(
        err.contains("from 0.289 to 1.00 here") && err.contains("--size 0.29 for the finest"),
        "{err}"
    );
    let err = mesh_ok(&["mesh", s(&cylinder), "--size", "0.3", "-q"]);
    assert!(!err.contains("no size was given"), "{err}");
}

/// An L-bracket of 20 triangles kept as it is at --size 0.25 (edges of up
/// to 8 H): Lloyd's rebuild drops or holds generators beside the large
/// faces every iteration and D stops falling; the iteration stops (stat
/// lloyd_stalled) well before its 200 iterations, and says so.
#[test]
fn a_stuck_lloyd_iteration_stops_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let bracket = write(
        dir.path(),
        "bracket.off",
        "OFF\n12 20 0\n0 0 0\n2 0 0\n2 0.4 0\n0.4 0.4 0\n0.4 2 0\n0 2 0\n\
         0 0 1\n2 0 1\n2 0.4 1\n0.4 0.4 1\n0.4 2 1\n0 2 1\n\
         3 0 2 1\n3 0 3 2\n3 0 4 3\n3 0 5 4\n3 6 7 8\n3 6 8 9\n3 6 9 10\n3 6 10 11\n\
         3 0 1 7\n3 0 7 6\n3 1 2 8\n3 1 8 7\n3 2 3 9\n3 2 9 8\n3 3 4 10\n3 3 10 9\n\
         3 4 5 11\n3 4 11 10\n3 5 0 6\n3 5 6 11\n",
    );
    let stats = dir.path().join("stats.json");
    let err = mesh_ok(&[
        "mesh",
        s(&bracket),
        "--size",
        "0.25",
        "--keep-surface",
        "-q",
        "--stats-json",
        s(&stats),
    ]);
    let ccvdt = &read_json(&stats)["ccvdt"];
    assert_eq!(ccvdt["lloyd_stalled"].as_u64(), Some(1), "{ccvdt}");
    let iterations = ccvdt["iterations"].as_u64().unwrap();
    assert!((30..200).contains(&iterations), "{iterations}");
    assert!(ccvdt["lloyd_d"].as_f64().unwrap() > 1e-5, "{ccvdt}");
    assert!(
        err.contains(&format!(
            "Lloyd's iteration stopped after {iterations} iterations without converging"
        )),
        "{err}"
    );
}

/// The new-user trial's L-bracket (20 triangles) at --size 0.1 kept a
/// tetrahedron of four surface vertices across its convex edge x = 0,
/// y = 2 with a dihedral angle of 7.9° (Q 0.125): it is split, and no
/// such tetrahedron is left (no surface-sliver warning).
#[test]
fn a_surface_sliver_on_flat_faces_is_split() {
    let dir = tempfile::tempdir().unwrap();
    let bracket = write(
        dir.path(),
        "bracket.off",
        "OFF\n12 20 0\n0 0 0\n2 0.4 0\n2 0 0\n0.4 0.4 0\n0 2 0\n0.4 2 0\n0 0 1\n2 0 1\n2 0.4 1\n0.4 0.4 1\n0 2 1\n\
         0.4 2 1\n3 0 1 2\n3 0 3 1\n3 4 3 0\n3 3 4 5\n3 6 7 8\n3 6 8 9\n3 10 6 9\n3 9 11 10\n3 0 2 7\n3 0 7 6\n\
         3 2 1 8\n3 2 8 7\n3 1 3 9\n3 1 9 8\n3 3 5 11\n3 3 11 9\n3 5 4 10\n3 5 10 11\n3 4 0 6\n3 4 6 10\n",
    );
    let stats = dir.path().join("stats.json");
    // As for the slab: split with its surface vertices fixed, mended by
    // sliding them in its faces by default.
    split_when_fixed(&bracket, "0.1", &stats, |last, err| {
        assert!(last["dihedral_min_deg"].as_f64().unwrap() >= 10.0, "{last}");
        assert!(!err.contains("all four vertices on the surface"), "{err}");
    });
}
