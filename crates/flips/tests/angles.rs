//! The dihedral-angle clean-up (`improve_angles`) and the flips under
//! `Measure::Angles`: validity, fixed vertices and constraints untouched,
//! volume kept, the worst angle score never lowered, the angle bounds
//! approached, determinism. Fixed seeds only.

mod common;

use common::*;
use cvdt_flips::{
    angle_score, flip32, improve_angles, local_baseline, optimise, AngleConfig, FlipConfig, LocalConfig,
    Measure, REGULAR_DIHEDRAL, TET_EDGES,
};
use cvdt_test_support::{random_points, SplitMix64};
use cvdt_tetmesh::{CheckOptions, TetId, TetMesh, VertId, VertKind, EXTERIOR};
use glam::DVec3;
use std::collections::BTreeMap;

/// Random interior points in a cube whose faces carry a square lattice (a
/// planar hull), smoothed and flipped as cvdt's local stage does, so that
/// what is left out of bounds is what the clean-up is for.
fn smoothed_cage(n: usize, seed: u64) -> TetMesh {
    cage(n, seed, 6)
}

/// `n` random points inside the unit cube, then the points of a square
/// lattice of `m` intervals per edge on its faces.
fn cage_points(n: usize, seed: u64, m: usize) -> Vec<DVec3> {
    let mut pts = random_points(n, seed, DVec3::splat(0.1), DVec3::splat(0.9));
    for i in 0..=m {
        for j in 0..=m {
            for k in 0..=m {
                if [i, j, k].iter().any(|&c| c == 0 || c == m) {
                    pts.push(DVec3::new(i as f64, j as f64, k as f64) / m as f64);
                }
            }
        }
    }
    pts
}

/// [`smoothed_cage`] with `m` lattice intervals along each cube edge.
fn cage(n: usize, seed: u64, m: usize) -> TetMesh {
    let mut mesh = domain_mesh(&cage_points(n, seed, m));
    local_baseline(&mut mesh, &LocalConfig::default());
    mesh
}

/// Dihedral angles out of `[lo, hi]` degrees over the domain, computed
/// independently from `cvdt_quality::dihedral_angles` (all six).
fn out_of_bounds(mesh: &TetMesh, lo: f64, hi: f64) -> usize {
    mesh.domain_tets()
        .filter(|&t| {
            let p = mesh.tet(t).map(|v| mesh.point(v));
            cvdt_quality::dihedral_angles(&p)
                .iter()
                .any(|a| a.to_degrees() < lo || a.to_degrees() > hi)
        })
        .count()
}

fn worst_score(mesh: &TetMesh) -> f64 {
    mesh.domain_tets()
        .map(|t| angle_score(&mesh.tet(t).map(|v| mesh.point(v))))
        .fold(f64::INFINITY, f64::min)
}

fn mean_q(mesh: &TetMesh) -> f64 {
    let q: Vec<f64> = mesh
        .domain_tets()
        .map(|t| cvdt_flips::tet_quality(mesh, &mesh.tet(t)))
        .collect();
    q.iter().sum::<f64>() / q.len() as f64
}

#[test]
fn the_score_is_one_for_the_regular_tetrahedron_and_falls_with_the_angles() {
    let reg = [
        DVec3::new(1.0, 1.0, 1.0),
        DVec3::new(1.0, -1.0, -1.0),
        DVec3::new(-1.0, 1.0, -1.0),
        DVec3::new(-1.0, -1.0, 1.0),
    ];
    assert!((angle_score(&reg) - 1.0).abs() < 1e-12);
    assert!((REGULAR_DIHEDRAL - (1.0f64 / 3.0).acos()).abs() < 1e-15);
    // A flattened tetrahedron: its dihedral angles spread towards 0 and
    // 180 degrees and its score falls with them, below its Q.
    let flat = reg.map(|p| DVec3::new(p.x, p.y, 0.2 * p.z));
    let a = cvdt_quality::dihedral_angles(&flat);
    let lo = a.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = a.iter().copied().fold(0.0, f64::max);
    let pi = std::f64::consts::PI;
    let expect = (lo / REGULAR_DIHEDRAL).min((pi - hi) / (pi - REGULAR_DIHEDRAL));
    let s = angle_score(&flat);
    assert!(s < 1.0 && s <= cvdt_quality::quality(&flat) + 1e-15);
    assert!((s - expect.min(cvdt_quality::quality(&flat))).abs() < 1e-12);
    // The clean-up's threshold is the score at the bounds.
    let b = AngleConfig::default().bound_score();
    assert!((b - (25f64.to_radians() / REGULAR_DIHEDRAL)).abs() < 1e-12, "{b}");
}

