//! End-to-end tests of `cvdt quality` through the built binary: JSON agrees
//! with an independent computation (own .mesh parser, Q from
//! inradius = 3V / total face area), and bad input / usage map to exit
//! statuses 1 and 2; the `--stats-json` object of `cvdt mesh` and
//! `cvdt delaunay` (counts as JSON integers, measurements as floats).

use std::path::Path;

use glam::DVec3;

mod common;
use common::*;

/// A deliberately tiny Medit reader: whitespace tokens, `#` comments,
/// only the Vertices and Tetrahedra sections (1-based indices).
fn parse_medit(text: &str) -> (Vec<DVec3>, Vec<[usize; 4]>) {
    let tokens: Vec<&str> = text
        .lines()
        .map(|l| l.split('#').next().unwrap())
        .flat_map(str::split_whitespace)
        .collect();
    let section = |name: &str| -> (usize, usize) {
        let k = tokens
            .iter()
            .position(|t| t.eq_ignore_ascii_case(name))
            .unwrap_or_else(|| panic!("no {name}"));
        (tokens[k + 1].parse().unwrap(), k + 2)
    };
    let (nv, mut at) = section("Vertices");
    let mut points = Vec::with_capacity(nv);
    for _ in 0..nv {
        let c: Vec<f64> = tokens[at..at + 3].iter().map(|t| t.parse().unwrap()).collect();
        points.push(DVec3::new(c[0], c[1], c[2]));
        at += 4;
    }
    let (nt, mut at) = section("Tetrahedra");
    let mut tets = Vec::with_capacity(nt);
    for _ in 0..nt {
        let v: Vec<usize> = tokens[at..at + 4]
            .iter()
            .map(|t| t.parse::<usize>().unwrap() - 1)
            .collect();
        tets.push([v[0], v[1], v[2], v[3]]);
        at += 5;
    }
    (points, tets)
}

/// Q = 2√6 · (3|V| / Σ face areas) / longest edge.
fn q_by_face_areas(p: [DVec3; 4]) -> f64 {
    let vol = ((p[1] - p[0]).dot((p[2] - p[0]).cross(p[3] - p[0])) / 6.0).abs();
    let area = |a: DVec3, b: DVec3, c: DVec3| 0.5 * (b - a).cross(c - a).length();
    let total =
        area(p[1], p[2], p[3]) + area(p[0], p[2], p[3]) + area(p[0], p[1], p[3]) + area(p[0], p[1], p[2]);
    let mut h: f64 = 0.0;
    for i in 0..4 {
        for j in i + 1..4 {
            h = h.max(p[i].distance(p[j]));
        }
    }
    2.0 * 6f64.sqrt() * (3.0 * vol / total) / h
}

