//! Restoring the (constrained) Delaunay property by flips after moving
//! vertices ([`cvdt_flips::restore_delaunay`]), checked against an
//! independent computation: the Delaunay tetrahedralization of the moved
//! points built from scratch by the kernel (unique for points in general
//! position), and the exact local Delaunay test of every face.

mod common;

use common::*;
use cvdt_delaunay3d::Delaunay;
use cvdt_flips::restore_delaunay;
use cvdt_predicates::{orient3d, Sign};
use cvdt_test_support::{random_points, SplitMix64};
use cvdt_tetmesh::{CheckOptions, TetFace, TetId, TetMesh, VertId, EXTERIOR};
use glam::DVec3;

/// Random points in the unit cube plus its eight corners (so the hull is
/// the cube, its vertices never move); returns the points and how many of
/// them are the corners (the first ones).
fn cube_points(n: usize, seed: u64) -> (Vec<DVec3>, usize) {
    let mut pts: Vec<DVec3> = (0..8)
        .map(|k| DVec3::new((k & 1) as f64, ((k >> 1) & 1) as f64, ((k >> 2) & 1) as f64))
        .collect();
    pts.extend(random_points(n, seed, DVec3::splat(0.05), DVec3::splat(0.95)));
    (pts, 8)
}

/// Move every vertex from `first` on by up to `step` in each coordinate,
/// halving a vertex's move until its tetrahedra stay positive (moves are
/// made one at a time, so each check is against the current mesh).
fn jiggle(mesh: &mut TetMesh, first: usize, step: f64, rng: &mut SplitMix64) -> usize {
    let mut moved = 0;
    let mut star = Vec::new();
    for v in first..mesh.num_points() {
        let v = VertId(v as u32);
        let old = mesh.point(v);
        let d = DVec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)) * step;
        mesh.tets_around_vertex(v, &mut star);
        for k in 0..4 {
            mesh.set_point(v, old + d / f64::powi(2.0, k));
            let ok = star.iter().all(|&t| {
                let p = mesh.tet(t);
                mesh.is_hull(t)
                    || orient3d(mesh.p(p[0]), mesh.p(p[1]), mesh.p(p[2]), mesh.p(p[3])) == Sign::Positive
            });
            if ok {
                moved += 1;
                break;
            }
            mesh.set_point(v, old);
        }
    }
    moved
}

/// Unconstrained faces between two domain tetrahedra that are not locally
/// Delaunay (exact, perturbed in-sphere test, both sides).
fn non_delaunay_faces(mesh: &TetMesh) -> Vec<TetFace> {
    let mut out = Vec::new();
    for t in mesh.domain_tets() {
        for i in 0..4 {
            let n = mesh.adj(t, i);
            if mesh.is_constrained(t, i) || mesh.is_hull(n.tet()) || mesh.region(n.tet()) == EXTERIOR {
                continue;
            }
            if mesh.conflict(t, mesh.tet(n.tet())[n.local()]) == Sign::Positive {
                out.push(TetFace::new(t, i));
            }
        }
    }
    out
}

#[test]
fn moved_vertices_get_the_delaunay_tetrahedralization_of_their_new_positions() {
    for seed in 1..=4u64 {
        let (pts, corners) = cube_points(400, seed);
        let mut mesh = domain_mesh(&pts);
        let mut rng = SplitMix64::new(seed);
        let moved = jiggle(&mut mesh, corners, 0.02, &mut rng);
        assert!(moved > 300, "seed {seed}: only {moved} vertices moved");
        assert!(
            !non_delaunay_faces(&mesh).is_empty(),
            "seed {seed}: the moves broke nothing"
        );
        let seeds: Vec<TetId> = mesh.domain_tets().collect();
        let report = restore_delaunay(&mut mesh, seeds);
        assert!(
            report.stuck.is_empty(),
            "seed {seed}: stuck at {:?}",
            report.stuck
        );
        assert!(report.flips23 + report.flips32 > 0);
        mesh.check(CheckOptions::delaunay())
            .expect("Delaunay after the repair");
        // The independent oracle: the kernel's tetrahedralization of the
        // moved points from scratch.
        let (fresh, _) = Delaunay::from_points(mesh.points()).unwrap();
        assert_eq!(
            tets_by_coordinates(&mesh),
            tets_by_coordinates(&fresh),
            "seed {seed}"
        );
    }
}

