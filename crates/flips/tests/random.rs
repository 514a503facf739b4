//! Randomised tests of the flips (Du–Wang 2003 §5; Joe 1995;
//! Freitag–Ollivier-Gooch 1997) and the LOCAL baseline: thousands of legal
//! flips in random order on a random Delaunay mesh with some constrained
//! faces, then the quality-driven schedule and the constrained Laplacian
//! smoothing, each checked for validity, constraint and region preservation,
//! volume and quality monotonicity. Fixed seeds only.

mod common;

use common::*;
use cvdt_flips::{
    flip23, flip32, flip44, local_baseline, optimise, FlipConfig, FlipError, LocalConfig, TET_EDGES,
};
use cvdt_test_support::{random_points, SplitMix64};
use cvdt_tetmesh::{CheckOptions, TetFace, TetId, TetMesh, VertKind};
use glam::DVec3;

fn random_mesh(n: usize, seed: u64) -> TetMesh {
    domain_mesh(&random_points(n, seed, DVec3::ZERO, DVec3::ONE))
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-11 * a.abs().max(b.abs())
}

#[test]
fn thousands_of_random_legal_flips_keep_every_invariant() {
    let mut rng = SplitMix64::new(0xF11F);
    // Random points plus a coarse lattice, so octahedra (4-4) occur too.
    let mut pts = random_points(250, 7, DVec3::ZERO, DVec3::ONE);
    for i in 0..4 {
        for j in 0..4 {
            for k in 0..4 {
                pts.push(DVec3::new(i as f64, j as f64, k as f64) / 3.0 * 0.999 + 0.0005);
            }
        }
    }
    let mut mesh = domain_mesh(&pts);
    constrain_some(&mut mesh, 40, &mut rng);
    let constrained = constrained_faces(&mesh);
    assert_eq!(constrained.len(), 40);
    let hull = hull_tets(&mesh);
    let vol = six_domain_volume(&mesh);
    let mut counts = [0usize; 3];
    let mut refused_constrained = 0;
    let mut attempts = 0;
    while counts.iter().sum::<usize>() < 4000 && attempts < 400_000 {
        attempts += 1;
        let t = TetId((rng.next_u64() % mesh.num_tet_slots() as u64) as u32);
        if !mesh.is_live(t) {
            continue;
        }
        let kind = (rng.next_u64() % 3) as usize;
        let [i, j] = TET_EDGES[(rng.next_u64() % 6) as usize];
        let v = mesh.tet(t);
        let result = match kind {
            0 => flip23(&mut mesh, TetFace::new(t, i)).map(|n| assert_new(&mesh, &n)),
            1 => flip32(&mut mesh, t, v[i], v[j]).map(|n| assert_new(&mesh, &n)),
            _ => {
                let d = (rng.next_u64() % 2) as usize;
                flip44(&mut mesh, t, v[i], v[j], d).map(|n| assert_new(&mesh, &n))
            }
        };
        match result {
            Ok(()) => counts[kind] += 1,
            Err(FlipError::Constrained) => refused_constrained += 1,
            Err(_) => {}
        }
        if result.is_ok() && counts.iter().sum::<usize>() % 100 == 0 {
            mesh.check(CheckOptions::closed()).expect("valid after a batch");
            assert_eq!(constrained_faces(&mesh), constrained, "constrained faces changed");
            assert_eq!(hull_tets(&mesh), hull, "hull touched");
            assert!(close(six_domain_volume(&mesh), vol), "volume changed");
            assert!(mesh.domain_tets().all(|t| !mesh.is_hull(t)));
        }
    }
    mesh.check(CheckOptions::closed()).unwrap();
    assert_eq!(constrained_faces(&mesh), constrained);
    assert!(counts.iter().all(|&c| c > 20), "every kind happened: {counts:?}");
    assert!(refused_constrained > 0);
    assert_eq!(
        counts.iter().sum::<usize>(),
        4000,
        "{counts:?} in {attempts} attempts"
    );
}

