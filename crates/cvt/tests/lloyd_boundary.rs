//! §4.3 projection/merge (Du–Wang 2003, Figure 3) end to end: a unit cube
//! recovered by `cvdt_boundary_recovery::recover`, random interior points,
//! then the Lloyd iteration with the boundary fixed and with projection/
//! merge. Checks that corners never move, edge vertices stay on their
//! lines, face vertices stay exactly on their planes (bit-identical
//! constant coordinate), every iteration's mesh is constrained Delaunay
//! with the domain volume 1, and the quality is better than with the fixed
//! boundary.

use cvdt_boundary_recovery::surface::{validate_surface, Surface, SurfaceOptions};
use cvdt_boundary_recovery::{classify_regions, recover, RecoveryOptions};
use cvdt_cvt::{lloyd, Boundary, LloydConfig, LloydOutcome, SurfaceInput};
use cvdt_delaunay3d::{Delaunay, Inserted};
use cvdt_sizing::SizingField;
use cvdt_test_support::{box_mesh, random_points};
use cvdt_tetmesh::{CheckOptions, TetId, TetMesh, VertId, VertKind};
use glam::DVec3;

struct Case {
    surface: Surface,
    boundary: TetMesh,
    initial: TetMesh,
}

/// The unit cube (`n × n` grid per face) recovered for real, plus
/// `interior` random points.
fn cube(n: usize, interior: usize, seed: u64) -> Case {
    let (points, tris) = box_mesh(DVec3::ZERO, DVec3::ONE, n);
    let refs = vec![1; tris.len()];
    let surface = validate_surface(&points, &tris, &refs, &SurfaceOptions::default()).unwrap();
    let mut rec = recover(&surface, &RecoveryOptions::default()).unwrap();
    classify_regions(&mut rec, &surface);
    let boundary = rec.delaunay.mesh().clone();
    let mut d = Delaunay::from_mesh(boundary.clone());
    for p in random_points(interior, seed, DVec3::splat(0.02), DVec3::splat(0.98)) {
        assert!(matches!(
            d.insert(p, VertKind::Interior, TetId::NONE),
            Ok(Inserted::New(_))
        ));
    }
    Case {
        surface,
        boundary,
        initial: d.into_mesh(),
    }
}

fn qualities(mesh: &TetMesh) -> Vec<f64> {
    mesh.domain_tets()
        .map(|t| cvdt_quality::tet::quality(&mesh.tet(t).map(|v| mesh.point(v))))
        .collect()
}

/// Mean Q and the number of tetrahedra with Q < 0.1.
fn summary(mesh: &TetMesh) -> (f64, usize) {
    let q = qualities(mesh);
    (
        q.iter().sum::<f64>() / q.len() as f64,
        q.iter().filter(|&&x| x < 0.1).count(),
    )
}

/// Run with every iteration's mesh checked (constrained Delaunay, volume 1)
/// and its surface vertices checked against the input (`check_vertex`).
fn run(case: &Case, fixed: bool, iters: usize, bd: f64) -> LloydOutcome {
    let cfg = LloydConfig {
        boundary_distance: bd,
        max_iters: iters,
        tol: 0.0,
        fixed_boundary: fixed,
        ..LloydConfig::default()
    };
    run_with(case, &cfg, &mut |_| {})
}

/// [`run`] with any configuration, and `each` called on every record.
fn run_with(
    case: &Case,
    cfg: &LloydConfig,
    each: &mut dyn FnMut(&cvdt_cvt::IterationRecord),
) -> LloydOutcome {
    let fixed = cfg.fixed_boundary;
    let (opts, recovery) = (SurfaceOptions::default(), RecoveryOptions::default());
    let boundary = Boundary {
        mesh: &case.boundary,
        surface: Some(SurfaceInput {
            surface: &case.surface,
            options: &opts,
            recovery: &recovery,
        }),
    };
    let sizing = SizingField::Constant(0.14);
    let input = case.surface.points();
    let mut seen = 0;
    let out = lloyd(boundary, &case.initial, &sizing, cfg, &mut |r, mesh| {
        assert_eq!(r.iteration, seen);
        seen += 1;
        mesh.check(CheckOptions::delaunay()).unwrap();
        let vol: f64 = mesh.domain_tets().map(|t| mesh.volume(t)).sum();
        assert!(
            (vol - 1.0).abs() < 1e-9,
            "iteration {}: volume {vol}",
            r.iteration
        );
        for (v, p0) in input.iter().enumerate() {
            check_vertex(*p0, mesh.point(VertId(v as u32)), fixed);
        }
        assert_eq!(r.projected, r.dropped.near_movable);
        assert!(r.boundary_moved - r.surface_relaxed + r.moves_refused == r.projected);
        each(r);
    })
    .unwrap();
    assert_eq!(seen, out.iterations);
    out
}