#[test]
fn angle_clean_up_keeps_the_mesh_valid_and_improves_the_worst_angles() {
    let mut improved = 0;
    for seed in [1, 2, 3] {
        let mut mesh = smoothed_cage(500, seed);
        let before = mesh.points().to_vec();
        let constrained = constrained_faces(&mesh);
        let vol = six_domain_volume(&mesh);
        let (w0, q0) = (worst_score(&mesh), mean_q(&mesh));
        let out0 = out_of_bounds(&mesh, 25.0, 150.0);
        let cfg = AngleConfig::default();
        let rep = improve_angles(&mut mesh, &cfg);
        mesh.check(CheckOptions::closed()).unwrap();
        assert_eq!(
            rep.out_before, out0,
            "seed {seed}: the report counts what an independent scan finds"
        );
        assert_eq!(rep.out_after, out_of_bounds(&mesh, 25.0, 150.0), "seed {seed}");
        assert!(rep.out_after <= rep.out_before, "seed {seed}: {rep:?}");
        improved += usize::from(rep.out_after < rep.out_before);
        assert!(
            worst_score(&mesh) >= w0,
            "seed {seed}: the worst score never drops"
        );
        assert!(close(six_domain_volume(&mesh), vol), "seed {seed}: volume kept");
        assert!(
            mean_q(&mesh) >= q0 - 1e-3,
            "seed {seed}: mean Q kept ({q0} -> {})",
            mean_q(&mesh)
        );
        assert_eq!(constrained_faces(&mesh), constrained);
        // The cube's lattice vertices are on the hull: never moved.
        for (k, (p0, p1)) in before.iter().zip(mesh.points()).enumerate() {
            if [p0.x, p0.y, p0.z].iter().any(|&c| c == 0.0 || c == 1.0) {
                assert_eq!(p0, p1, "seed {seed}: hull vertex {k} moved");
            }
        }
        // Deterministic.
        let mut again = smoothed_cage(500, seed);
        assert_eq!(improve_angles(&mut again, &cfg), rep);
        assert_eq!(again.points(), mesh.points());
        assert_eq!(again.tet_records(), mesh.tet_records());
    }
    assert!(improved > 0, "the clean-up fixed nothing on any seed");
}

#[test]
fn flips_under_the_angle_measure_never_lower_the_worst_score() {
    let mut mesh = domain_mesh(&random_points(800, 11, DVec3::ZERO, DVec3::ONE));
    let vol = six_domain_volume(&mesh);
    let w0 = worst_score(&mesh);
    let cfg = FlipConfig {
        measure: Measure::Angles,
        bad_quality: 0.5,
        ..FlipConfig::default()
    };
    let rep = optimise(&mut mesh, &cfg);
    mesh.check(CheckOptions::closed()).unwrap();
    assert!(rep.flips() > 0, "{rep:?}");
    assert!(rep.min_q_after >= rep.min_q_before, "{rep:?}");
    assert!(
        (rep.min_q_before - w0).abs() < 1e-12,
        "the report's worst is the angle score"
    );
    // The worst tetrahedra of random points lie on the hull, where no flip
    // is allowed: the worst score is kept, the bad count falls.
    assert!(worst_score(&mesh) >= w0);
    assert!(rep.bad_after < rep.bad_before, "{rep:?}");
    assert!(close(six_domain_volume(&mesh), vol));
}

