//! End-to-end tests of the paths `cvdt` is given, through the built binary:
//! an output that names one of the run's inputs is a usage error (exit 2)
//! that leaves the input untouched, an output folder that refuses new files
//! fails before any work, and a folder given as an input file says so
//! (DESIGN.md's command-line contract: 1 bad input, 2 usage).

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::*;

/// A unit cube as a Medit surface: 8 vertices, 12 outward triangles.
const CUBE: &str = "MeshVersionFormatted 2\nDimension 3\nVertices\n8\n\
0 0 0 0\n1 0 0 0\n1 1 0 0\n0 1 0 0\n0 0 1 0\n1 0 1 0\n1 1 1 0\n0 1 1 0\n\
Triangles\n12\n1 3 2 1\n1 4 3 1\n5 6 7 1\n5 7 8 1\n1 2 6 1\n1 6 5 1\n\
2 3 7 1\n2 7 6 1\n3 4 8 1\n3 8 7 1\n4 1 5 1\n4 5 8 1\nEnd\n";

/// Per-vertex sizes for [`CUBE`].
const CUBE_SOL: &str = "MeshVersionFormatted 2\nDimension 3\nSolAtVertices\n8\n1 1\n\
0.3\n0.3\n0.3\n0.3\n0.3\n0.3\n0.3\n0.3\nEnd\n";

/// Every file in `dir` with its bytes, sorted by name.
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| e.file_type().unwrap().is_file())
        .map(|e| {
            (
                e.file_name().into_string().unwrap(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

/// The cube, its sizes, a case naming both, and a point set, in a fresh
/// folder (with a `sub` folder for paths spelled through `..`).
fn inputs() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_path_buf();
    std::fs::write(d.join("cube.mesh"), CUBE).unwrap();
    std::fs::write(d.join("cube.sol"), CUBE_SOL).unwrap();
    std::fs::write(
        d.join("case.ron"),
        "Case(surface: \"cube.mesh\", config: (sizing: Some(PerVertex(\"cube.sol\"))))",
    )
    .unwrap();
    std::fs::write(d.join("p.node"), "4 3 0 0\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n").unwrap();
    std::fs::create_dir(d.join("sub")).unwrap();
    (dir, d)
}

/// `-o` or `--stats-json` naming a file the run reads — the input, its
/// `--sizing` file, or the surface or sizes a case names — used to replace
/// that file with the result (`cvdt mesh cube.mesh -o cube.mesh` destroyed
/// the surface). Now a usage error before anything is read or written,
/// whatever the spelling of the path.
#[test]
fn output_naming_an_input_is_refused() {
    let (_keep, d) = inputs();
    let j = |name: &str| d.join(name);
    let cube = j("cube.mesh");
    let case = j("case.ron");
    let through_sub = d.join("sub").join("..").join("cube.mesh");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec!["mesh".into(), s(&cube).into(), "-o".into(), s(&cube).into()],
            "cube.mesh",
        ),
        (
            vec![
                "mesh".into(),
                s(&cube).into(),
                "-o".into(),
                s(&through_sub).into(),
            ],
            "cube.mesh",
        ),
        (
            vec![
                "mesh".into(),
                s(&cube).into(),
                "--size".into(),
                "0.3".into(),
                "--stats-json".into(),
                s(&cube).into(),
            ],
            "cube.mesh",
        ),
        (
            vec![
                "mesh".into(),
                s(&cube).into(),
                "--sizing".into(),
                s(&j("cube.sol")).into(),
                "--stats-json".into(),
                s(&j("cube.sol")).into(),
            ],
            "cube.sol",
        ),
        (
            vec!["mesh".into(), s(&case).into(), "-o".into(), s(&cube).into()],
            "cube.mesh",
        ),
        (
            vec![
                "mesh".into(),
                s(&case).into(),
                "--stats-json".into(),
                s(&j("cube.sol")).into(),
            ],
            "cube.sol",
        ),
        (
            vec![
                "mesh".into(),
                s(&case).into(),
                "--stats-json".into(),
                s(&case).into(),
            ],
            "case.ron",
        ),
        (
            vec![
                "delaunay".into(),
                s(&j("p.node")).into(),
                "-o".into(),
                s(&j("p.node")).into(),
            ],
            "p.node",
        ),
    ];
    let before = snapshot(&d);
    for (args, named) in cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = cvdt(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(named) && err.contains("input"), "{args:?}: {err}");
        assert_eq!(snapshot(&d), before, "{args:?}: files changed");
    }
}