/// A cube surface vertex moved from `p0` to `p`: a corner stays, an edge
/// vertex keeps its two bound coordinates, a face vertex its one; with a
/// fixed boundary nothing moves. Bit-identical comparisons.
fn check_vertex(p0: DVec3, p: DVec3, fixed: bool) {
    let bound = |x: f64| x == 0.0 || x == 1.0;
    let on = p0.to_array().iter().filter(|&&x| bound(x)).count();
    for a in 0..3 {
        if fixed || on == 3 || bound(p0[a]) {
            assert_eq!(p0[a].to_bits(), p[a].to_bits(), "{p0} moved to {p}");
        } else {
            assert!(p[a] > 0.0 && p[a] < 1.0, "{p0} left its face or edge: {p}");
        }
    }
}

#[test]
fn fixed_boundary_keeps_every_surface_vertex() {
    let case = cube(4, 600, 3);
    let out = run(&case, true, 8, 0.5);
    assert_eq!(out.boundary_moved, 0);
    assert!(out.face_refs.is_none());
    assert_eq!(out.boundary.num_points(), case.boundary.num_points());
}

#[test]
fn projection_merge_moves_face_and_edge_vertices_only_on_their_planes() {
    let case = cube(4, 600, 3);
    let out = run(&case, false, 12, 0.5);
    assert!(out.boundary_moved > 0, "no boundary vertex moved");
    let pts = out.surface_points.as_ref().unwrap();
    let input = case.surface.points();
    let moved_face = (0..input.len())
        .filter(|&v| case.surface.vert_kinds()[v] != VertKind::Fixed && pts[v] != input[v])
        .count();
    assert!(moved_face > 0);
    for (v, p0) in input.iter().enumerate() {
        check_vertex(*p0, pts[v], false);
        assert_eq!(out.mesh.point(VertId(v as u32)), pts[v]);
    }
    // Every boundary face of the final mesh has a surface id.
    let refs = out.face_refs.as_ref().unwrap();
    let mut faces = 0;
    for t in out.mesh.domain_tets() {
        for i in 0..4 {
            if out.mesh.region(out.mesh.adj(t, i).tet()) != out.mesh.region(t) {
                let mut k = out.mesh.face_verts(t, i);
                k.sort_unstable();
                assert_eq!(refs.get(&k), Some(&1));
                faces += 1;
            }
        }
    }
    assert_eq!(faces, refs.len());
}

/// Quality against the fixed boundary on the same input. Measured (25
/// iterations, release): 4×4 faces, 600 points, distance 0.5 H: mean Q
/// 0.664 / 0.689, Q < 0.1: 1 / 5 (moved / fixed); 6×6 faces, 400 points,
/// 0.25 H: 0.676 / 0.669, 9 / 8. Projection/merge removes the worst
/// elements on the coarse surface but does not raise the mean there, so
/// this pins the measured behaviour rather than a gain in both figures.
#[test]
fn projection_merge_against_the_fixed_boundary() {
    let case = cube(4, 600, 3);
    let (q_init, _) = summary(&case.initial);
    let fixed = run(&case, true, 25, 0.5);
    let moved = run(&case, false, 25, 0.5);
    let (qf, bf) = summary(&fixed.mesh);
    let (qm, bm) = summary(&moved.mesh);
    assert!(qf > q_init && qm > q_init);
    assert!(bm < bf, "Q < 0.1: {bm} (moved) vs {bf} (fixed)");
    assert!(qm > qf - 0.04, "mean Q {qm} (moved) vs {qf} (fixed)");
}