#[test]
fn disabled_clean_up_changes_nothing() {
    let mut mesh = smoothed_cage(300, 4);
    let copy = mesh.clone();
    let rep = improve_angles(
        &mut mesh,
        &AngleConfig {
            rounds: 0,
            ..AngleConfig::default()
        },
    );
    assert_eq!(rep.moves + rep.flips.flips(), 0);
    assert_eq!(mesh.points(), copy.points());
}

/// The worst Q may fall (the clean-up trades Q for angles down to
/// `q_floor`), but never below the smaller of its old value and the floor.
/// Seed 3 of the coarse cage: worst Q 0.402 -> 0.394 by the whole clean-up
/// (moves only), 0.402 -> 0.392 by the flips alone.
#[test]
fn the_worst_q_may_fall_but_never_below_the_floor() {
    let cfg = AngleConfig::default();
    let flips = FlipConfig {
        measure: Measure::Angles,
        bad_quality: cfg.bound_score(),
        q_floor: cfg.q_floor,
        ..FlipConfig::default()
    };
    let mut fell = 0;
    for seed in 1..=4 {
        let start = cage(100, seed, 4);
        let q0 = min_q(&start);
        let mut a = start.clone();
        improve_angles(&mut a, &cfg);
        let mut b = start;
        optimise(&mut b, &flips);
        for (what, m) in [("clean-up", &a), ("flips", &b)] {
            let q = min_q(m);
            assert!(
                q >= q0.min(cfg.q_floor),
                "seed {seed}, {what}: worst Q {q0} -> {q}"
            );
            fell += usize::from(q < q0);
        }
    }
    assert!(fell > 0, "the docs say the worst Q may fall: update them");
}

/// A 2-3 flip adds a tetrahedron: the flips keep the mean Q of the
/// tetrahedra they replace, not the domain's. A Delaunay mesh scrambled by
/// random 3-2 flips, then face flips under `Measure::Angles`: the domain's
/// mean Q falls (0.440600 -> 0.440485).
#[test]
fn face_flips_keep_the_local_mean_q_not_the_domain_mean() {
    let seed = 3;
    let mut rng = SplitMix64::new(seed);
    let mut mesh = domain_mesh(&random_points(400, seed, DVec3::ZERO, DVec3::ONE));
    let mut done = 0;
    while done < 150 {
        let t = TetId((rng.next_u64() % mesh.num_tet_slots() as u64) as u32);
        if !mesh.is_live(t) || mesh.is_hull(t) {
            continue;
        }
        let [i, j] = TET_EDGES[(rng.next_u64() % 6) as usize];
        let v = mesh.tet(t);
        done += usize::from(flip32(&mut mesh, t, v[i], v[j]).is_ok());
    }
    let (q0, w0, n0) = (mean_q(&mesh), worst_score(&mesh), mesh.domain_tets().count());
    let cfg = FlipConfig {
        measure: Measure::Angles,
        bad_quality: AngleConfig::default().bound_score(),
        edge_flips: false,
        ..FlipConfig::default()
    };
    let rep = optimise(&mut mesh, &cfg);
    mesh.check(CheckOptions::closed()).unwrap();
    assert!(rep.flips23 > 0, "{rep:?}");
    assert_eq!(mesh.domain_tets().count(), n0 + rep.flips23);
    assert!(worst_score(&mesh) >= w0);
    assert!(
        mean_q(&mesh) < q0,
        "mean Q {q0} -> {}: update the docs",
        mean_q(&mesh)
    );
}

