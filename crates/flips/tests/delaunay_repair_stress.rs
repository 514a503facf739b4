//! Stress tests of [`cvdt_flips::restore_delaunay`] (review of the skip
//! rule "a face whose other tetrahedron is still queued is left to it"):
//! random points plus a lattice (cospherical ties decided by the
//! perturbation), random constrained faces, large moves, seeds limited to
//! the tetrahedra around the moved vertices, given in a random order with
//! duplicates and hull tetrahedra. Checked: validity, constrained faces and
//! volume kept, and the faces left non-Delaunay are exactly the reported
//! ones; without constraints and nothing stuck, the kernel's Delaunay
//! tetrahedralization of the moved points from scratch.

mod common;

use common::*;
use cvdt_delaunay3d::Delaunay;
use cvdt_flips::restore_delaunay;
use cvdt_predicates::{orient3d, Sign};
use cvdt_test_support::{random_points, SplitMix64};
use cvdt_tetmesh::{CheckOptions, TetFace, TetMesh, VertId, EXTERIOR};
use glam::DVec3;

fn lattice_plus_random(n: usize, seed: u64) -> Vec<DVec3> {
    let mut pts = Vec::new();
    for i in 0..5 {
        for j in 0..5 {
            for k in 0..5 {
                pts.push(DVec3::new(i as f64, j as f64, k as f64) / 4.0);
            }
        }
    }
    pts.extend(random_points(n, seed, DVec3::splat(0.02), DVec3::splat(0.98)));
    pts
}

fn on_hull(mesh: &TetMesh) -> Vec<bool> {
    let mut h = vec![false; mesh.num_points()];
    for t in mesh.live_tets().filter(|&t| mesh.is_hull(t)) {
        for w in mesh.tet(t) {
            if !w.is_infinite() {
                h[w.idx()] = true;
            }
        }
    }
    h
}

/// Move a random `fraction` of the interior vertices by up to `step`,
/// halving until the star stays positive. Returns the moved vertices.
fn move_some(mesh: &mut TetMesh, fraction: f64, step: f64, rng: &mut SplitMix64) -> Vec<VertId> {
    let hull = on_hull(mesh);
    let mut moved = Vec::new();
    let mut star = Vec::new();
    for v in 0..mesh.num_points() {
        if hull[v] || rng.range(0.0, 1.0) > fraction {
            continue;
        }
        let v = VertId(v as u32);
        let old = mesh.point(v);
        let d = DVec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)) * step;
        mesh.tets_around_vertex(v, &mut star);
        for k in 0..6 {
            mesh.set_point(v, old + d / f64::powi(2.0, k));
            let ok = star.iter().all(|&t| {
                let p = mesh.tet(t);
                orient3d(mesh.p(p[0]), mesh.p(p[1]), mesh.p(p[2]), mesh.p(p[3])) == Sign::Positive
            });
            if ok {
                moved.push(v);
                break;
            }
            mesh.set_point(v, old);
        }
    }
    moved
}

fn sorted_face(mesh: &TetMesh, f: TetFace) -> [VertId; 3] {
    let mut k = mesh.face_verts(f.tet(), f.local());
    k.sort_unstable();
    k
}

fn non_delaunay_faces(mesh: &TetMesh) -> Vec<[VertId; 3]> {
    let mut out = Vec::new();
    for t in mesh.domain_tets() {
        if mesh.is_hull(t) {
            continue;
        }
        for i in 0..4 {
            let n = mesh.adj(t, i);
            if mesh.is_constrained(t, i) || mesh.is_hull(n.tet()) || mesh.region(n.tet()) == EXTERIOR {
                continue;
            }
            let a = mesh.conflict(t, mesh.tet(n.tet())[n.local()]) == Sign::Positive;
            let b = mesh.conflict(n.tet(), mesh.tet(t)[i]) == Sign::Positive;
            assert_eq!(a, b, "in-sphere not symmetric across a face");
            if a {
                out.push(sorted_face(mesh, TetFace::new(t, i)));
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

fn run_case(seed: u64, n_constrained: usize, fraction: f64, step: f64) -> (usize, usize) {
    let mut rng = SplitMix64::new(seed);
    let pts = lattice_plus_random(150, seed);
    let mut mesh = domain_mesh(&pts);
    constrain_some(&mut mesh, n_constrained, &mut rng);
    let constrained = constrained_faces(&mesh);
    let vol = six_domain_volume(&mesh);
    let moved = move_some(&mut mesh, fraction, step, &mut rng);
    assert!(moved.len() > 20, "seed {seed}: {} moved", moved.len());
    // Seeds: the tetrahedra around the moved vertices (hull ones included),
    // shuffled, some twice.
    let mut seeds = Vec::new();
    let mut star = Vec::new();
    for &v in &moved {
        mesh.tets_around_vertex(v, &mut star);
        seeds.extend_from_slice(&star);
        if rng.range(0.0, 1.0) < 0.3 {
            seeds.extend_from_slice(&star);
        }
    }
    for k in (1..seeds.len()).rev() {
        let j = (rng.next_u64() % (k as u64 + 1)) as usize;
        seeds.swap(k, j);
    }
    let report = restore_delaunay(&mut mesh, seeds);
    mesh.check(CheckOptions::closed())
        .unwrap_or_else(|e| panic!("seed {seed}: invalid after the repair: {e:?}"));
    assert_eq!(constrained_faces(&mesh), constrained, "seed {seed}");
    assert!((six_domain_volume(&mesh) - vol).abs() <= 1e-9 * vol);
    let mut stuck: Vec<[VertId; 3]> = report.stuck.iter().map(|&f| sorted_face(&mesh, f)).collect();
    stuck.sort_unstable();
    let n_stuck = stuck.len();
    stuck.dedup();
    assert_eq!(n_stuck, stuck.len(), "seed {seed}: a stuck face reported twice");
    assert_eq!(
        non_delaunay_faces(&mesh),
        stuck,
        "seed {seed}: unreported or wrongly reported faces"
    );
    if n_constrained == 0 && stuck.is_empty() {
        mesh.check(CheckOptions::delaunay()).unwrap();
        let (fresh, _) = Delaunay::from_points(mesh.points()).unwrap();
        assert_eq!(
            tets_by_coordinates(&mesh),
            tets_by_coordinates(&fresh),
            "seed {seed}"
        );
    }
    (report.flips23 + report.flips32, stuck.len())
}

#[test]
fn lattice_and_random_points_moved_partly_no_constraints() {
    let mut flips = 0;
    for seed in 1..=12u64 {
        flips += run_case(seed, 0, 0.5, 0.15).0;
    }
    assert!(flips > 100);
}

#[test]
fn lattice_and_random_points_moved_with_random_constraints() {
    let mut flips = 0;
    let mut stuck = 0;
    for seed in 20..=35u64 {
        let (f, s) = run_case(seed, 80, 0.6, 0.2);
        flips += f;
        stuck += s;
    }
    assert!(flips > 100);
    eprintln!("flips {flips}, stuck {stuck}");
}

#[test]
fn small_moves_of_every_vertex_with_constraints() {
    for seed in 40..=47u64 {
        run_case(seed, 30, 1.0, 0.03);
    }
}
