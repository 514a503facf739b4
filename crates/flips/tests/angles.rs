//! The dihedral-angle clean-up (`improve_angles`) and the flips under
//! `Measure::Angles`: validity, fixed vertices and constraints untouched,
//! volume kept, the worst angle score never lowered, the angle bounds
//! approached, determinism. Fixed seeds only.

mod common;

use common::*;
use cvdt_flips::{
    angle_score, improve_angles, local_baseline, optimise, AngleConfig, FlipConfig, LocalConfig, Measure,
    REGULAR_DIHEDRAL,
};
use cvdt_test_support::random_points;
use cvdt_tetmesh::{CheckOptions, TetMesh};
use glam::DVec3;

/// Random interior points in a cube whose faces carry a square lattice (a
/// planar hull), smoothed and flipped as cvdt's local stage does, so that
/// what is left out of bounds is what the clean-up is for.
fn smoothed_cage(n: usize, seed: u64) -> TetMesh {
    let mut pts = random_points(n, seed, DVec3::splat(0.1), DVec3::splat(0.9));
    let m = 6;
    for i in 0..=m {
        for j in 0..=m {
            for k in 0..=m {
                if [i, j, k].iter().any(|&c| c == 0 || c == m) {
                    pts.push(DVec3::new(i as f64, j as f64, k as f64) / m as f64);
                }
            }
        }
    }
    let mut mesh = domain_mesh(&pts);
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

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-11 * a.abs().max(b.abs())
}