/// Vertices that may move: interior kind, finite star in one region, no
/// constrained face through them (computed here, not by the crate).
fn free_vertices(mesh: &TetMesh) -> Vec<bool> {
    let mut star = Vec::new();
    (0..mesh.num_points())
        .map(|k| {
            let v = VertId(k as u32);
            mesh.tets_around_vertex(v, &mut star);
            let r = mesh.region(star[0]);
            mesh.vert_kind(v) == VertKind::Interior
                && r != EXTERIOR
                && star.iter().all(|&t| {
                    let w = mesh.tet(t);
                    !mesh.is_hull(t)
                        && mesh.region(t) == r
                        && (0..4).all(|j| w[j] == v || !mesh.is_constrained(t, j))
                })
        })
        .collect()
}

/// Two regions split by the plane x = 0.5 (the interface constrained),
/// some more constrained faces and fixed vertices: the clean-up moves only
/// free vertices and keeps every region's volume and every constraint.
#[test]
fn constraints_region_boundaries_and_fixed_vertices_stay_put() {
    let mut rng = SplitMix64::new(0xA11);
    let mut mesh = domain_mesh(&random_points(600, 5, DVec3::ZERO, DVec3::ONE));
    let finite: Vec<TetId> = mesh.finite_tets().collect();
    for &t in &finite {
        let c = mesh.tet(t).map(|v| mesh.point(v)).iter().sum::<DVec3>() / 4.0;
        mesh.set_region(t, if c.x < 0.5 { 1 } else { 2 });
    }
    for &t in &finite {
        for i in 0..4 {
            let n = mesh.adj(t, i).tet();
            let random = !mesh.is_hull(n) && rng.next_u64() >> 58 == 0;
            if mesh.region(n) != mesh.region(t) || random {
                mesh.set_constrained(t, i, true);
            }
        }
    }
    for k in 0..mesh.num_points() {
        if rng.next_u64() >> 60 == 0 {
            mesh.set_vert_kind(VertId(k as u32), VertKind::Fixed);
        }
    }
    mesh.check(CheckOptions::closed()).unwrap();
    let free = free_vertices(&mesh);
    let before = mesh.points().to_vec();
    let constrained = constrained_faces(&mesh);
    let volumes = |m: &TetMesh| {
        let mut v = BTreeMap::new();
        for t in m.domain_tets() {
            *v.entry(m.region(t)).or_insert(0.0) += m.volume(t);
        }
        v
    };
    let vol = volumes(&mesh);
    // (About one face in 64 and one vertex in 16.)
    // Non-free vertices of out-of-bounds tetrahedra: what must not move.
    let held = mesh
        .domain_tets()
        .filter(|&t| {
            let a = cvdt_quality::dihedral_angles(&mesh.tet(t).map(|v| mesh.point(v)));
            a.iter().any(|a| a.to_degrees() < 25.0 || a.to_degrees() > 150.0)
        })
        .flat_map(|t| mesh.tet(t))
        .filter(|v| !free[v.idx()])
        .count();
    assert!(held > 0);
    let rep = improve_angles(&mut mesh, &AngleConfig::default());
    mesh.check(CheckOptions::closed()).unwrap();
    assert!(rep.moves > 0 && rep.out_after < rep.out_before, "{rep:?}");
    for (k, (p0, p1)) in before.iter().zip(mesh.points()).enumerate() {
        assert!(p0 == p1 || free[k], "vertex {k} is not free but moved");
    }
    assert_eq!(constrained_faces(&mesh), constrained);
    let after = volumes(&mesh);
    assert_eq!(after.keys().collect::<Vec<_>>(), vol.keys().collect::<Vec<_>>());
    for (r, v) in &vol {
        assert!(
            (after[r] - v).abs() <= 1e-12 * v,
            "region {r}: volume {v} -> {}",
            after[r]
        );
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-11 * a.abs().max(b.abs())
}

/// [`cage`] with its boundary as boundary recovery leaves one: the hull
/// faces constrained (both sides) and the lattice vertices not interior.
fn constrained_cage(n: usize, seed: u64, m: usize) -> (TetMesh, usize) {
    let pts = cage_points(n, seed, m);
    let mut mesh = domain_mesh(&pts);
    let finite: Vec<TetId> = mesh.finite_tets().collect();
    for t in finite {
        for i in 0..4 {
            let n = mesh.adj(t, i);
            if mesh.is_hull(n.tet()) {
                mesh.set_constrained(t, i, true);
                mesh.set_constrained(n.tet(), n.local(), true);
            }
        }
    }
    for v in n..pts.len() {
        mesh.set_vert_kind(VertId(v as u32), VertKind::Fixed);
    }
    local_baseline(&mut mesh, &LocalConfig::default());
    mesh.check(CheckOptions::closed()).unwrap();
    (mesh, n)
}

/// Total area of the constrained faces.
fn constrained_area(mesh: &TetMesh) -> f64 {
    constrained_faces(mesh)
        .iter()
        .map(|f| {
            let [a, b, c] = f.map(|v| mesh.point(v));
            (b - a).cross(c - a).length() / 2.0
        })
        .sum()
}

/// Boundary vertices allowed to slide move only within the cube face they
/// lie in (its coordinate kept bit for bit; vertices on the cube's edges
/// and corners, in two or three faces, stay), the constrained faces keep
/// their vertices, the boundary's area and the volume stay 1 and 6, the
/// mesh stays valid, the worst angle score never drops; and sliding fixes
/// more than the interior moves alone on these cages. An empty mask is
/// `improve_angles` itself, bit for bit.
#[test]
fn boundary_vertices_slide_within_their_flat_faces() {
    let cfg = AngleConfig::default();
    let (mut slid_total, mut left_fixed, mut left_slid) = (0, 0, 0);
    for seed in [1, 2, 3] {
        let (start, n) = constrained_cage(300, seed, 5);
        let faces = constrained_faces(&start);
        let w0 = worst_score(&start);

        let mut fixed = start.clone();
        let rep_fixed = improve_angles(&mut fixed, &cfg);
        let mut empty = start.clone();
        assert_eq!(
            cvdt_flips::improve_angles_sliding(&mut empty, &cfg, &[]),
            rep_fixed
        );
        assert_eq!(empty.points(), fixed.points());
        assert_eq!(empty.tet_records(), fixed.tet_records());

        let slide = vec![true; start.num_points()];
        let mut mesh = start.clone();
        let rep = cvdt_flips::improve_angles_sliding(&mut mesh, &cfg, &slide);
        mesh.check(CheckOptions::closed()).unwrap();
        assert_eq!(constrained_faces(&mesh), faces, "seed {seed}");
        assert!(close(six_domain_volume(&mesh), 6.0), "seed {seed}: volume");
        assert!((constrained_area(&mesh) - 6.0).abs() < 1e-12, "seed {seed}: area");
        assert!(worst_score(&mesh) >= w0, "seed {seed}");
        assert_eq!(rep.out_after, out_of_bounds(&mesh, 25.0, 150.0), "seed {seed}");
        for (k, (p0, p1)) in start.points().iter().zip(mesh.points()).enumerate().skip(n) {
            let on: Vec<usize> = (0..3).filter(|&a| p0[a] == 0.0 || p0[a] == 1.0).collect();
            if on.len() > 1 {
                assert_eq!(p0, p1, "seed {seed}: edge or corner vertex {k} moved");
            }
            for &a in &on {
                assert_eq!(
                    p0[a].to_bits(),
                    p1[a].to_bits(),
                    "seed {seed}: vertex {k} left its face"
                );
            }
            if p0 != p1 {
                slid_total += 1;
                assert!(
                    (0..3).all(|a| (0.0..=1.0).contains(&p1[a])),
                    "seed {seed}: vertex {k} left the cube"
                );
            }
        }
        left_fixed += rep_fixed.out_after;
        left_slid += rep.out_after;
    }
    assert!(slid_total > 0, "no boundary vertex slid");
    assert!(
        left_slid < left_fixed,
        "sliding left {left_slid} out of bounds, the interior moves alone {left_fixed}"
    );
}
