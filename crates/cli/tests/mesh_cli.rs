//! End-to-end tests of `cvdt mesh` through the built binary on bad output
//! paths and bad `.ron` cases: exit status 1, a message naming the right
//! file, and nothing written (DESIGN.md's command-line contract).

use std::path::Path;

mod common;
use common::*;

/// A unit cube as a Medit surface: 8 vertices, 12 outward triangles.
const CUBE: &str = "MeshVersionFormatted 2\nDimension 3\nVertices\n8\n\
0 0 0 0\n1 0 0 0\n1 1 0 0\n0 1 0 0\n0 0 1 0\n1 0 1 0\n1 1 1 0\n0 1 1 0\n\
Triangles\n12\n1 3 2 1\n1 4 3 1\n5 6 7 1\n5 7 8 1\n1 2 6 1\n1 6 5 1\n\
2 3 7 1\n2 7 6 1\n3 4 8 1\n3 8 7 1\n4 1 5 1\n4 5 8 1\nEnd\n";

/// The cube in `dir`, plus the same cube with its last triangle removed.
fn write_cubes(dir: &Path) -> (std::path::PathBuf, std::path::PathBuf) {
    let cube = dir.join("cube.mesh");
    std::fs::write(&cube, CUBE).unwrap();
    let open = dir.join("open.mesh");
    std::fs::write(
        &open,
        CUBE.replace("12\n1 3 2 1", "11\n1 3 2 1")
            .replace("4 5 8 1\n", ""),
    )
    .unwrap();
    (cube, open)
}

/// The files left in `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    v.sort();
    v
}