#[test]
fn constrained_faces_are_kept_and_every_other_face_is_delaunay_or_reported() {
    let (pts, corners) = cube_points(500, 11);
    let mut mesh = domain_mesh(&pts);
    // Constrain the faces of a band of tetrahedra (a Delaunay mesh with some
    // faces marked is constrained Delaunay); the two sides keep region 1.
    let band: Vec<TetId> = mesh
        .domain_tets()
        .filter(|&t| {
            let c = mesh.tet(t).iter().map(|&w| mesh.point(w)).sum::<DVec3>() / 4.0;
            (c.x - 0.5).abs() < 0.04
        })
        .collect();
    for &t in &band {
        for i in 0..4 {
            if !mesh.is_hull(mesh.adj(t, i).tet()) {
                mesh.set_constrained(t, i, true);
            }
        }
    }
    let constrained = constrained_faces(&mesh);
    assert!(constrained.len() > 100);
    let vol = six_domain_volume(&mesh);
    let mut rng = SplitMix64::new(5);
    jiggle(&mut mesh, corners, 0.03, &mut rng);
    let seeds: Vec<TetId> = mesh.domain_tets().collect();
    let report = restore_delaunay(&mut mesh, seeds);
    mesh.check(CheckOptions::closed())
        .expect("valid after the repair");
    assert_eq!(
        constrained_faces(&mesh),
        constrained,
        "a constrained face was removed"
    );
    assert!((six_domain_volume(&mesh) - vol).abs() <= 1e-12 * vol);
    // Every face the repair did not report is locally Delaunay; every one
    // it reported is not.
    let mut left: Vec<[VertId; 3]> = non_delaunay_faces(&mesh)
        .into_iter()
        .map(|f| sorted_face(&mesh, f))
        .collect();
    left.sort_unstable();
    left.dedup();
    let mut stuck: Vec<[VertId; 3]> = report.stuck.iter().map(|&f| sorted_face(&mesh, f)).collect();
    stuck.sort_unstable();
    assert_eq!(left, stuck);
    assert!(report.flips23 + report.flips32 > 0);
}

#[test]
fn an_unmoved_delaunay_mesh_needs_no_flip() {
    let (pts, _) = cube_points(300, 3);
    let mut mesh = domain_mesh(&pts);
    let before = finite_tets(&mesh);
    let seeds: Vec<TetId> = mesh.domain_tets().collect();
    let report = restore_delaunay(&mut mesh, seeds);
    assert_eq!((report.flips23, report.flips32), (0, 0));
    assert!(report.stuck.is_empty());
    assert_eq!(finite_tets(&mesh), before);
}

fn sorted_face(mesh: &TetMesh, f: TetFace) -> [VertId; 3] {
    let mut k = mesh.face_verts(f.tet(), f.local());
    k.sort_unstable();
    k
}

/// The exact, perturbed in-sphere test of a face gives one answer from its
/// two tetrahedra, so `restore_delaunay` reaches the same decision from
/// whichever side it tests a face. On moved random points (many faces not
/// locally Delaunay) and on a lattice whose inner vertices moved by half a
/// cell (cospherical points across many faces, whose answers come from the
/// symbolic perturbation).
#[test]
fn a_face_is_locally_delaunay_from_both_sides_or_neither() {
    let (pts, corners) = cube_points(400, 11);
    let mut random = domain_mesh(&pts);
    jiggle(&mut random, corners, 0.08, &mut SplitMix64::new(5));
    let n = 6;
    let lattice_pts: Vec<DVec3> = (0..n * n * n)
        .map(|k| DVec3::new((k % n) as f64, ((k / n) % n) as f64, (k / (n * n)) as f64))
        .collect();
    let mut lattice = domain_mesh(&lattice_pts);
    let mut rng = SplitMix64::new(9);
    let mut star = Vec::new();
    for v in 0..lattice.num_points() {
        let v = VertId(v as u32);
        let p = lattice.point(v);
        if [p.x, p.y, p.z].iter().any(|&c| c == 0.0 || c == (n - 1) as f64) {
            continue;
        }
        // A move by half a cell along one axis, kept only while every
        // tetrahedron around the vertex stays positive.
        let axis = (rng.next_u64() % 3) as usize;
        let mut q = p;
        q[axis] += if rng.next_u64().is_multiple_of(2) {
            0.5
        } else {
            -0.5
        };
        lattice.set_point(v, q);
        lattice.tets_around_vertex(v, &mut star);
        let positive = star.iter().all(|&t| {
            let w = lattice.tet(t);
            lattice.is_hull(t)
                || orient3d(lattice.p(w[0]), lattice.p(w[1]), lattice.p(w[2]), lattice.p(w[3]))
                    == Sign::Positive
        });
        if !positive {
            lattice.set_point(v, p);
        }
    }
    for mesh in [&random, &lattice] {
        let (mut faces, mut positive) = (0, 0);
        for t in mesh.domain_tets() {
            for i in 0..4 {
                let n = mesh.adj(t, i);
                if mesh.is_hull(n.tet()) || mesh.region(n.tet()) == EXTERIOR {
                    continue;
                }
                let here = mesh.conflict(t, mesh.tet(n.tet())[n.local()]);
                let there = mesh.conflict(n.tet(), mesh.tet(t)[i]);
                assert_eq!(here, there, "face {i} of {t:?}");
                faces += 1;
                positive += usize::from(here == Sign::Positive);
            }
        }
        // Both answers occur, so the comparison tested something.
        assert!(positive > 0 && positive < faces, "{positive} of {faces}");
    }
}
