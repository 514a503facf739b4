//! End-to-end tests of `cvdt delaunay` through the built binary: the
//! written mesh holds exactly the vertices of the tetrahedralization, with
//! merged duplicates counted in the statistics but not written.

use std::collections::BTreeSet;
use std::path::Path;

mod common;
use common::*;

/// `n` points in general position in the unit cube (xorshift, fixed seed).
fn random_points(n: usize) -> Vec<[f64; 3]> {
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n).map(|_| [next(), next(), next()]).collect()
}

fn write_xyz(path: &Path, points: &[[f64; 3]]) {
    let text: String = points
        .iter()
        .map(|p| format!("{:?} {:?} {:?}\n", p[0], p[1], p[2]))
        .collect();
    std::fs::write(path, text).unwrap();
}

/// Runs `cvdt delaunay` on `points` with `.node` output and stats; returns
/// the written mesh and the statistics.
fn delaunay(dir: &Path, name: &str, points: &[[f64; 3]]) -> (cvdt_io::VolumeMesh, serde_json::Value) {
    let xyz = dir.join(format!("{name}.xyz"));
    write_xyz(&xyz, points);
    let node = dir.join(format!("{name}.node"));
    let json = dir.join(format!("{name}.json"));
    let o = cvdt(&["delaunay", s(&xyz), "-o", s(&node), "--stats-json", s(&json)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let stats = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    (cvdt_io::read_volume(&node).unwrap(), stats)
}

/// Each tetrahedron as the set of its corners' coordinates (bit patterns).
fn tets_by_coordinates(m: &cvdt_io::VolumeMesh) -> BTreeSet<[[u64; 3]; 4]> {
    m.tets
        .iter()
        .map(|t| {
            let mut c = t.map(|v| m.points[v as usize].to_array().map(f64::to_bits));
            c.sort_unstable();
            c
        })
        .collect()
}

/// Merged duplicates used to be written as vertices on no tetrahedron.
#[test]
fn duplicates_are_counted_but_not_written() {
    let dir = tempfile::tempdir().unwrap();
    let unique = random_points(60);
    // Every fifth point again, interleaved (so later points move in the
    // list), and the first one twice more at the end.
    let mut with_dups = Vec::new();
    for (i, p) in unique.iter().enumerate() {
        with_dups.push(*p);
        if i % 5 == 0 {
            with_dups.push(*p);
        }
    }
    with_dups.extend([unique[0], unique[0]]);
    let dups = with_dups.len() - unique.len();
    assert_eq!(dups, 14);
    let (plain, plain_stats) = delaunay(dir.path(), "unique", &unique);
    let (merged, stats) = delaunay(dir.path(), "dups", &with_dups);
    assert_eq!(stats["duplicates"], dups);
    assert_eq!(plain_stats["duplicates"], 0);
    assert_eq!(stats["points"], unique.len());
    assert_eq!(stats["tets"], plain_stats["tets"]);
    assert_eq!(merged.tets.len(), plain.tets.len());
    assert_eq!(merged.tets.len() as u64, stats["tets"].as_u64().unwrap());
    // Exactly the vertices of the tetrahedralization, every one used.
    assert_eq!(merged.points.len(), unique.len());
    let mut used = vec![false; merged.points.len()];
    for &v in merged.tets.iter().flatten() {
        used[v as usize] = true;
    }
    assert!(used.iter().all(|&u| u), "a written vertex is on no tetrahedron");
    // The same tetrahedra (points in general position: one Delaunay
    // tetrahedralization), so the indices point at the right coordinates.
    assert_eq!(tets_by_coordinates(&merged), tets_by_coordinates(&plain));
}

/// The summary line counts in the singular too: four points used to make
/// "1 tetrahedra".
#[test]
fn the_summary_says_one_tetrahedron() {
    let dir = tempfile::tempdir().unwrap();
    let xyz = dir.path().join("t.xyz");
    write_xyz(
        &xyz,
        &[
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, 1.0],
        ],
    );
    let o = cvdt(&["delaunay", s(&xyz)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    assert!(
        out.starts_with("4 points (1 duplicate merged), 1 tetrahedron, "),
        "{out}"
    );
}

/// With -o, `cvdt delaunay` says what it wrote on stderr, as `cvdt mesh`
/// does; without, it writes and says nothing of the kind.
#[test]
fn the_written_files_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let xyz = dir.path().join("t.xyz");
    write_xyz(
        &xyz,
        &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    );
    let node = dir.path().join("t.node");
    let o = cvdt(&["delaunay", s(&xyz), "-o", s(&node)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("wrote ") && err.contains("t.node") && err.contains("(1 tetrahedron)"),
        "{err}"
    );
    let o = cvdt(&["delaunay", s(&xyz)]);
    assert!(!stderr(&o).contains("wrote"), "{}", stderr(&o));
}