#[test]
fn quality_json_matches_independent_computation() {
    let path = fixture("paper1_cube_gmsh_volume.mesh");
    let out = cvdt(&["quality", path.to_str().unwrap(), "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON");

    let (points, tets) = parse_medit(&std::fs::read_to_string(&path).unwrap());
    let qs: Vec<f64> = tets
        .iter()
        .map(|t| q_by_face_areas(t.map(|v| points[v])))
        .collect();
    let q_min = qs.iter().copied().fold(f64::INFINITY, f64::min);
    let q_avg = qs.iter().sum::<f64>() / qs.len() as f64;

    assert_eq!(json["elements"].as_u64(), Some(tets.len() as u64));
    let got_min = json["q_min"].as_f64().unwrap();
    let got_avg = json["q_avg"].as_f64().unwrap();
    assert!((got_min - q_min).abs() < 1e-9, "q_min {got_min} vs {q_min}");
    assert!((got_avg - q_avg).abs() < 1e-9, "q_avg {got_avg} vs {q_avg}");

    // The bins partition the elements, with the paper's boundaries.
    let bins = json["bins"].as_object().unwrap();
    let count = |lo: f64, hi: f64| qs.iter().filter(|&&q| q > lo && q <= hi).count() as u64;
    assert_eq!(bins["q_0.7_1.0"].as_u64(), Some(count(0.7, f64::INFINITY)));
    assert_eq!(bins["q_0.4_0.7"].as_u64(), Some(count(0.4, 0.7)));
    assert_eq!(bins["q_0.1_0.4"].as_u64(), Some(count(0.1, 0.4)));
    assert_eq!(bins["q_0.0_0.1"].as_u64(), Some(count(f64::NEG_INFINITY, 0.1)));
    let good = 100.0 * qs.iter().filter(|&&q| q > 0.4).count() as f64 / qs.len() as f64;
    assert!((json["good_pct"].as_f64().unwrap() - good).abs() < 1e-9);

    let mut used: Vec<usize> = tets.iter().flatten().copied().collect();
    used.sort_unstable();
    used.dedup();
    assert_eq!(json["vertices"].as_u64(), Some(used.len() as u64));
    let dmin = json["dihedral_min_deg"].as_f64().unwrap();
    let dmax = json["dihedral_max_deg"].as_f64().unwrap();
    assert!(
        0.0 < dmin && dmin < 70.53 && 70.53 < dmax && dmax < 180.0,
        "{dmin} {dmax}"
    );
}

#[test]
fn quality_table_has_the_paper_rows() {
    let path = fixture("paper1_cube_gmsh_volume.mesh");
    let out = cvdt(&["quality", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    let (_, tets) = parse_medit(&std::fs::read_to_string(&path).unwrap());
    let labels = [
        "Elements number",
        "0.7 < Q <= 1.0",
        "0.4 < Q <= 0.7",
        "0.1 < Q <= 0.4",
        "0.0 <= Q <= 0.1",
        "Q_min",
        "Bad elements (%)",
        "Good elements (%)",
        "Average quality",
    ];
    let rows: Vec<&str> = text.lines().skip(2).collect();
    for (row, label) in rows.iter().zip(labels) {
        assert!(row.starts_with(label), "{row:?} should be {label:?} in\n{text}");
    }
    assert!(rows[0].ends_with(&format!(" {}", tets.len())), "{text}");

    let md = cvdt(&["quality", path.to_str().unwrap(), "--markdown"]);
    assert_eq!(md.status.code(), Some(0));
    let md = String::from_utf8(md.stdout).unwrap();
    assert!(md.starts_with("|  | paper1_cube_gmsh_volume.mesh |"), "{md}");
    assert!(
        md.contains(&format!("| Elements number | {} |", tets.len())),
        "{md}"
    );
}

#[test]
fn missing_file_is_bad_input_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("does-not-exist.mesh");
    let out = cvdt(&["quality", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("does-not-exist.mesh"), "{}", stderr(&out));
    assert!(out.stdout.is_empty());
}

#[test]
fn malformed_file_is_bad_input_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("broken.mesh");
    // Announces 3 vertices, gives 2 and a word.
    std::fs::write(
        &path,
        "MeshVersionFormatted 2\nDimension 3\nVertices\n3\n0 0 0 0\n1 0 0 0\nbanana\nEnd\n",
    )
    .unwrap();
    let out = cvdt(&["quality", path.to_str().unwrap(), "--json"]);
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert!(err.contains("broken.mesh"), "{err}");
    assert!(err.contains("line"), "the message says where: {err}");
    assert!(out.stdout.is_empty());
}

#[test]
fn surface_mesh_is_bad_input() {
    let path = fixture("paper1_cube.mesh");
    let out = cvdt(&["quality", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let err = stderr(&out);
    assert!(
        err.contains("paper1_cube.mesh") && err.contains("no tetrahedra"),
        "{err}"
    );
}

#[test]
fn negatively_oriented_tets_measure_the_same() {
    let dir = tempfile::tempdir().unwrap();
    let body = |tets: &str| {
        format!(
            "MeshVersionFormatted 2\nDimension 3\nVertices\n5\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\n1 1 1 0\nTetrahedra\n2\n{tets}End\n"
        )
    };
    let pos = dir.path().join("pos.mesh");
    let neg = dir.path().join("neg.mesh");
    std::fs::write(&pos, body("1 2 3 4 1\n2 3 4 5 1\n")).unwrap();
    std::fs::write(&neg, body("2 1 3 4 1\n3 2 4 5 1\n")).unwrap();
    let run = |p: &Path| {
        let o = cvdt(&["quality", p.to_str().unwrap(), "--json"]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    let (a, b) = (run(&pos), run(&neg));
    assert_eq!(a, b);
    assert_eq!(a["elements"], 2);
    assert_eq!(a["vertices"], 5);
}

#[test]
fn bad_flag_and_missing_argument_exit_2() {
    let path = fixture("paper1_cube_gmsh_volume.mesh");
    let out = cvdt(&["quality", path.to_str().unwrap(), "--bogus"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--bogus"), "{}", stderr(&out));
    assert_eq!(cvdt(&["quality"]).status.code(), Some(2));
    assert_eq!(cvdt(&["no-such-command"]).status.code(), Some(2));
    assert_eq!(cvdt(&["--help"]).status.code(), Some(0));
}

#[test]
fn mesh_and_delaunay_report_bad_input_with_exit_1() {
    let dir = tempfile::tempdir().unwrap();
    // An open surface: one triangle missing from a tetrahedron's boundary.
    let open = dir.path().join("open.mesh");
    std::fs::write(
        &open,
        "MeshVersionFormatted 2\nDimension 3\nVertices\n4\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\nTriangles\n3\n1 3 2 1\n1 2 4 1\n2 3 4 1\nEnd\n",
    )
    .unwrap();
    let out_mesh = dir.path().join("out.mesh");
    let out = cvdt(&[
        "mesh",
        open.to_str().unwrap(),
        "-o",
        out_mesh.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("open.mesh"), "{}", stderr(&out));
    assert!(!out_mesh.exists(), "nothing written on failure");
    // Coplanar points have no tetrahedralization.
    let flat = dir.path().join("flat.xyz");
    std::fs::write(&flat, "0 0 0\n1 0 0\n0 1 0\n1 1 0\n2 3 0\n").unwrap();
    let out = cvdt(&["delaunay", flat.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("coplanar"), "{}", stderr(&out));
}

#[test]
fn delaunay_writes_the_contract_json() {
    let dir = tempfile::tempdir().unwrap();
    let pts = dir.path().join("p.xyz");
    let mut text = String::new();
    for i in 0..5 {
        for j in 0..5 {
            for k in 0..5 {
                text.push_str(&format!("{i} {j} {k}\n"));
            }
        }
    }
    text.push_str("0 0 0\n");
    std::fs::write(&pts, text).unwrap();
    let json = dir.path().join("s.json");
    let node = dir.path().join("out.node");
    let out = cvdt(&[
        "delaunay",
        pts.to_str().unwrap(),
        "--stats-json",
        json.to_str().unwrap(),
        "-o",
        node.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["points"], 125);
    assert_eq!(v["duplicates"], 1);
    // A 4x4x4 block of unit cubes: the tets fill volume 64; every
    // triangulation of a lattice cube uses at least 5 tets.
    assert!(v["tets"].as_u64().unwrap() >= 5 * 64);
    assert!(v["seconds"].as_f64().unwrap() >= 0.0);
    assert!(node.exists() && dir.path().join("out.ele").exists());
}

#[test]
fn inconsistent_outputs_exit_2() {
    let out = cvdt(&["mesh", "cube.stl", "-o", "x.mesh", "--stats-json", "x.mesh"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let out = cvdt(&["delaunay", "p.xyz", "-o", "x.txt"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("x.txt"), "{}", stderr(&out));
}

#[test]
fn quality_output_is_deterministic() {
    let path = fixture("paper1_cube_gmsh_volume.mesh");
    let a = cvdt(&["quality", path.to_str().unwrap(), "--json"]);
    let b = cvdt(&["quality", path.to_str().unwrap(), "--json"]);
    assert_eq!(a.status.code(), Some(0));
    assert_eq!(a.stdout, b.stdout);
}

#[test]
fn quality_rejects_inverted_and_degenerate_elements() {
    let dir = tempfile::tempdir().unwrap();
    let head = "MeshVersionFormatted 2\nDimension 3\nVertices\n5\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\n1 1 1 0\nTetrahedra\n";
    // The same tetrahedron in both orientations: one is inverted.
    let inv = dir.path().join("inverted.mesh");
    std::fs::write(&inv, format!("{head}2\n1 2 3 4 1\n1 3 2 4 1\nEnd\n")).unwrap();
    let out = cvdt(&["quality", inv.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("inverted.mesh") && stderr(&out).contains("tetrahedron 2"),
        "{}",
        stderr(&out)
    );
    // A repeated vertex: zero volume.
    let flat = dir.path().join("flat.mesh");
    std::fs::write(&flat, format!("{head}1\n1 2 3 3 1\nEnd\n")).unwrap();
    let out = cvdt(&["quality", flat.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("degenerate"), "{}", stderr(&out));
    // Tetrahedron 1 of a 7131-element mesh inverted: it is named, with its
    // line, not tetrahedron 2 "against tetrahedron 1's" orientation; in
    // TetGen files, with its line in the .ele.
    let text = std::fs::read_to_string(fixture("paper1_cube_gmsh_volume.mesh")).unwrap();
    let text = text.replacen("\n1324 1176 882 1383 1\n", "\n1176 1324 882 1383 1\n", 1);
    let one = dir.path().join("one.mesh");
    std::fs::write(&one, &text).unwrap();
    let out = cvdt(&["quality", s(&one)]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert_eq!(
        stderr(&out),
        format!(
            "cvdt: error: {}: 1 tetrahedron is inverted: oriented against the other 7130 tetrahedra (an \
             inverted or overlapping element): tetrahedron 1 (line 1824, vertices [1176, 1324, 882, 1383], \
             1-based)\n",
            one.display()
        )
    );
    let node = dir.path().join("one.node");
    let m = cvdt_io::read_volume(&one).unwrap();
    cvdt_io::write_volume(&node, &m, &cvdt_io::Fields::default()).unwrap();
    let out = cvdt(&["quality", s(&node)]);
    assert!(
        stderr(&out).contains(&format!(
            "tetrahedron 1 (line 3 of {}, vertices",
            node.with_extension("ele").display()
        )),
        "{}",
        stderr(&out)
    );
    // Seven of them: the count, the first five and how many more.
    let original = std::fs::read_to_string(fixture("paper1_cube_gmsh_volume.mesh")).unwrap();
    let mut lines: Vec<String> = original.lines().map(str::to_owned).collect();
    let first = lines.iter().position(|l| l == "Tetrahedra").unwrap() + 2;
    for k in [0, 10, 20, 30, 40, 50, 60] {
        let v: Vec<&str> = lines[first + k].split(' ').collect();
        lines[first + k] = format!("{} {} {} {} {}", v[1], v[0], v[2], v[3], v[4]);
    }
    std::fs::write(&one, lines.join("\n")).unwrap();
    let err = stderr(&cvdt(&["quality", s(&one)]));
    assert!(
        err.contains("7 tetrahedra are inverted: oriented against the other 7124 tetrahedra")
            && err.contains("tetrahedron 41 (line 1864,")
            && !err.contains("tetrahedron 51 (")
            && err.ends_with(" and 2 more\n"),
        "{err}"
    );
    // Consistently negative orientation (another tool's convention) is fine.
    let neg = dir.path().join("negative.mesh");
    std::fs::write(&neg, format!("{head}2\n1 3 2 4 1\n2 3 5 4 1\nEnd\n")).unwrap();
    assert_eq!(cvdt(&["quality", neg.to_str().unwrap()]).status.code(), Some(0));
}

#[test]
fn nothing_is_written_when_the_stats_file_cannot_be() {
    let dir = tempfile::tempdir().unwrap();
    let out_mesh = dir.path().join("out.mesh");
    let bad_json = dir.path().join("no-such-dir").join("s.json");
    let case = fixture("torus.ron");
    let out = cvdt(&[
        "mesh",
        case.to_str().unwrap(),
        "--size",
        "0.4",
        "--until",
        "initial",
        "--quiet",
        "-o",
        out_mesh.to_str().unwrap(),
        "--stats-json",
        bad_json.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("s.json"), "{}", stderr(&out));
    assert!(
        !out_mesh.exists(),
        "the mesh must not be written when the run fails"
    );
    let leftovers: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert!(leftovers.is_empty(), "no temporary files left: {leftovers:?}");
}

/// `--stats-json`: counts (the bins, `elements`, `iterations` and every
/// stage counter: Steiner points, flips, dropped vertices, …) are JSON
/// integers and measurements floats, `0.0` when zero; the counters used to
/// be written as floats (`"flips_32": 639.0`).
#[test]
fn stats_json_counts_are_integers_and_measurements_floats() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("s.json");
    let case = fixture("paper1_cube.ron");
    let o = cvdt(&[
        "mesh",
        s(&case),
        "-q",
        "--lloyd-iters",
        "3",
        "--stats-json",
        s(&json),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let measurement = |key: &str| {
        [
            "q_min",
            "q_avg",
            "bad_pct",
            "good_pct",
            "dihedral_min_deg",
            "dihedral_max_deg",
            "seconds",
            "lloyd_d",
            "lloyd_f",
            "lloyd_ms_per_iteration",
            "sizing_growth",
        ]
        .contains(&key)
            || key.ends_with("_seconds")
            || key.starts_with("edge_h_")
    };
    let mut counts = std::collections::BTreeSet::new();
    let stages = v.as_object().unwrap();
    assert_eq!(stages.len(), 3, "{v}");
    for (stage, fields) in stages {
        for (key, x) in fields.as_object().unwrap() {
            if key == "bins" {
                assert!(
                    x.as_object().unwrap().values().all(|n| n.is_u64()),
                    "{stage}.bins = {x}"
                );
            } else if measurement(key) {
                assert!(x.is_f64(), "{stage}.{key} = {x}, not a float");
            } else {
                assert!(x.is_u64(), "{stage}.{key} = {x}, not an integer");
                counts.insert(key.as_str());
            }
        }
    }
    for key in [
        "elements",
        "iterations",
        "steiner_points",
        "refine_rounds",
        "lloyd_dropped",
        "lloyd_boundary_moved",
        "flips_32",
    ] {
        assert!(counts.contains(key), "no count {key} in {v}");
    }
    assert!(v["ccvdt"]["lloyd_d"].is_f64() && v["initial"]["edge_h_volume"].is_f64());
}

/// `--size H`: the mean length of the edges inside the volume and of those
/// on its boundary (faces of one tetrahedron only: this Gmsh file lists no
/// triangles), over H, recomputed here from the parsed tetrahedra.
#[test]
fn quality_with_a_size_measures_edges_over_h() {
    let path = fixture("paper1_cube_gmsh_volume.mesh");
    let (points, tets) = parse_medit(&std::fs::read_to_string(&path).unwrap());
    let mut faces = std::collections::BTreeMap::new();
    for t in &tets {
        for skip in 0..4 {
            let mut f: Vec<usize> = (0..4).filter(|&k| k != skip).map(|k| t[k]).collect();
            f.sort_unstable();
            *faces.entry(f).or_insert(0) += 1;
        }
    }
    let key = |a: usize, b: usize| (a.min(b), a.max(b));
    let surface: std::collections::BTreeSet<_> = faces
        .iter()
        .filter(|(_, &n)| n == 1)
        .flat_map(|(f, _)| [key(f[0], f[1]), key(f[0], f[2]), key(f[1], f[2])])
        .collect();
    let edges: std::collections::BTreeSet<_> = tets
        .iter()
        .flat_map(|t| (0..4).flat_map(move |a| (a + 1..4).map(move |b| key(t[a], t[b]))))
        .collect();
    let h = 0.1;
    let mean = |on_surface: bool| {
        let lens: Vec<f64> = edges
            .iter()
            .filter(|e| surface.contains(e) == on_surface)
            .map(|&(a, b)| (points[a] - points[b]).length() / h)
            .collect();
        lens.iter().sum::<f64>() / lens.len() as f64
    };
    let o = cvdt(&["quality", path.to_str().unwrap(), "--size", "0.1", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for (key, on_surface) in [("edge_h_volume", false), ("edge_h_surface", true)] {
        let got = json[key].as_f64().unwrap_or_else(|| panic!("{key} missing"));
        let want = mean(on_surface);
        assert!((got - want).abs() < 1e-9 * want, "{key}: {got} vs {want}");
    }
    // A case whose sizes are per surface vertex cannot size a foreign mesh.
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("per_vertex.ron");
    std::fs::copy(fixture("shell.mesh"), dir.path().join("shell.mesh")).unwrap();
    std::fs::write(
        &case,
        r#"Case(surface: "shell.mesh", config: (sizing: Some(Values([]))))"#,
    )
    .unwrap();
    let o = cvdt(&[
        "quality",
        path.to_str().unwrap(),
        "--case",
        case.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("the case's sizing is per-vertex sizes (Values), not in closed form"),
        "{}",
        stderr(&o)
    );
    // Nor a `.sol` file's: that case does give sizes (it used to be told
    // "the case gives no sizing field", the message of `sizing: None`).
    let pv = dir.path().join("pv.ron");
    for f in ["paper1_cube.mesh", "paper1_cube.sol"] {
        std::fs::copy(fixture(f), dir.path().join(f)).unwrap();
    }
    std::fs::write(
        &pv,
        r#"Case(surface: "paper1_cube.mesh", config: (sizing: Some(PerVertex("paper1_cube.sol"))))"#,
    )
    .unwrap();
    let o = cvdt(&["quality", path.to_str().unwrap(), "--case", s(&pv)]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&format!(
            "{}: the case's sizing is per-vertex sizes (paper1_cube.sol), not in closed form",
            pv.display()
        )) && err.contains("use --size")
            && !err.contains("gives no sizing"),
        "{err}"
    );
}

/// `--case` measures against the field `cvdt mesh` used for the case, its
/// gradation limit included: the figures equal the mesh's own stats.
#[test]
fn quality_with_a_graded_case_matches_the_mesh_stats() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(fixture("paper1_cube.mesh"), dir.path().join("paper1_cube.mesh")).unwrap();
    let case = std::fs::read_to_string(fixture("paper1_cube.ron"))
        .unwrap()
        .replacen("config: (", "config: ( gradation: Some(0.05),", 1);
    let case_path = dir.path().join("graded.ron");
    std::fs::write(&case_path, case).unwrap();
    let (out, stats) = (dir.path().join("out.mesh"), dir.path().join("s.json"));
    let o = cvdt(&[
        "mesh",
        case_path.to_str().unwrap(),
        "--until",
        "initial",
        "--quiet",
        "-o",
        out.to_str().unwrap(),
        "--stats-json",
        stats.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mesh_stats: serde_json::Value = serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
    let o = cvdt(&[
        "quality",
        out.to_str().unwrap(),
        "--case",
        case_path.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let q: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in ["edge_h_volume", "edge_h_surface"] {
        let (a, b) = (
            q[key].as_f64().unwrap(),
            mesh_stats["initial"][key].as_f64().unwrap(),
        );
        assert!((a - b).abs() < 1e-9 * b, "{key}: quality {a} vs mesh {b}");
    }
}

/// A TetGen `.node` without its `.ele` is a point set: the message names
/// the missing `.ele` (it used to ask for a Medit "Tetrahedra section").
#[test]
fn node_without_ele_names_the_missing_ele() {
    let dir = tempfile::tempdir().unwrap();
    let node = dir.path().join("pts.node");
    std::fs::write(&node, "4 3 0 0\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n").unwrap();
    let o = cvdt(&["quality", node.to_str().unwrap()]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    let ele = dir.path().join("pts.ele");
    assert!(
        err.contains(&format!("{}: no tetrahedra", node.display()))
            && err.contains(&format!("{} does not exist", ele.display())),
        "{err}"
    );
}

/// A bad `--case` is named once, as `cvdt mesh` names it ("t.ron: t.ron:
/// 1:43: ..." before), and a file the case names is said to be one.
#[test]
fn bad_case_is_named_once() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("m.mesh");
    std::fs::copy(fixture("paper1_cube_gmsh_volume.mesh"), &mesh).unwrap();
    let typo = dir.path().join("typo.ron");
    std::fs::write(&typo, "Case(surface: \"s.mesh\", config: (sizng: None))").unwrap();
    let missing = dir.path().join("missing.ron");
    std::fs::write(&missing, "Case(surface: \"nope.mesh\")").unwrap();
    for (case, what) in [(&typo, "sizng"), (&missing, "a file this case names")] {
        let o = cvdt(&[
            "quality",
            mesh.to_str().unwrap(),
            "--case",
            case.to_str().unwrap(),
        ]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert_eq!(err.matches(case.to_str().unwrap()).count(), 1, "{err}");
        assert!(err.contains(what), "{err}");
    }
}

/// Standard output closed before cvdt writes (a pipe into a reader that
/// has quit): `print!` panicked with exit 101; the output now just stops,
/// exit 0, nothing on stderr. A full disk is an error naming stdout.
#[test]
fn closed_or_full_stdout_does_not_panic() {
    use std::process::{Command, Stdio};
    let mesh = fixture("paper1_cube_gmsh_volume.mesh");
    let mut child = Command::new(env!("CARGO_BIN_EXE_cvdt"))
        .args(["quality", s(&mesh)])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).is_empty(), "{}", stderr(&o));
    // Only where /dev/full is the device (a sandbox's /dev may lack it,
    // and creating it would make a plain file that takes every write).
    use std::os::unix::fs::FileTypeExt;
    let device = std::fs::metadata("/dev/full").is_ok_and(|m| m.file_type().is_char_device());
    if let Some(full) = device
        .then(|| std::fs::OpenOptions::new().write(true).open("/dev/full").ok())
        .flatten()
    {
        let o = Command::new(env!("CARGO_BIN_EXE_cvdt"))
            .args(["config"])
            .stdout(full)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        assert!(stderr(&o).contains("standard output"), "{}", stderr(&o));
    }
}