/// Surface relaxation (`LloydConfig::surface_relax`) with §4.3 switched
/// off: face and edge vertices take Lloyd steps inside their planes and
/// lines (checked bit for bit by `run_with` at every iteration, with the
/// mesh constrained Delaunay and of volume 1), and the whole energy F,
/// which such steps decrease, never rises. Lower F is not higher quality:
/// measured here (20 iterations, 5×5 faces, 500 points) mean Q is 0.679
/// relaxed vs 0.695 with the surface kept, while on paper1_cube (200
/// iterations) CCVDT gains 0.710 -> 0.718 and Q < 0.1 drops 26 -> 18; so
/// the option stays off by default and no quality gain is asserted.
#[test]
fn surface_relaxation_moves_within_the_geometry_and_lowers_the_energy() {
    let case = cube(5, 500, 7);
    let base = LloydConfig {
        boundary_distance: 0.0,
        max_iters: 20,
        tol: 0.0,
        full_energy: true,
        ..LloydConfig::default()
    };
    let relaxed_cfg = LloydConfig {
        surface_relax: true,
        ..base.clone()
    };
    let mut energies = Vec::new();
    let mut relaxed = 0;
    let out = run_with(&case, &relaxed_cfg, &mut |r| {
        assert_eq!(
            r.dropped,
            cvdt_cvt::DropCounts::default(),
            "no drops in this case"
        );
        energies.push(r.energy);
        relaxed += r.surface_relaxed;
    });
    assert!(relaxed > 0, "no surface vertex moved");
    for w in energies.windows(2) {
        assert!(w[1] <= w[0] * (1.0 + 1e-9), "F rose: {} -> {}", w[0], w[1]);
    }
    let pts = out.surface_points.as_ref().unwrap();
    let input = case.surface.points();
    assert!((0..input.len()).any(|v| pts[v] != input[v]));
    // Off, nothing relaxes.
    run_with(&case, &LloydConfig { max_iters: 3, ..base }, &mut |r| {
        assert_eq!(r.surface_relaxed, 0)
    });
}

/// Without the fixed vertices' cells (`full_energy` off, no L-BFGS, no
/// surface relaxation) the exterior tetrahedra get no dual points; the
/// free vertices' cells never reach them, so the iterates are bit for bit
/// those computed with every dual point. A box with a cavity, whose hole
/// is filled with exterior tetrahedra inside the hull.
#[test]
fn free_cells_do_not_need_the_exterior_dual_points() {
    let (points, tris) = cvdt_test_support::box_with_cavity(3);
    let refs = vec![1; tris.len()];
    let surface = validate_surface(&points, &tris, &refs, &SurfaceOptions::default()).unwrap();
    let mut rec = recover(&surface, &RecoveryOptions::default()).unwrap();
    classify_regions(&mut rec, &surface);
    let boundary = rec.delaunay.mesh().clone();
    let hole = boundary
        .live_tets()
        .filter(|&t| !boundary.is_hull(t) && boundary.region(t) == cvdt_tetmesh::EXTERIOR)
        .count();
    assert!(hole > 10, "only {hole} exterior tetrahedra inside the hull");
    let mut d = Delaunay::from_mesh(boundary.clone());
    for p in random_points(400, 5, DVec3::splat(0.02), DVec3::splat(0.98)) {
        let in_cavity = (p - DVec3::splat(0.5)).abs().max_element() < 0.2 + 0.03;
        if !in_cavity {
            let _ = d.insert(p, VertKind::Interior, TetId::NONE);
        }
    }
    let case = Case {
        surface,
        boundary,
        initial: d.into_mesh(),
    };
    let with = |full_energy: bool| LloydConfig {
        max_iters: 6,
        tol: 0.0,
        fixed_boundary: true,
        full_energy,
        ..LloydConfig::default()
    };
    let (mut skip, mut all) = (Vec::new(), Vec::new());
    let a = run_with_volume(&case, &with(false), &mut |r| skip.push(r.energy_free.to_bits()));
    let b = run_with_volume(&case, &with(true), &mut |r| all.push(r.energy_free.to_bits()));
    assert_eq!(skip, all);
    let bits = |o: &LloydOutcome| -> Vec<[u64; 3]> {
        o.mesh
            .points()
            .iter()
            .map(|p| p.to_array().map(f64::to_bits))
            .collect()
    };
    assert_eq!(bits(&a), bits(&b));
    assert!(a.records.iter().all(|r| r.free_vertices > 100));
}

/// [`run_with`] for a domain of any volume (the box with a cavity).
fn run_with_volume(
    case: &Case,
    cfg: &LloydConfig,
    each: &mut dyn FnMut(&cvdt_cvt::IterationRecord),
) -> LloydOutcome {
    let (opts, recovery) = (SurfaceOptions::default(), RecoveryOptions::default());
    let boundary = Boundary {
        mesh: &case.boundary,
        surface: Some(SurfaceInput {
            surface: &case.surface,
            options: &opts,
            recovery: &recovery,
        }),
    };
    let sizing = SizingField::Constant(0.14);
    lloyd(boundary, &case.initial, &sizing, cfg, &mut |r, mesh| {
        mesh.check(CheckOptions::delaunay()).unwrap();
        each(r);
    })
    .unwrap()
}