#[test]
fn optimise_never_lowers_the_worst_quality_and_is_deterministic() {
    let mut mesh = random_mesh(2000, 11);
    let mut rng = SplitMix64::new(3);
    constrain_some(&mut mesh, 30, &mut rng);
    // Two regions split by a plane through tetrahedron centroids.
    let tets: Vec<TetId> = mesh.finite_tets().collect();
    for &t in &tets {
        let c: DVec3 = mesh.tet(t).iter().map(|&v| mesh.point(v)).sum::<DVec3>() / 4.0;
        mesh.set_region(t, if c.x < 0.5 { 1 } else { 2 });
    }
    let region_vol = |m: &TetMesh, r: u32| -> f64 {
        m.domain_tets()
            .filter(|&t| m.region(t) == r)
            .map(|t| six_volume(m, t))
            .sum()
    };
    let (v1, v2) = (region_vol(&mesh, 1), region_vol(&mesh, 2));
    let constrained = constrained_faces(&mesh);
    let hull = hull_tets(&mesh);
    let q0 = min_q(&mesh);
    let mut copy = mesh.clone();

    let report = optimise(&mut mesh, &FlipConfig::default());
    mesh.check(CheckOptions::closed()).unwrap();
    assert_eq!(report.min_q_before, q0);
    assert!(report.min_q_after >= report.min_q_before);
    // (The worst elements of a random point set are slivers on the hull,
    // which no flip may touch, so the minimum need not rise here; the
    // hand-built tests check a strict rise.)
    assert!(report.bad_after < report.bad_before, "{report:?}");
    assert_eq!(min_q(&mesh), report.min_q_after);
    assert!(report.flips32 > 0 && report.flips44 > 0, "{report:?}");
    assert!(report.passes >= 2, "{report:?}");
    assert!(close(region_vol(&mesh, 1), v1) && close(region_vol(&mesh, 2), v2));
    assert_eq!(constrained_faces(&mesh), constrained);
    assert_eq!(hull_tets(&mesh), hull);

    // Same input, same output, token by token.
    let again = optimise(&mut copy, &FlipConfig::default());
    assert_eq!(again, report);
    assert_eq!(copy.tet_records(), mesh.tet_records());

    // A second run finds nothing left to do.
    let idle = optimise(&mut mesh, &FlipConfig::default());
    assert_eq!(idle.flips(), 0, "{idle:?}");
}

/// Random interior points inside a cube whose faces carry a square lattice:
/// the hull is exactly planar, so the worst elements are inside.
fn caged_mesh(n: usize, seed: u64) -> TetMesh {
    let mut pts = random_points(n, seed, DVec3::splat(0.1), DVec3::splat(0.9));
    let m = 6;
    for i in 0..=m {
        for j in 0..=m {
            for k in 0..=m {
                let on_face = [i, j, k].iter().any(|&c| c == 0 || c == m);
                if on_face {
                    pts.push(DVec3::new(i as f64, j as f64, k as f64) / m as f64);
                }
            }
        }
    }
    domain_mesh(&pts)
}

#[test]
fn optimise_strictly_raises_the_worst_quality_inside_a_cage() {
    for seed in [1, 2, 3] {
        let mut mesh = caged_mesh(600, seed);
        let vol = six_domain_volume(&mesh);
        let report = optimise(&mut mesh, &FlipConfig::default());
        mesh.check(CheckOptions::closed()).unwrap();
        assert!(
            report.min_q_after > report.min_q_before,
            "seed {seed}: {report:?}"
        );
        assert!(close(six_domain_volume(&mesh), vol));
    }
}

#[test]
fn optimise_with_the_paper_threshold_only_touches_bad_elements() {
    let mut mesh = random_mesh(1500, 5);
    let cfg = FlipConfig {
        bad_quality: 0.1,
        ..FlipConfig::default()
    };
    let report = optimise(&mut mesh, &cfg);
    mesh.check(CheckOptions::closed()).unwrap();
    assert!(report.bad_before > 0);
    assert!(report.bad_after < report.bad_before, "{report:?}");
    assert!(report.min_q_after >= report.min_q_before);
    // Work proportional to the bad elements: at most 10 candidates per bad
    // element and per pass, plus those around each flip.
    assert!(report.candidates <= 10 * (report.bad_before + 40 * report.flips()) * report.passes);
}