/// A folder that exists but refuses new files (`/proc`) used to fail only
/// when the mesh was written at the very end, with "No such file or
/// directory"; now it is found before the input is read (the defect of an
/// open surface is not even reached) and the message says what failed.
#[test]
fn output_folder_that_refuses_files_fails_up_front() {
    let proc_dir = Path::new("/proc");
    if !proc_dir.is_dir() || std::fs::write(proc_dir.join("cvdt-probe"), "x").is_ok() {
        return; // no read-only /proc here: nothing to test against
    }
    let (_keep, d) = inputs();
    let open = d.join("open.mesh");
    std::fs::write(
        &open,
        CUBE.replace("12\n1 3 2 1", "11\n1 3 2 1")
            .replace("4 5 8 1\n", ""),
    )
    .unwrap();
    for flag in ["-o", "--stats-json"] {
        let o = cvdt(&["mesh", s(&open), "--size", "0.3", "--quiet", flag, "/proc/x.mesh"]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{flag}: {err}");
        assert!(
            err.contains("/proc/x.mesh") && err.contains("cannot create a file in /proc"),
            "{flag}: {err}"
        );
        assert!(!err.contains("invalid surface"), "{flag}: {err}");
    }
}

/// A folder where an input file is expected: the message says it is a
/// folder (it used to say "unsupported file extension" for a folder without
/// one, or the OS's "Is a directory (os error 21)").
#[test]
fn folder_as_input_says_folder() {
    let (_keep, d) = inputs();
    for name in ["plain", "dir.stl", "dir.mesh", "dir.xyz", "dir.sol", "dir.ron"] {
        std::fs::create_dir(d.join(name)).unwrap();
    }
    let j = |name: &str| s(&d.join(name)).to_owned();
    for args in [
        vec!["mesh".to_owned(), j("plain")],
        vec!["mesh".to_owned(), j("dir.stl")],
        vec!["mesh".to_owned(), j("dir.ron")],
        vec![
            "mesh".to_owned(),
            j("cube.mesh"),
            "--sizing".to_owned(),
            j("dir.sol"),
        ],
        vec!["quality".to_owned(), j("dir.mesh")],
        vec!["quality".to_owned(), j("plain")],
        vec!["delaunay".to_owned(), j("dir.xyz")],
    ] {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = cvdt(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        let folder = args
            .iter()
            .find(|a| a.contains("dir.") || a.ends_with("plain"))
            .unwrap();
        assert!(
            err.contains(&format!("{folder}: is a folder, expected a file")),
            "{args:?}: {err}"
        );
    }
}

/// `-q` is `--quiet`.
#[test]
fn short_quiet() {
    let (_keep, d) = inputs();
    let o = cvdt(&["mesh", s(&d.join("cube.mesh")), "--size", "5", "-q"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).is_empty(), "{}", stderr(&o));
}

/// `--stats-json /dev/stdout` with stdout redirected to a file: the JSON
/// used to be written from the file's start and then overwritten by the
/// table (and, before that, the `/dev/stdout` link itself was replaced by a
/// plain file). Now both arrive, the JSON first, and the link stays.
#[test]
#[cfg(target_os = "linux")]
fn stats_json_to_redirected_stdout_keeps_both() {
    let stdout_link = Path::new("/dev/stdout");
    if !std::fs::symlink_metadata(stdout_link).is_ok_and(|m| m.file_type().is_symlink()) {
        return; // no /dev/stdout link here: nothing to test against
    }
    let (_keep, d) = inputs();
    let captured = d.join("captured.txt");
    let o = Command::new(env!("CARGO_BIN_EXE_cvdt"))
        .args(["mesh", s(&d.join("cube.mesh")), "--size", "0.5", "-q"])
        .args(["--stats-json", "/dev/stdout"])
        .stdout(std::fs::File::create(&captured).unwrap())
        .output()
        .expect("run cvdt");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(std::fs::symlink_metadata(stdout_link)
        .unwrap()
        .file_type()
        .is_symlink());
    let text = std::fs::read_to_string(&captured).unwrap();
    let json_end = text.find("\n}").expect("the JSON object") + 2;
    let json: serde_json::Value = serde_json::from_str(&text[..json_end]).expect("JSON first");
    assert!(json.get("ccvdt_local").is_some(), "{json}");
    assert!(text[json_end..].contains("Elements number"), "{text}");
}