#[test]
fn small_cube_meshes() {
    let dir = tempfile::tempdir().unwrap();
    let (cube, _) = write_cubes(dir.path());
    let out = dir.path().join("out.mesh");
    let o = cvdt(&["mesh", s(&cube), "--size", "0.3", "--quiet", "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(out.exists());
}

/// A folder as the stats file used to fail only after the mesh was
/// written, breaking "nothing is written unless the whole run succeeded".
#[test]
fn stats_json_that_is_a_folder_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let (cube, _) = write_cubes(dir.path());
    let stats = dir.path().join("stats.json");
    std::fs::create_dir(&stats).unwrap();
    let out = dir.path().join("out.mesh");
    let o = cvdt(&[
        "mesh",
        s(&cube),
        "--size",
        "0.3",
        "--quiet",
        "-o",
        s(&out),
        "--stats-json",
        s(&stats),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("stats.json: is a folder"), "{}", stderr(&o));
    assert!(!out.exists(), "the mesh must not be written");
    assert_eq!(names(dir.path()), ["cube.mesh", "open.mesh", "stats.json"]);
}

/// `.node` output is three files; a folder named like the `.ele` used to
/// leave the `.node` behind.
#[test]
fn node_output_blocked_by_a_folder_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let (cube, _) = write_cubes(dir.path());
    std::fs::create_dir(dir.path().join("out.ele")).unwrap();
    let o = cvdt(&[
        "mesh",
        s(&cube),
        "--size",
        "0.3",
        "--quiet",
        "-o",
        s(&dir.path().join("out.node")),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("out.ele: is a folder"), "{}", stderr(&o));
    assert_eq!(names(dir.path()), ["cube.mesh", "open.mesh", "out.ele"]);
}

/// Output paths are checked before the input is even read: an output in a
/// folder that does not exist is reported (naming the folder) instead of
/// the input's defect, and long before a run would end.
#[test]
fn output_in_a_missing_folder_fails_up_front() {
    let dir = tempfile::tempdir().unwrap();
    let (_, open) = write_cubes(dir.path());
    let missing = dir.path().join("no-such-dir");
    let o = cvdt(&[
        "mesh",
        s(&open),
        "--size",
        "0.3",
        "-o",
        s(&missing.join("out.vtu")),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("out.vtu") && err.contains(&format!("folder {} does not exist", missing.display())),
        "{err}"
    );
    let o = cvdt(&["mesh", s(&open), "--size", "0.3", "-o", s(dir.path())]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "a folder has no output extension: {}",
        stderr(&o)
    );
    let o = cvdt(&[
        "delaunay",
        s(&dir.path().join("p.xyz")),
        "--stats-json",
        s(&missing.join("s.json")),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("does not exist"), "{}", stderr(&o));
}

/// A case naming a surface that does not exist: the message names the case
/// too (the path is resolved against the case's folder, not the shell's).
#[test]
fn case_with_a_missing_surface_names_the_case() {
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("case.ron");
    std::fs::write(
        &case,
        "Case(surface: \"nope.mesh\", config: (sizing: Some(Constant(0.3))))",
    )
    .unwrap();
    let o = cvdt(&["mesh", s(&case), "--quiet"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("case.ron: a file this case names:"), "{err}");
    assert!(err.contains(s(&dir.path().join("nope.mesh"))), "{err}");
}

/// A case whose surface is open: the defect is reported in the surface
/// file (where the triangle numbers point), with the case beside it.
#[test]
fn case_with_a_bad_surface_names_the_surface() {
    let dir = tempfile::tempdir().unwrap();
    write_cubes(dir.path());
    let case = dir.path().join("case.ron");
    std::fs::write(
        &case,
        "Case(surface: \"open.mesh\", config: (sizing: Some(Constant(0.3))))",
    )
    .unwrap();
    let out = dir.path().join("out.mesh");
    let o = cvdt(&["mesh", s(&case), "--quiet", "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    let expected = format!(
        "{} (the surface of {}): invalid surface",
        dir.path().join("open.mesh").display(),
        case.display()
    );
    assert!(err.contains(&expected), "{err}");
    assert!(err.contains("the surface is open"), "{err}");
    assert!(!out.exists());
    // A bare surface is named once, as before.
    let (_, open) = write_cubes(dir.path());
    let o = cvdt(&["mesh", s(&open), "--quiet"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).starts_with(&format!("cvdt: error: {}: invalid surface", open.display())),
        "{}",
        stderr(&o)
    );
}

/// Options out of range in a case fail at once with exit 1, naming the case
/// and the option; on the command line they are usage errors (exit 2).
#[test]
fn out_of_range_options_are_refused_early() {
    let dir = tempfile::tempdir().unwrap();
    write_cubes(dir.path());
    for (config, what) in [
        ("sizing: Some(Constant(-0.3))", "> 0 in Constant(-0.3)"),
        (
            "sizing: Some(Constant(0.3)), lloyd: (over_relaxation: 2.5)",
            "lloyd.over_relaxation",
        ),
        (
            "sizing: Some(Constant(0.3)), lloyd: (density_exponent: -5.0)",
            "lloyd.density_exponent",
        ),
    ] {
        let case = dir.path().join("bad.ron");
        std::fs::write(&case, format!("Case(surface: \"cube.mesh\", config: ({config}))")).unwrap();
        let out = dir.path().join("x.mesh");
        let o = cvdt(&["mesh", s(&case), "--quiet", "-o", s(&out)]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{config}: {err}");
        assert!(err.contains("bad.ron") && err.contains(what), "{config}: {err}");
        assert!(!out.exists());
    }
    let cube = dir.path().join("cube.mesh");
    for flag in [["--density-exponent", "-5"], ["--density-exponent", "1e300"]] {
        let o = cvdt(&["mesh", s(&cube), "--size", "0.3", "--quiet", flag[0], flag[1]]);
        assert_eq!(o.status.code(), Some(2), "{flag:?}: {}", stderr(&o));
    }
}

/// A size that would need about 1e19 tetrahedra fails at once (exit 1, the
/// estimate and the limit named), unless the limit is raised.
#[test]
fn absurd_size_is_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let (cube, _) = write_cubes(dir.path());
    let out = dir.path().join("x.mesh");
    let o = cvdt(&["mesh", s(&cube), "--size", "1e-6", "--quiet", "-o", s(&out)]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("about 8.49e18 tetrahedra, more than the limit of 50000000 (--max-elements)"),
        "{err}"
    );
    assert!(!out.exists());
    // A size whose cube underflows: not "about inf tetrahedra".
    let o = cvdt(&["mesh", s(&cube), "--size", "1e-300", "--quiet", "-o", s(&out)]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("asks for more tetrahedra than can be counted (over 1e308") && !err.contains("inf"),
        "{err}"
    );
    assert!(!out.exists());
    // A limit below a small cube's needs is honoured too.
    let o = cvdt(&[
        "mesh",
        s(&cube),
        "--size",
        "0.3",
        "--max-elements",
        "5",
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
}

/// `cvdt config` prints a case that `cvdt mesh` runs as it is.
#[test]
fn config_template_is_a_runnable_case() {
    let dir = tempfile::tempdir().unwrap();
    write_cubes(dir.path());
    let o = cvdt(&["config", "--surface", "cube.mesh"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("over_relaxation: 1.6") && text.contains("max_elements"));
    // The cube is coarse: give it a size, as a user editing the template would.
    let case = dir.path().join("case.ron");
    std::fs::write(&case, text.replace("sizing: None", "sizing: Some(Constant(0.3))")).unwrap();
    let out = dir.path().join("x.mesh");
    let o = cvdt(&["mesh", s(&case), "--quiet", "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(out.exists());
}

/// A size of zero or below in a `.sol` used to be reported against the
/// surface file ("cube.mesh: sizing: vertex 0 has size -0.5"); it is the
/// `.sol` that is wrong, at a line of it, given directly or by a case.
#[test]
fn non_positive_sizes_name_the_sol_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let (cube, _) = write_cubes(dir.path());
    let sol = dir.path().join("h.sol");
    std::fs::write(
        &sol,
        "MeshVersionFormatted 2\nDimension 3\nSolAtVertices\n8\n1 1\n\
         0.3\n0.3\n0.3\n0\n0.3\n0.3\n0.3\n0.3\nEnd\n",
    )
    .unwrap();
    let case = dir.path().join("case.ron");
    std::fs::write(
        &case,
        "Case(surface: \"cube.mesh\", config: (sizing: Some(PerVertex(\"h.sol\"))))",
    )
    .unwrap();
    let out = dir.path().join("out.mesh");
    for args in [
        vec!["mesh", s(&cube), "--sizing", s(&sol), "--quiet", "-o", s(&out)],
        vec!["mesh", s(&case), "--quiet", "-o", s(&out)],
    ] {
        let o = cvdt(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains(&format!("{}: line 9:", sol.display())) && err.contains("vertex 4"),
            "{args:?}: {err}"
        );
        assert!(!out.exists());
    }
}

/// The cube with one more vertex, at its centre, on no triangle.
fn loose_cube(dir: &Path) -> std::path::PathBuf {
    let cube = dir.join("loose.mesh");
    std::fs::write(
        &cube,
        CUBE.replace("Vertices\n8\n", "Vertices\n9\n")
            .replace("0 1 1 0\n", "0 1 1 0\n0.5 0.5 0.5 0\n"),
    )
    .unwrap();
    cube
}

/// Vertices on no triangle (a volume mesh given as the surface, stray OBJ
/// points) are kept as interior points, so `--size` no longer decides the
/// interior: say so on stderr instead of silently, with `--quiet` too
/// (which used to hide every warning, although it only removes progress).
#[test]
fn vertices_on_no_triangle_are_warned_about() {
    let dir = tempfile::tempdir().unwrap();
    let cube = loose_cube(dir.path());
    let want = format!(
        "cvdt: warning: {}: 1 of 9 vertices are on no triangle (a volume mesh?); it is inside the domain and \
         kept as an interior point",
        cube.display()
    );
    for quiet in [false, true] {
        let mut args = vec!["mesh", s(&cube), "--size", "0.5"];
        if quiet {
            args.push("--quiet");
        }
        let o = cvdt(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(0), "{err}");
        assert!(err.contains(&want), "quiet {quiet}: {err}");
        assert_eq!(err.lines().count(), 1, "quiet {quiet}: {err}");
    }
    let (plain, _) = write_cubes(dir.path());
    let o = cvdt(&["mesh", s(&plain), "--size", "0.5"]);
    assert!(!stderr(&o).contains("on no triangle"), "{}", stderr(&o));
}

/// A vertex on no triangle outside the surface is dropped, not kept as an
/// interior point as the warning used to say of every such vertex: it now
/// says which are kept and which dropped, as the written mesh shows.
#[test]
fn stray_vertices_outside_the_domain_are_said_to_be_dropped() {
    let dir = tempfile::tempdir().unwrap();
    let cube = dir.path().join("stray.mesh");
    std::fs::write(
        &cube,
        CUBE.replace("Vertices\n8\n", "Vertices\n10\n")
            .replace("0 1 1 0\n", "0 1 1 0\n0.5 0.5 0.5 0\n5 5 5 0\n"),
    )
    .unwrap();
    let out = dir.path().join("out.mesh");
    let o = cvdt(&[
        "mesh",
        s(&cube),
        "--size",
        "0.3",
        "--until",
        "initial",
        "-q",
        "-o",
        s(&out),
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(
        err.contains(&format!(
            "{}: 2 of 10 vertices are on no triangle (a volume mesh?): 1 inside the domain is kept as an \
             interior point, so the mesh inside follows it, not only the size; 1 outside the surface or in a \
             cavity is dropped",
            cube.display()
        )),
        "{err}"
    );
    let m = cvdt_io::read_volume(&out).unwrap();
    let has = |p: [f64; 3]| m.points.iter().any(|q| q.to_array() == p);
    assert!(has([0.5, 0.5, 0.5]) && !has([5.0, 5.0, 5.0]));
    // Only that stray vertex: "they lie outside ... and are dropped".
    std::fs::write(
        &cube,
        CUBE.replace("Vertices\n8\n", "Vertices\n9\n")
            .replace("0 1 1 0\n", "0 1 1 0\n5 5 5 0\n"),
    )
    .unwrap();
    let o = cvdt(&["mesh", s(&cube), "--size", "0.3", "--until", "initial", "-q"]);
    let err = stderr(&o);
    assert!(
        err.contains("1 of 9 vertices are on no triangle (a volume mesh?); outside the surface or in a cavity, it is dropped")
            && !err.contains("kept"),
        "{err}"
    );
}

/// After `-o` the file written and its size are named on stderr (not with
/// `--quiet`), once the whole run succeeded.
#[test]
fn the_output_written_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let (cube, _) = write_cubes(dir.path());
    for ext in ["mesh", "node"] {
        let out = dir.path().join(format!("out.{ext}"));
        let o = cvdt(&[
            "mesh",
            s(&cube),
            "--size",
            "0.3",
            "--until",
            "initial",
            "-o",
            s(&out),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let tets = cvdt_io::read_volume(&out).unwrap().tets.len();
        let files = match ext {
            "node" => format!(
                "{}, {}, {}",
                out.display(),
                out.with_extension("ele").display(),
                out.with_extension("face").display()
            ),
            _ => out.display().to_string(),
        };
        assert_eq!(stderr(&o), format!("cvdt: wrote {files} ({tets} tetrahedra)\n"));
        let o = cvdt(&[
            "mesh",
            s(&cube),
            "--size",
            "0.3",
            "--until",
            "initial",
            "-q",
            "-o",
            s(&out),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert_eq!(stderr(&o), "");
    }
}

/// Two nested unit-ish cubes as one ASCII STL (the inner one an inclusion).
fn nested_cubes_stl() -> String {
    let tris = [
        [1, 3, 2],
        [1, 4, 3],
        [5, 6, 7],
        [5, 7, 8],
        [1, 2, 6],
        [1, 6, 5],
        [2, 3, 7],
        [2, 7, 6],
        [3, 4, 8],
        [3, 8, 7],
        [4, 1, 5],
        [4, 5, 8],
    ];
    let corner = |v: usize| {
        [
            (v == 2 || v == 3 || v == 6 || v == 7),
            (v == 3 || v == 4 || v == 7 || v == 8),
            v >= 5,
        ]
    };
    let mut text = String::from("solid nested\n");
    for (origin, side) in [(0.0, 1.0), (0.25, 0.5)] {
        for t in tris {
            text.push_str(" facet normal 0 0 0\n  outer loop\n");
            for v in t {
                let c = corner(v).map(|b| origin + if b { side } else { 0.0 });
                text.push_str(&format!("   vertex {} {} {}\n", c[0], c[1], c[2]));
            }
            text.push_str("  endloop\n endfacet\n");
        }
    }
    text.push_str("endsolid nested\n");
    text
}

/// `--lloyd-iters 0` keeps the initial mesh as the CCVDT stage; when the
/// initial mesh holds accepted non-Delaunay stars (here 25, next to the
/// inclusion) the CCVDT check used to demand strict Delaunay and fail as an
/// internal error (exit 3).
#[test]
fn zero_lloyd_iterations_keep_the_initial_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let stl = dir.path().join("nested.stl");
    std::fs::write(&stl, nested_cubes_stl()).unwrap();
    let out = dir.path().join("out.mesh");
    let o = cvdt(&[
        "mesh",
        s(&stl),
        "--size",
        "0.1",
        "--lloyd-iters",
        "0",
        "--quiet",
        "-o",
        s(&out),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(out.exists());
}

/// Generators the Lloyd rebuild cannot insert next to surface triangles
/// much larger than H are lost; with `--keep-surface` the CLI warns when
/// they are more than 5% of the initial vertices (here about 1100 of 1350:
/// the inner cube has 12 triangles at H = 0.1), and not on a surface that
/// follows the size. By default the surface is refined to the size and
/// none is lost.
#[test]
fn lost_generators_next_to_coarse_faces_are_warned_about() {
    let dir = tempfile::tempdir().unwrap();
    let stl = dir.path().join("nested.stl");
    std::fs::write(&stl, nested_cubes_stl()).unwrap();
    let json = dir.path().join("stats.json");
    let o = cvdt(&[
        "mesh",
        s(&stl),
        "--size",
        "0.1",
        "--until",
        "ccvdt",
        "--stats-json",
        s(&json),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let stats: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(stats["ccvdt"]["lloyd_dropped"].as_u64(), Some(0), "{stats}");
    assert!(
        stats["initial"]["surface_refined_vertices"].as_u64().unwrap() > 500,
        "{stats}"
    );
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
    let o = cvdt(&[
        "mesh",
        s(&stl),
        "--size",
        "0.1",
        "--keep-surface",
        "--until",
        "ccvdt",
        "--stats-json",
        s(&json),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let stats: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let refused = stats["ccvdt"]["lloyd_dropped_rejected"].as_u64().unwrap();
    let before = stats["initial"]["vertices"].as_u64().unwrap();
    assert!(refused * 20 > before, "{refused} of {before}");
    let err = stderr(&o);
    assert!(
        err.contains(&format!("lost {refused} of {before} vertices")),
        "{err}"
    );
    assert!(
        err.contains("times longer than the sizing field asks and are kept"),
        "{err}"
    );
    // The same case with --quiet warns the same (it used to say nothing:
    // --quiet removes progress only).
    let q = cvdt(&[
        "mesh",
        s(&stl),
        "--size",
        "0.1",
        "--keep-surface",
        "--until",
        "ccvdt",
        "--quiet",
    ]);
    assert_eq!(stderr(&q), err);
    // A surface whose edges follow the size loses none.
    let torus = fixture("torus.mesh");
    let t = cvdt(&["mesh", s(&torus), "--size", "0.15", "--until", "ccvdt"]);
    assert_eq!(t.status.code(), Some(0), "{}", stderr(&t));
    assert!(!stderr(&t).contains("could not insert"), "{}", stderr(&t));
}

/// A case's `until` used to be replaced by `--until`'s default (local), so
/// `until: initial` in a `.ron` file still ran Lloyd and the flips; now it
/// is honoured, and `--until` still overrides it.
#[test]
fn case_until_is_honoured_unless_overridden() {
    let dir = tempfile::tempdir().unwrap();
    let (cube, _) = write_cubes(dir.path());
    let case = dir.path().join("c.ron");
    std::fs::write(
        &case,
        format!(
            "Case(surface: {:?}, config: Config(sizing: Some(Constant(0.3)), until: initial))",
            cube.file_name().unwrap().to_str().unwrap()
        ),
    )
    .unwrap();
    let stats = dir.path().join("s.json");
    let keys = |args: &[&str]| -> Vec<String> {
        let o = cvdt(args);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let j: serde_json::Value = serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
        let mut k: Vec<String> = j.as_object().unwrap().keys().cloned().collect();
        k.sort();
        k
    };
    assert_eq!(
        keys(&["mesh", s(&case), "-q", "--stats-json", s(&stats)]),
        ["initial"]
    );
    assert_eq!(
        keys(&[
            "mesh",
            s(&case),
            "-q",
            "--until",
            "ccvdt",
            "--stats-json",
            s(&stats)
        ]),
        ["ccvdt", "initial"]
    );
}

/// A vertex on no triangle without a sizing: the default sizing (the mean
/// surface edge length at each vertex) gave it 0, refused as "sizing:
/// vertex 8 has size 0" although the user gave no size; it now takes the
/// mean over the surface vertices.
#[test]
fn loose_vertices_mesh_with_the_default_sizing() {
    let dir = tempfile::tempdir().unwrap();
    let cube = loose_cube(dir.path());
    let o = cvdt(&["mesh", s(&cube), "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

/// Signed volumes per tetrahedron reference of a written mesh.
fn region_volumes(path: &Path) -> std::collections::BTreeMap<i32, f64> {
    let m = cvdt_io::read_volume(path).unwrap();
    let mut v = std::collections::BTreeMap::new();
    for (t, r) in m.tets.iter().zip(&m.tet_refs) {
        let [a, b, c, d] = t.map(|i| m.points[i as usize]);
        *v.entry(*r).or_insert(0.0) += (b - a).cross(c - a).dot(d - a) / 6.0;
    }
    v
}

/// An output with an inclusion, meshed again as a surface, keeps the
/// inclusion: its interface triangles used to point into the inclusion
/// (out of the matrix), so reading them back made it a cavity and the
/// volume dropped from 1 to 0.875 without a word.
#[test]
fn meshing_an_output_again_keeps_its_inclusions() {
    let dir = tempfile::tempdir().unwrap();
    let stl = dir.path().join("nested.stl");
    std::fs::write(&stl, nested_cubes_stl()).unwrap();
    for ext in ["mesh", "msh"] {
        let first = dir.path().join(format!("first.{ext}"));
        let again = dir.path().join(format!("again.{ext}"));
        for (from, to) in [(&stl, &first), (&first, &again)] {
            let o = cvdt(&[
                "mesh",
                s(from),
                "--size",
                "0.3",
                "--until",
                "initial",
                "-q",
                "-o",
                s(to),
            ]);
            assert_eq!(o.status.code(), Some(0), "{ext}: {}", stderr(&o));
        }
        for out in [&first, &again] {
            let v = region_volumes(out);
            assert_eq!(
                v.keys().copied().collect::<Vec<_>>(),
                [1, 2],
                "{}: {v:?}",
                out.display()
            );
            assert!(
                (v[&1] - 0.875).abs() < 1e-12 && (v[&2] - 0.125).abs() < 1e-12,
                "{}: {v:?}",
                out.display()
            );
        }
    }
}

/// A constant size far above the surface's edges (the torus's are 0.088:
/// at `--size 0.5` the default output had mean Q 0.124 and 30% of its
/// elements below Q 0.1, silently) is warned about, naming the ratio, the
/// mean edge length and what to do; a size near the edges is not.
#[test]
fn a_size_far_above_the_surface_edges_is_warned_about() {
    let torus = fixture("torus.mesh");
    let o = cvdt(&["mesh", s(&torus), "--size", "0.5", "--until", "initial", "-q"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(
        err.contains(
            "cvdt: warning: the surface edges are on average 0.18 times the size the sizing field asks \
             (mean edge length 0.0884, H 0.500 on average at them)"
        ) && err.contains("Use a size near the surface's edges (about 0.0884")
            && err.contains("--gradation"),
        "{err}"
    );
    for h in ["0.09", "0.15"] {
        let o = cvdt(&["mesh", s(&torus), "--size", h, "--until", "initial", "-q"]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert_eq!(stderr(&o), "", "--size {h}");
    }
}

/// `--gradation G` at or above an analytic field's own slope changes
/// nothing: paper case 1 (a ramp of slope 0.19) at `--gradation 0.3` used
/// to be meshed on the graded grid's interpolation of the same field, a
/// different mesh in twice the time; it is now the very mesh of the run
/// without `--gradation`. Below the slope the field is still graded (finer:
/// more elements).
#[test]
fn a_gradation_above_the_fields_slope_changes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let case = fixture("paper1_cube.ron");
    let run = |name: &str, extra: &[&str]| -> (Vec<u8>, serde_json::Value) {
        let out = dir.path().join(format!("{name}.mesh"));
        let json = dir.path().join(format!("{name}.json"));
        let mut args = vec![
            "mesh",
            s(&case),
            "-q",
            "--threads",
            "2",
            "-o",
            s(&out),
            "--stats-json",
            s(&json),
        ];
        args.extend_from_slice(extra);
        let o = cvdt(&args);
        assert_eq!(o.status.code(), Some(0), "{extra:?}: {}", stderr(&o));
        let stats = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
        (std::fs::read(&out).unwrap(), stats)
    };
    let (plain, _) = run("plain", &[]);
    for g in ["0.19", "0.3"] {
        let (graded, _) = run(g, &["--gradation", g]);
        assert!(graded == plain, "--gradation {g} changed the mesh");
    }
    let (_, plain_initial) = run("plain-initial", &["--until", "initial"]);
    let (graded, stats) = run("g0.1", &["--until", "initial", "--gradation", "0.1"]);
    assert!(graded != plain, "--gradation 0.1");
    let elements = |s: &serde_json::Value| s["initial"]["elements"].as_u64().unwrap();
    assert!(
        elements(&stats) > elements(&plain_initial) * 11 / 10,
        "{} against {}",
        elements(&stats),
        elements(&plain_initial)
    );
}

/// An STL whose copies of one corner differ by 1e-12 in one facet is open
/// once exact duplicates are welded: the message says so and names the
/// nearly coincident pair as the likely cause (it said only "the surface
/// is open"); exact welding is kept.
#[test]
fn an_stl_open_at_nearly_equal_vertices_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let text = nested_cubes_stl();
    // The outer cube alone, the first copy of corner (1, 1, 1) moved by 1e-12.
    let end = text
        .find(" facet normal 0 0 0\n  outer loop\n   vertex 0.25")
        .unwrap();
    let outer = format!("{}endsolid nested\n", &text[..end]).replacen(
        "vertex 1 1 1\n",
        "vertex 1.000000000001 1 1\n",
        1,
    );
    let stl = dir.path().join("seam.stl");
    std::fs::write(&stl, outer).unwrap();
    let o = cvdt(&["mesh", s(&stl), "--size", "0.5", "-q"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("the surface is open; vertices ")
            && err.contains("[1.000000000001, 1.0, 1.0]")
            && err.contains("apart: copies of one vertex that differ by rounding? cvdt welds only vertices at exactly the same point"),
        "{err}"
    );
}

/// An input of unknown extension is refused with the list of what
/// `cvdt mesh` reads, `.ron` cases included (the surface readers' list left
/// them out).
#[test]
fn an_unknown_input_extension_lists_cases_too() {
    let dir = tempfile::tempdir().unwrap();
    let ply = dir.path().join("part.ply");
    std::fs::write(&ply, "ply\n").unwrap();
    let o = cvdt(&["mesh", s(&ply)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert_eq!(
        stderr(&o),
        format!(
            "cvdt: error: {}: unsupported file extension, expected a surface (.stl .mesh .msh .off .obj .poly \
             .smesh) or a case (.ron)\n",
            ply.display()
        )
    );
}

/// The column of the local stage after CCVDT says what ran: cvdt's default
/// smoothing, flips and angle clean-up were headed "CCVDT + Local mesh", the
/// paper's name for its flips alone, which a case can still ask for.
#[test]
fn the_local_column_says_what_ran() {
    let dir = tempfile::tempdir().unwrap();
    let (cube, _) = write_cubes(dir.path());
    let o = cvdt(&["mesh", s(&cube), "--size", "0.3", "-q"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let head = String::from_utf8(o.stdout).unwrap();
    let head = head.lines().next().unwrap().to_owned();
    assert!(
        head.ends_with("CCVDT  CCVDT + smoothing/flips + angles") && !head.contains("Local mesh"),
        "{head}"
    );
    let case = dir.path().join("paper.ron");
    std::fs::write(
        &case,
        "Case(surface: \"cube.mesh\", config: (sizing: Some(Constant(0.3)), smooth_after_ccvdt: false, \
         angles: None, baseline: true))",
    )
    .unwrap();
    let o = cvdt(&["mesh", s(&case), "-q"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(
        text.lines()
            .next()
            .unwrap()
            .ends_with("CCVDT  CCVDT + Local mesh  Local mesh"),
        "{text}"
    );
}

/// The cube of [`CUBE`] in the other Gmsh flavours a user may hand in (new-user
/// trial: `cvdt mesh part.msh` refused MSH 2.2 and binary files): MSH 2.2
/// ASCII, 2.2 binary and 4.1 binary (little-endian), one surface of ref 1.
fn cube_msh_flavours() -> Vec<(&'static str, Vec<u8>)> {
    // The vertex and triangle rows of CUBE: four numbers each, vertices first.
    let rows: Vec<Vec<f64>> = CUBE
        .lines()
        .map(|l| l.split(' ').filter_map(|t| t.parse().ok()).collect::<Vec<f64>>())
        .filter(|l| l.len() == 4)
        .collect();
    let points: Vec<&[f64]> = rows[..8].iter().map(|l| &l[..3]).collect();
    let tris: Vec<Vec<u64>> = rows[8..]
        .iter()
        .map(|l| l[..3].iter().map(|&v| v as u64).collect())
        .collect();
    assert_eq!(tris.len(), 12);
    let mut a22 = format!("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n{}\n", points.len());
    for (i, p) in points.iter().enumerate() {
        a22 += &format!("{} {} {} {}\n", i + 1, p[0], p[1], p[2]);
    }
    a22 += &format!("$EndNodes\n$Elements\n{}\n", tris.len());
    for (i, t) in tris.iter().enumerate() {
        a22 += &format!("{} 2 2 1 1 {} {} {}\n", i + 1, t[0], t[1], t[2]);
    }
    a22 += "$EndElements\n";

    let int = |b: &mut Vec<u8>, v: u64| b.extend_from_slice(&(v as i32).to_le_bytes());
    let size = |b: &mut Vec<u8>, v: u64| b.extend_from_slice(&v.to_le_bytes());
    let mut b22 = b"$MeshFormat\n2.2 1 8\n\x01\0\0\0\n$EndMeshFormat\n$Nodes\n8\n".to_vec();
    let mut b41 = b"$MeshFormat\n4.1 1 8\n\x01\0\0\0\n$EndMeshFormat\n$Nodes\n".to_vec();
    for v in [1, 8, 1, 8] {
        size(&mut b41, v);
    }
    for v in [2, 1, 0] {
        int(&mut b41, v);
    }
    size(&mut b41, 8);
    for i in 1..=8 {
        size(&mut b41, i);
    }
    for (i, p) in points.iter().enumerate() {
        int(&mut b22, i as u64 + 1);
        for c in *p {
            b22.extend_from_slice(&c.to_le_bytes());
            b41.extend_from_slice(&c.to_le_bytes());
        }
    }
    b22.extend_from_slice(b"\n$EndNodes\n$Elements\n12\n");
    b41.extend_from_slice(b"\n$EndNodes\n$Elements\n");
    for v in [2, 12, 2] {
        int(&mut b22, v);
    }
    for v in [1, 12, 1, 12] {
        size(&mut b41, v);
    }
    for v in [2, 1, 2] {
        int(&mut b41, v);
    }
    size(&mut b41, 12);
    for (i, t) in tris.iter().enumerate() {
        for v in [i as u64 + 1, 1, 1].iter().chain(t) {
            int(&mut b22, *v);
        }
        for v in [i as u64 + 1].iter().chain(t) {
            size(&mut b41, *v);
        }
    }
    b22.extend_from_slice(b"\n$EndElements\n");
    b41.extend_from_slice(b"\n$EndElements\n");
    vec![
        ("2.2 ASCII", a22.into_bytes()),
        ("2.2 binary", b22),
        ("4.1 binary", b41),
    ]
}

/// Every Gmsh flavour of the cube is meshed, to the same bytes as the Medit cube.
#[test]
fn gmsh_2_2_and_binary_surfaces_mesh_like_the_medit_one() {
    let dir = tempfile::tempdir().unwrap();
    let (cube, _) = write_cubes(dir.path());
    let mesh = |input: &Path, out: &Path| {
        let o = cvdt(&["mesh", s(input), "--size", "0.4", "-q", "-o", s(out)]);
        assert_eq!(o.status.code(), Some(0), "{}: {}", input.display(), stderr(&o));
        std::fs::read(out).unwrap()
    };
    let want = mesh(&cube, &dir.path().join("want.mesh"));
    for (name, bytes) in cube_msh_flavours() {
        let input = dir.path().join(format!("{}.msh", name.replace(' ', "_")));
        std::fs::write(&input, bytes).unwrap();
        assert!(want == mesh(&input, &dir.path().join("got.mesh")), "{name}");
    }
}
