//! Every test-support shape generator passes surface validation with the
//! expected shells, regions, genus, patches and corners.

use cvdt_boundary_recovery::surface::{validate_surface, ShellKind, Surface, SurfaceError, SurfaceOptions};
use cvdt_test_support::{
    box_mesh, box_with_cavity, icosphere, merge, nested_spheres, plate_with_holes, random_points,
    slivery_box, thin_walled_box, torus, uv_sphere, TriSurface,
};
use cvdt_tetmesh::VertKind;
use glam::DVec3;

fn validate(s: &TriSurface) -> Result<Surface, SurfaceError> {
    validate_surface(&s.0, &s.1, &vec![1; s.1.len()], &SurfaceOptions::default())
}

/// Validate and compare `(kinds, Euler characteristic, corners)`.
fn check(s: &TriSurface, kinds: &[ShellKind], euler: i64, corners: usize) -> Surface {
    let v = validate(s).unwrap_or_else(|e| panic!("{e}"));
    let got: Vec<_> = v.shells().iter().map(|i| i.kind).collect();
    assert_eq!(got, kinds);
    let used = {
        let mut u: Vec<u32> = s.1.iter().flatten().copied().collect();
        u.sort_unstable();
        u.dedup();
        u.len() as i64
    };
    let f = s.1.len() as i64;
    assert_eq!(used - f * 3 / 2 + f, euler, "Euler characteristic");
    assert_eq!(v.corners().len(), corners);
    v
}

#[test]
fn boxes() {
    let s = check(
        &box_mesh(DVec3::ZERO, DVec3::new(1.0, 2.0, 3.0), 4),
        &[ShellKind::Outer],
        2,
        8,
    );
    assert_eq!(s.num_planar_patches(), 6);
    assert_eq!(s.feature_curves().len(), 12);
    assert!(s.feature_curves().iter().all(|c| c.len() == 5));
}

#[test]
fn spheres() {
    let s = check(&icosphere(DVec3::ONE, 2.0, 3, true), &[ShellKind::Outer], 2, 0);
    assert_eq!(s.feature_edges().len(), 0);
    assert_eq!(s.num_smooth_patches(), 1);
    check(
        &uv_sphere(DVec3::ZERO, 1.0, 12, 24, true),
        &[ShellKind::Outer],
        2,
        0,
    );
    // Alone, an inward sphere is an inverted outer shell.
    assert!(matches!(
        validate(&icosphere(DVec3::ZERO, 1.0, 2, false)),
        Err(SurfaceError::InvertedOuterShell { .. })
    ));
    // Inside another sphere, it is a cavity.
    let s = merge(
        icosphere(DVec3::ZERO, 1.0, 3, true),
        icosphere(DVec3::ZERO, 0.5, 2, false),
    );
    check(&s, &[ShellKind::Outer, ShellKind::Cavity], 4, 0);
}

#[test]
fn tori() {
    check(&torus(1.0, 0.35, 48, 24), &[ShellKind::Outer], 0, 0);
}

#[test]
fn cavity_and_thin_wall() {
    check(&box_with_cavity(3), &[ShellKind::Outer, ShellKind::Cavity], 4, 16);
    let s = check(&thin_walled_box(8), &[ShellKind::Outer, ShellKind::Cavity], 4, 16);
    assert_eq!(s.num_planar_patches(), 12);
    assert!(s.shells()[0].volume + s.shells()[1].volume > 0.0);
}

#[test]
fn nested_spheres_are_an_inclusion() {
    let s = check(
        &nested_spheres(3),
        &[ShellKind::Outer, ShellKind::Inclusion],
        4,
        0,
    );
    assert_eq!(s.num_regions(), 2);
    assert_eq!(s.shells()[1].inside_region, 2);
    assert_eq!(s.shells()[1].outside_region, 1);
}

#[test]
fn plates_with_holes() {
    for k in 1..=4 {
        let s = check(
            &plate_with_holes(k, 0.25, 0.0625),
            &[ShellKind::Outer],
            2 - 2 * k as i64,
            8 + 8 * k,
        );
        assert_eq!(s.num_planar_patches() as usize, 6 + 4 * k);
    }
}