#[test]
fn local_baseline_never_inverts_never_moves_constrained_vertices() {
    let mut mesh = random_mesh(1200, 21);
    // Fix a slab of vertices; the hull vertices are free by kind but must
    // not move either (their star holds hull tetrahedra).
    for v in 0..mesh.num_points() as u32 {
        let v = cvdt_tetmesh::VertId(v);
        if mesh.point(v).x < 0.3 {
            mesh.set_vert_kind(v, VertKind::Fixed);
        }
    }
    let mut rng = SplitMix64::new(9);
    constrain_some(&mut mesh, 20, &mut rng);
    let constrained = constrained_faces(&mesh);
    let before = mesh.points().to_vec();
    let hull_verts: Vec<bool> = {
        let mut h = vec![false; mesh.num_points()];
        for t in mesh.live_tets().filter(|&t| mesh.is_hull(t)) {
            for v in mesh.tet(t).into_iter().filter(|v| !v.is_infinite()) {
                h[v.idx()] = true;
            }
        }
        h
    };
    let vol = six_domain_volume(&mesh);
    let q0 = min_q(&mesh);
    let avg0 = avg_q(&mesh);
    let report = local_baseline(&mut mesh, &LocalConfig::default());
    mesh.check(CheckOptions::closed()).unwrap();
    assert!(report.moves > 0 && report.flips.flips() > 0, "{report:?}");
    for (k, (p0, p1)) in before.iter().zip(mesh.points()).enumerate() {
        let v = cvdt_tetmesh::VertId(k as u32);
        if mesh.vert_kind(v) != VertKind::Interior || hull_verts[k] {
            assert_eq!(p0, p1, "vertex {k} moved");
        }
    }
    assert!(min_q(&mesh) >= q0);
    assert!(avg_q(&mesh) > avg0, "average quality rises");
    assert!(close(six_domain_volume(&mesh), vol));
    assert_eq!(constrained_faces(&mesh), constrained);
}

/// Smoothing near a few seeds moves only vertices within the given number
/// of edge rings of them, with the same guarantees as the full smoothing.
#[test]
fn local_baseline_near_moves_only_the_rings_around_its_seeds() {
    let mut mesh = random_mesh(1200, 23);
    let seeds = [cvdt_tetmesh::VertId(100), cvdt_tetmesh::VertId(700)];
    let mut ring: Vec<bool> = vec![false; mesh.num_points()];
    let (mut scratch, mut nbrs) = (Vec::new(), Vec::new());
    for &s in &seeds {
        ring[s.idx()] = true;
        mesh.vertex_neighbours(s, &mut scratch, &mut nbrs);
        for w in &nbrs {
            ring[w.idx()] = true;
        }
    }
    let before = mesh.points().to_vec();
    let vol = six_domain_volume(&mesh);
    let q0 = min_q(&mesh);
    let report = cvdt_flips::local_baseline_near(&mut mesh, &LocalConfig::default(), &seeds, 1);
    mesh.check(CheckOptions::closed()).unwrap();
    assert!(report.moves > 0, "{report:?}");
    let moved: Vec<usize> = (0..before.len())
        .filter(|&k| before[k] != mesh.points()[k])
        .collect();
    assert!(!moved.is_empty());
    assert!(
        moved.iter().all(|&k| ring[k]),
        "moved outside the ring: {moved:?}"
    );
    assert!(min_q(&mesh) >= q0);
    assert!(close(six_domain_volume(&mesh), vol));
}

fn avg_q(mesh: &TetMesh) -> f64 {
    let q: Vec<f64> = mesh
        .domain_tets()
        .map(|t| cvdt_flips::tet_quality(mesh, &mesh.tet(t)))
        .collect();
    q.iter().sum::<f64>() / q.len() as f64
}