#[test]
fn slivery_box_has_thin_angles() {
    let b = slivery_box(20);
    let s = check(&b, &[ShellKind::Outer], 2, 8);
    assert_eq!(s.num_planar_patches(), 6);
    let min_angle =
        b.1.iter()
            .flat_map(|t| {
                let p = t.map(|v| b.0[v as usize]);
                (0..3).map(move |i| {
                    (p[(i + 1) % 3] - p[i])
                        .angle_between(p[(i + 2) % 3] - p[i])
                        .to_degrees()
                })
            })
            .fold(f64::INFINITY, f64::min);
    assert!(min_angle < 5.0, "{min_angle}");
}

#[test]
fn jittered_spheres_stay_valid() {
    // Random radial jitter keeps an icosphere star-shaped and valid; many
    // seeds exercise the exact tests away from symmetric positions.
    for seed in 0..20 {
        let (mut p, t) = icosphere(DVec3::ZERO, 1.0, 2, true);
        let j = random_points(p.len(), seed, DVec3::splat(0.95), DVec3::splat(1.05));
        for (q, r) in p.iter_mut().zip(&j) {
            *q *= r.x;
        }
        check(&(p, t), &[ShellKind::Outer], 2, 0);
    }
}

#[test]
fn feature_options() {
    let b = box_mesh(DVec3::ZERO, DVec3::ONE, 2);
    let refs = vec![1; b.1.len()];
    let blunt = SurfaceOptions {
        feature_angle_deg: 100.0,
        ref_boundaries_are_features: false,
    };
    let s = validate_surface(&b.0, &b.1, &refs, &blunt).expect("valid");
    assert_eq!(s.feature_edges().len(), 0);
    assert_eq!(s.num_smooth_patches(), 1);
    assert_eq!(s.num_planar_patches(), 6);
    assert!(s.vert_kinds().iter().all(|k| *k == VertKind::Surface(0)));
    // A UV sphere with the two hemispheres as different surfaces: one
    // closed feature curve on the equator, no corner.
    let sp = uv_sphere(DVec3::ZERO, 1.0, 8, 16, true);
    let refs: Vec<i32> =
        sp.1.iter()
            .map(|t| {
                if t.iter().map(|&v| sp.0[v as usize].z).sum::<f64>() > 0.0 {
                    1
                } else {
                    2
                }
            })
            .collect();
    let s = validate_surface(&sp.0, &sp.1, &refs, &SurfaceOptions::default()).expect("valid");
    assert_eq!(s.feature_edges().len(), 16);
    assert_eq!(s.feature_curves().len(), 1);
    assert_eq!(s.feature_curves()[0].len(), 17);
    assert_eq!(s.corners().len(), 0);
    assert_eq!(s.num_smooth_patches(), 2);
    assert_eq!(
        s.vert_kinds()
            .iter()
            .filter(|k| **k == VertKind::FeatureEdge)
            .count(),
        16
    );
    // Without ref boundaries, the sphere is smooth.
    let opts = SurfaceOptions {
        ref_boundaries_are_features: false,
        ..SurfaceOptions::default()
    };
    let s = validate_surface(&sp.0, &sp.1, &refs, &opts).expect("valid");
    assert_eq!(s.feature_edges().len(), 0);
}

#[test]
fn unused_points_are_interior() {
    let (mut p, t) = box_mesh(DVec3::ZERO, DVec3::ONE, 1);
    p.push(DVec3::splat(0.5));
    let s = validate(&(p, t)).expect("valid");
    assert_eq!(s.vert_kinds()[8], VertKind::Interior);
}

/// Larger generated surfaces validate, with timings printed (run with
/// `--release -- --nocapture` for the figures in the report).
#[test]
fn larger_surfaces_scale() {
    for (name, s) in [
        ("icosphere level 5", icosphere(DVec3::ZERO, 1.0, 5, true)),
        ("torus 256x128", torus(1.0, 0.35, 256, 128)),
        ("thin-walled box n=40", thin_walled_box(40)),
        ("slivery box m=200", slivery_box(200)),
    ] {
        let t0 = std::time::Instant::now();
        let v = validate(&s).unwrap_or_else(|e| panic!("{name}: {e}"));
        println!(
            "{name}: {} triangles in {:.1} ms",
            s.1.len(),
            t0.elapsed().as_secs_f64() * 1e3
        );
        assert!(v.num_shells() >= 1);
    }
}
