//! End-to-end tests of the 3D constrained Lloyd iteration (Du–Wang 2003
//! §4): Voronoi cell moments on known shapes, the restricted cells tiling
//! the domain, energy descent, validity of the final constrained Delaunay
//! mesh, quality gain and thread-count determinism, on a unit cube whose
//! subdivided surface is the stored boundary tetrahedralization.

use cvdt_cvt::{cell_moments_of, lloyd, LloydConfig, LloydOutcome, Restriction};
use cvdt_delaunay3d::{Delaunay, Inserted};
use cvdt_sizing::SizingField;
use cvdt_test_support::{box_mesh, random_points};
use cvdt_tetmesh::{CheckOptions, TetId, TetMesh, VertId, VertKind, EXTERIOR};
use glam::DVec3;

/// The Delaunay mesh of `points`, finite tetrahedra region 1, hull faces
/// constrained, every vertex `kind`.
fn closed_mesh(points: &[DVec3], kind: VertKind) -> TetMesh {
    let (mut mesh, report) = Delaunay::from_points(points).unwrap();
    assert!(report.duplicates.is_empty());
    let tets: Vec<TetId> = mesh.live_tets().collect();
    for &t in &tets {
        mesh.set_region(t, if mesh.is_hull(t) { EXTERIOR } else { 1 });
    }
    for &t in &tets {
        if mesh.is_hull(t) {
            continue;
        }
        for i in 0..4 {
            if mesh.is_hull(mesh.adj(t, i).tet()) {
                mesh.set_constrained(t, i, true);
            }
        }
    }
    for v in 0..mesh.num_points() {
        mesh.set_vert_kind(VertId(v as u32), kind);
    }
    mesh
}

/// The unit cube's boundary tetrahedralization (surface grid `n × n` per
/// face) and the initial mesh with `interior` random points.
fn cube_case(n: usize, interior: usize, seed: u64) -> (TetMesh, TetMesh) {
    let (points, _) = box_mesh(DVec3::ZERO, DVec3::ONE, n);
    let boundary = closed_mesh(&points, VertKind::Fixed);
    let mut d = Delaunay::from_mesh(boundary.clone());
    for p in random_points(interior, seed, DVec3::splat(0.02), DVec3::splat(0.98)) {
        assert!(matches!(
            d.insert(p, VertKind::Interior, TetId::NONE),
            Ok(Inserted::New(_))
        ));
    }
    (boundary, d.into_mesh())
}

fn region_volume(mesh: &TetMesh) -> f64 {
    mesh.domain_tets().map(|t| mesh.volume(t)).sum()
}

fn mean_quality(mesh: &TetMesh) -> f64 {
    let q: Vec<f64> = mesh
        .domain_tets()
        .map(|t| cvdt_quality::tet::quality(&mesh.tet(t).map(|v| mesh.point(v))))
        .collect();
    q.iter().sum::<f64>() / q.len() as f64
}

fn cfg(restrict: Restriction, iters: usize) -> LloydConfig {
    LloydConfig {
        max_iters: iters,
        tol: 0.0,
        restrict,
        ..LloydConfig::default()
    }
}

fn run(boundary: &TetMesh, initial: &TetMesh, sizing: &SizingField, cfg: &LloydConfig) -> LloydOutcome {
    let mut seen = 0;
    let out = lloyd(boundary, initial, sizing, cfg, &mut |r, _| {
        assert_eq!(r.iteration, seen);
        seen += 1;
    })
    .unwrap();
    assert_eq!(out.iterations, seen);
    out
}

/// The centre of a 5×5×5 lattice has the unit cube as Voronoi cell,
/// however the cospherical Delaunay configuration is resolved: volume 1,
/// centroid the vertex itself, energy `∫ |x|^2 = 3 · 1/12`.
#[test]
fn lattice_centre_cell_is_the_unit_cube() {
    let mut points = Vec::new();
    for i in 0..5 {
        for j in 0..5 {
            for k in 0..5 {
                points.push(DVec3::new(i as f64, j as f64, k as f64));
            }
        }
    }
    let mut mesh = closed_mesh(&points, VertKind::Fixed);
    let centre = VertId(2 * 25 + 2 * 5 + 2);
    assert_eq!(mesh.point(centre), DVec3::splat(2.0));
    mesh.set_vert_kind(centre, VertKind::Interior);
    let sizing = SizingField::Constant(1.0);
    for restrict in [
        Restriction::Clip,
        Restriction::PaperRule,
        Restriction::Unrestricted,
    ] {
        let m = cell_moments_of(&mesh, centre, &sizing, &cfg(restrict, 1));
        assert!((m.volume - 1.0).abs() < 1e-12, "{restrict:?}: {m:?}");
        assert!((m.mass - 1.0).abs() < 1e-12, "{restrict:?}: {m:?}");
        let c = m.centroid().unwrap();
        assert!((c - DVec3::splat(2.0)).length() < 1e-12, "{restrict:?}: {c}");
        assert!((m.energy - 0.25).abs() < 1e-12, "{restrict:?}: {m:?}");
    }
}

/// A corner vertex of the lattice: its clipped cell is the cube corner
/// `[0, 1/2]^3`, with centroid `(1/4, 1/4, 1/4)`.
#[test]
fn clipped_corner_cell_is_an_eighth_cube() {
    let mut points = Vec::new();
    for i in 0..3 {
        for j in 0..3 {
            for k in 0..3 {
                points.push(DVec3::new(i as f64, j as f64, k as f64));
            }
        }
    }
    let mesh = closed_mesh(&points, VertKind::Fixed);
    let sizing = SizingField::Constant(1.0);
    let m = cell_moments_of(&mesh, VertId(0), &sizing, &cfg(Restriction::Clip, 1));
    assert!((m.volume - 0.125).abs() < 1e-12, "{m:?}");
    assert!((m.centroid().unwrap() - DVec3::splat(0.25)).length() < 1e-12);
}

/// With clipping, the restricted cells of all vertices tile the cube.
#[test]
fn clipped_cells_partition_the_domain() {
    let (_, initial) = cube_case(3, 150, 7);
    let sizing = SizingField::Constant(0.2);
    let c = cfg(Restriction::Clip, 1);
    let total: f64 = (0..initial.num_points())
        .map(|v| cell_moments_of(&initial, VertId(v as u32), &sizing, &c).volume)
        .sum();
    assert!((total - 1.0).abs() < 1e-9, "{total}");
    // The paper's rule drops whole sub-tetrahedra: it covers less.
    let p = cfg(Restriction::PaperRule, 1);
    let paper: f64 = (initial.num_points() - 150..initial.num_points())
        .map(|v| cell_moments_of(&initial, VertId(v as u32), &sizing, &p).volume)
        .sum();
    assert!(paper > 0.0 && paper < 1.0, "{paper}");
}

/// Lloyd's energy descent with fixed generators on the boundary (constant
/// density, so the quadrature is exact); no candidate is dropped.
#[test]
fn energy_does_not_increase() {
    let (boundary, initial) = cube_case(3, 200, 11);
    let sizing = SizingField::Constant(0.15);
    let c = LloydConfig {
        boundary_distance: 0.0,
        ..cfg(Restriction::Clip, 12)
    };
    let out = run(&boundary, &initial, &sizing, &c);
    assert_eq!(out.dropped.total(), 0, "{:?}", out.dropped);
    for w in out.records.windows(2) {
        assert!(
            w[1].energy <= w[0].energy * (1.0 + 1e-9),
            "F rose: {} -> {} at {}",
            w[0].energy,
            w[1].energy,
            w[1].iteration
        );
    }
    let first = &out.records[0];
    let last = out.records.last().unwrap();
    assert!(last.energy < first.energy);
    assert!(last.d < first.d);
}

/// Over-relaxation (ω in (0, 2)) is still a descent: F never rises for
/// ω = 1.9 either, and the default ω = 1.6 reaches the tolerance in fewer
/// iterations than plain Lloyd (ω = 1) on the same input, to about the
/// same energy.
#[test]
fn over_relaxation_descends_and_converges_faster() {
    let (boundary, initial) = cube_case(3, 200, 11);
    let sizing = SizingField::Constant(0.15);
    let with = |omega: f64, iters: usize, tol: f64| LloydConfig {
        boundary_distance: 0.0,
        over_relaxation: omega,
        tol,
        max_iters: iters,
        ..LloydConfig::default()
    };
    let steep = run(&boundary, &initial, &sizing, &with(1.9, 12, 0.0));
    assert_eq!(steep.dropped.total(), 0);
    for w in steep.records.windows(2) {
        assert!(
            w[1].energy <= w[0].energy * (1.0 + 1e-9),
            "F rose at {}",
            w[1].iteration
        );
    }
    let plain = run(&boundary, &initial, &sizing, &with(1.0, 300, 1e-4));
    let fast = run(&boundary, &initial, &sizing, &with(1.6, 300, 1e-4));
    assert!(plain.converged && fast.converged);
    eprintln!(
        "iterations: plain {}, over-relaxed {}",
        plain.iterations, fast.iterations
    );
    assert!(fast.iterations < plain.iterations);
    let (ep, ef) = (
        plain.records.last().unwrap().energy,
        fast.records.last().unwrap().energy,
    );
    assert!((ef - ep).abs() < 1e-2 * ep, "F {ef} vs {ep}");
    for bad in [0.0, 2.0, f64::NAN] {
        let r = lloyd(&boundary, &initial, &sizing, &with(bad, 1, 0.0), &mut |_, _| {});
        assert!(matches!(r, Err(cvdt_cvt::Error::Config(_))), "{bad}");
    }
}

/// L-BFGS acceleration (`lbfgs_memory`): the energy F over every cell
/// never rises (a step that would raise it is undone), the final mesh is
/// valid, and it reaches the tolerance in fewer iterations than the
/// over-relaxed Lloyd default, at no higher energy.
#[test]
fn lbfgs_descends_and_converges_faster() {
    let (boundary, initial) = cube_case(3, 200, 11);
    let sizing = SizingField::Constant(0.15);
    let with = |memory: usize| LloydConfig {
        boundary_distance: 0.0,
        lbfgs_memory: memory,
        tol: 1e-6,
        max_iters: 400,
        ..LloydConfig::default()
    };
    let lloyd_run = run(
        &boundary,
        &initial,
        &sizing,
        &LloydConfig {
            full_energy: true,
            ..with(0)
        },
    );
    let qn = run(&boundary, &initial, &sizing, &with(5));
    assert!(lloyd_run.converged && qn.converged);
    assert_eq!(qn.dropped.total(), 0);
    for w in qn.records.windows(2) {
        assert!(
            w[1].energy <= w[0].energy,
            "F rose: {} -> {} at {}",
            w[0].energy,
            w[1].energy,
            w[1].iteration
        );
    }
    let steps = qn.records.iter().filter(|r| r.lbfgs_step).count();
    eprintln!(
        "iterations: Lloyd {}, L-BFGS {} ({steps} quasi-Newton steps, {} undone)",
        lloyd_run.iterations,
        qn.iterations,
        qn.records.iter().filter(|r| r.lbfgs_rejected).count()
    );
    assert!(steps > 0);
    assert!(2 * qn.iterations < lloyd_run.iterations);
    let (el, eq) = (
        lloyd_run.records.last().unwrap().energy,
        qn.records.last().unwrap().energy,
    );
    assert!(eq <= el * (1.0 + 1e-3), "F {eq} vs {el}");
    check_final(&boundary, &initial, &qn);
    // The returned mesh is not an unjudged trial: its F is at most the
    // last record's (the last move is Lloyd's, which never raises F).
    let f_out = energy_of(&qn.mesh, &sizing);
    assert!(f_out <= eq, "F of the returned mesh {f_out} vs last record {eq}");
}

/// F of a mesh: every vertex's restricted cell, as the iteration sums it.
fn energy_of(mesh: &TetMesh, sizing: &SizingField) -> f64 {
    let c = LloydConfig::default();
    (0..mesh.num_points())
        .filter(|&v| mesh.vert_tet(VertId(v as u32)) != TetId::NONE)
        .map(|v| cell_moments_of(mesh, VertId(v as u32), sizing, &c).energy)
        .sum()
}

/// With L-BFGS the iteration is still bit-identical for any thread count.
#[test]
fn lbfgs_is_bit_identical_for_one_and_two_threads() {
    let (boundary, initial) = cube_case(3, 150, 19);
    let sizing = SizingField::Constant(0.15);
    let c = LloydConfig {
        lbfgs_memory: 4,
        max_iters: 8,
        tol: 0.0,
        ..LloydConfig::default()
    };
    let (a, b) = (
        on_threads(1, || run(&boundary, &initial, &sizing, &c)),
        on_threads(2, || run(&boundary, &initial, &sizing, &c)),
    );
    assert!(a.records.iter().any(|r| r.lbfgs_step));
    assert_eq!(point_bits(&a), point_bits(&b));
}

/// `f` run on a rayon pool of `threads` threads.
fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

/// The bits of every final point, for bit-identity comparisons.
fn point_bits(o: &LloydOutcome) -> Vec<[u64; 3]> {
    o.mesh
        .points()
        .iter()
        .map(|p| p.to_array().map(f64::to_bits))
        .collect()
}

fn check_final(boundary: &TetMesh, initial: &TetMesh, out: &LloydOutcome) {
    out.mesh.check(CheckOptions::delaunay()).unwrap();
    let (vb, vf) = (region_volume(boundary), region_volume(&out.mesh));
    assert!((vb - vf).abs() < 1e-12 * vb, "{vb} vs {vf}");
    assert!(mean_quality(&out.mesh) > mean_quality(initial));
    let interior = out.mesh.num_points() - boundary.num_points();
    let before = initial.num_points() - boundary.num_points();
    assert_eq!(interior + out.dropped.total(), before);
    for v in 0..out.mesh.num_points() {
        assert_eq!(
            out.mesh.vert_kind(VertId(v as u32)) == VertKind::Interior,
            v >= boundary.num_points()
        );
    }
}

#[test]
fn final_mesh_is_valid_and_better_clip() {
    let (boundary, initial) = cube_case(4, 250, 3);
    let sizing = SizingField::Constant(0.14);
    let out = run(&boundary, &initial, &sizing, &cfg(Restriction::Clip, 20));
    check_final(&boundary, &initial, &out);
}

#[test]
fn final_mesh_is_valid_and_better_paper_rule() {
    let (boundary, initial) = cube_case(4, 250, 5);
    let sizing = SizingField::Constant(0.14);
    let out = run(&boundary, &initial, &sizing, &cfg(Restriction::PaperRule, 20));
    check_final(&boundary, &initial, &out);
}

/// A graded field: `H` from 0.08 at x = 0 to 0.25 at x = 1.
#[test]
fn graded_density_runs_and_converges_towards_the_sizing() {
    let (boundary, initial) = cube_case(4, 300, 9);
    let sizing = SizingField::from(cvdt_sizing::Field::Linear {
        at: [0.0; 3],
        value: 0.08,
        gradient: [0.17, 0.0, 0.0],
    });
    let out = run(&boundary, &initial, &sizing, &cfg(Restriction::Clip, 15));
    check_final(&boundary, &initial, &out);
}

#[test]
fn tolerance_stops_the_iteration() {
    let (boundary, initial) = cube_case(3, 100, 13);
    let sizing = SizingField::Constant(0.2);
    let c = LloydConfig {
        tol: 1e-3,
        max_iters: 200,
        ..LloydConfig::default()
    };
    let out = run(&boundary, &initial, &sizing, &c);
    assert!(out.converged);
    assert!(out.records.last().unwrap().d < 1e-3);
    assert!(out.records.iter().rev().skip(1).all(|r| r.d >= 1e-3));
}

#[test]
fn bit_identical_for_one_and_two_threads() {
    let (boundary, initial) = cube_case(3, 200, 17);
    let sizing = SizingField::Constant(0.15);
    let c = cfg(Restriction::Clip, 5);
    let (a, b) = (
        on_threads(1, || run(&boundary, &initial, &sizing, &c)),
        on_threads(2, || run(&boundary, &initial, &sizing, &c)),
    );
    assert_eq!(point_bits(&a), point_bits(&b));
    let e = |o: &LloydOutcome| -> Vec<u64> { o.records.iter().map(|r| r.energy.to_bits()).collect() };
    assert_eq!(e(&a), e(&b));
}

#[test]
fn bad_input_is_an_error() {
    let (boundary, _) = cube_case(2, 0, 1);
    let small = TetMesh::new();
    let sizing = SizingField::Constant(0.2);
    let r = lloyd(
        &boundary,
        &small,
        &sizing,
        &LloydConfig::default(),
        &mut |_, _| {},
    );
    assert!(matches!(r, Err(cvdt_cvt::Error::NotAnExtension { .. })));
}

/// The performance probe of issue 5 (about 27k tetrahedra): prints the
/// per-iteration split with `--nocapture`; asserts only validity.
#[test]
fn perf_probe_27k_tets() {
    let (boundary, initial) = cube_case(8, 4000, 21);
    let sizing = SizingField::Constant(0.063);
    for (restrict, full_energy) in [
        (Restriction::Clip, true),
        (Restriction::Clip, false),
        (Restriction::PaperRule, false),
    ] {
        let c = LloydConfig {
            full_energy,
            ..cfg(restrict, 2)
        };
        let out = run(&boundary, &initial, &sizing, &c);
        for r in &out.records {
            println!(
                "{restrict:?} full_energy {full_energy} it {} tets {} free {} centroids {:.1} ms rebuild {:.1} ms D {:.3e} F {:.6e} dropped {:?}",
                r.iteration,
                r.tets,
                r.free_vertices,
                r.centroid_seconds * 1e3,
                r.rebuild_seconds * 1e3,
                r.d,
                r.energy,
                r.dropped
            );
        }
        assert!(out.records[0].tets > 20_000);
    }
}

/// Mean x of a tetrahedron's corners (which side of x = 1/2 it is on).
fn centroid_x(m: &TetMesh, t: TetId) -> f64 {
    m.tet(t).iter().map(|&v| m.point(v).x).sum::<f64>() / 4.0
}

/// The cube split at x = 1/2 into regions 1 and 2 by constrained faces of a
/// 3×3×3 lattice (all lattice vertices fixed), and the initial mesh with
/// `interior` random points away from the interface: (boundary, initial).
fn two_region_case(interior: usize, seed: u64) -> (TetMesh, TetMesh) {
    let mut points = Vec::new();
    for i in 0..3 {
        for j in 0..3 {
            for k in 0..3 {
                points.push(DVec3::new(i as f64, j as f64, k as f64) * 0.5);
            }
        }
    }
    let (mut boundary, _) = Delaunay::from_points(&points).unwrap();
    let tets: Vec<TetId> = boundary.live_tets().collect();
    for &t in &tets {
        let r = if boundary.is_hull(t) {
            EXTERIOR
        } else if centroid_x(&boundary, t) < 0.5 {
            1
        } else {
            2
        };
        boundary.set_region(t, r);
    }
    for &t in &tets {
        for i in 0..4 {
            let n = boundary.adj(t, i).tet();
            if boundary.region(t) != boundary.region(n) {
                boundary.set_constrained(t, i, true);
            }
        }
    }
    for v in 0..boundary.num_points() {
        boundary.set_vert_kind(VertId(v as u32), VertKind::Fixed);
    }
    let mut d = Delaunay::from_mesh(boundary.clone());
    for p in random_points(interior, seed, DVec3::splat(0.02), DVec3::splat(0.98)) {
        if (p.x - 0.5).abs() > 0.01 {
            assert!(matches!(
                d.insert(p, VertKind::Interior, TetId::NONE),
                Ok(Inserted::New(_))
            ));
        }
    }
    (boundary, d.into_mesh())
}

/// Two regions: the cube split at x = 1/2 by constrained faces of a
/// 3×3×3 lattice (all lattice vertices fixed). Cells are restricted to
/// their own region; the interface survives every rebuild.
#[test]
fn two_regions_keep_their_volumes_and_interface() {
    let (boundary, initial) = two_region_case(200, 23);
    let sizing = SizingField::Constant(0.15);
    // Restricted cells of one region's free vertices stay in that region.
    let c = cfg(Restriction::Clip, 1);
    for v in boundary.num_points()..initial.num_points() {
        let v = VertId(v as u32);
        let m = cell_moments_of(&initial, v, &sizing, &c);
        let side = initial.point(v).x < 0.5;
        assert_eq!(m.centroid().unwrap().x < 0.5, side);
    }
    for restrict in [Restriction::Clip, Restriction::PaperRule] {
        let out = run(&boundary, &initial, &sizing, &cfg(restrict, 10));
        out.mesh.check(CheckOptions::delaunay()).unwrap();
        for r in [1, 2] {
            let vol: f64 = out
                .mesh
                .domain_tets()
                .filter(|&t| out.mesh.region(t) == r)
                .map(|t| out.mesh.volume(t))
                .sum();
            assert!((vol - 0.5).abs() < 1e-12, "region {r}: {vol}");
        }
        for t in out.mesh.domain_tets() {
            let x = centroid_x(&out.mesh, t);
            assert_eq!(out.mesh.region(t) == 1, x < 0.5, "{restrict:?}");
        }
        assert!(mean_quality(&out.mesh) > mean_quality(&initial));
    }
}

/// A quasi-Newton step that raises F is undone and Lloyd's step taken from
/// the same generators: the undone evaluation is recorded with the same F,
/// and F over the records still never rises. This input's L-BFGS step at
/// iteration 70 raises F: judged by iteration 71, it is undone; with 71
/// iterations in all it is never taken (the last iteration takes Lloyd's
/// step), so the returned mesh is never an unjudged trial.
#[test]
fn lbfgs_undoes_a_step_that_raises_the_energy() {
    let (boundary, initial) = cube_case(4, 400, 7);
    let sizing = SizingField::Constant(0.12);
    let with = |iters: usize| LloydConfig {
        lbfgs_memory: 8,
        tol: 0.0,
        max_iters: iters,
        ..LloydConfig::default()
    };
    let out = run(&boundary, &initial, &sizing, &with(72));
    let undone: Vec<&cvdt_cvt::IterationRecord> = out.records.iter().filter(|r| r.lbfgs_rejected).collect();
    assert!(!undone.is_empty(), "no step was undone");
    for w in out.records.windows(2) {
        assert!(w[1].energy <= w[0].energy, "F rose at {}", w[1].iteration);
        if w[1].lbfgs_rejected {
            assert!(w[0].lbfgs_step, "only a quasi-Newton step is undone");
            assert_eq!(
                (w[1].energy, w[1].d),
                (w[0].energy, w[0].d),
                "the same generators again"
            );
            assert!(!w[1].lbfgs_step, "Lloyd's step after an undo");
        }
    }
    out.mesh.check(CheckOptions::delaunay()).unwrap();
    for o in [&out, &run(&boundary, &initial, &sizing, &with(71))] {
        let last = o.records.last().unwrap();
        assert!(!last.lbfgs_step, "the last move is Lloyd's");
        let f_out = energy_of(&o.mesh, &sizing);
        assert!(
            f_out <= last.energy,
            "F of the returned mesh {f_out} vs last record {}",
            last.energy
        );
    }
}

/// Relocation (vertices moved in place, Delaunay restored by flips, the
/// vertices whose move inverts a tetrahedron removed and inserted again)
/// and the rebuild by reinsertion give the same iterates: the constrained Delaunay
/// mesh of points in general position is unique, so only the summation
/// order of the cells (tetrahedron ids differ) separates them, by rounding.
#[test]
fn relocation_gives_the_iterates_of_the_rebuild() {
    let (boundary, initial) = cube_case(4, 250, 3);
    let sizing = SizingField::Constant(0.14);
    let with = |relocate: bool| LloydConfig {
        relocate,
        ..cfg(Restriction::Clip, 15)
    };
    let on = run(&boundary, &initial, &sizing, &with(true));
    let off = run(&boundary, &initial, &sizing, &with(false));
    let relocated = on.records.iter().filter(|r| r.relocated).count();
    assert!(relocated >= 12, "only {relocated} of 15 iterations relocated");
    assert!(on.records.iter().map(|r| r.repair_flips).sum::<usize>() > 0);
    // The first, long moves invert tetrahedra: those vertices were removed
    // and inserted again.
    assert!(on.records.iter().map(|r| r.reinserted).sum::<usize>() > 0);
    assert!(off.records.iter().all(|r| !r.relocated));
    for (a, b) in on.records.iter().zip(&off.records) {
        assert!(
            (a.energy - b.energy).abs() <= 1e-9 * b.energy,
            "iteration {}: F {} vs {}",
            a.iteration,
            a.energy,
            b.energy
        );
    }
    check_final(&boundary, &initial, &on);
    // Same final points, matched by position (the ids differ).
    assert_eq!(on.mesh.num_points(), off.mesh.num_points());
    for p in off.mesh.points() {
        let nearest = on
            .mesh
            .points()
            .iter()
            .map(|q| (*q - *p).length())
            .fold(f64::INFINITY, f64::min);
        assert!(nearest < 1e-9, "{p} has no counterpart ({nearest})");
    }
    assert_eq!(on.mesh.finite_tets().count(), off.mesh.finite_tets().count());
}

/// Review of the relocation: with L-BFGS (trial steps, undone steps, the
/// generator numbering carried by `origin`) relocation and rebuild still
/// give the same iterates, and the relocated run is bit-identical for one
/// and two threads.
#[test]
fn relocation_gives_the_iterates_of_the_rebuild_with_lbfgs() {
    for (n, interior, seed, h, memory, iters) in [(3, 200, 11, 0.15, 5, 60), (4, 400, 7, 0.12, 8, 72)] {
        let (boundary, initial) = cube_case(n, interior, seed);
        let sizing = SizingField::Constant(h);
        let with = |relocate: bool| LloydConfig {
            relocate,
            lbfgs_memory: memory,
            tol: 0.0,
            max_iters: iters,
            ..LloydConfig::default()
        };
        let on = run(&boundary, &initial, &sizing, &with(true));
        let off = run(&boundary, &initial, &sizing, &with(false));
        let relocated = on.records.iter().filter(|r| r.relocated).count();
        let steps = on.records.iter().filter(|r| r.lbfgs_step).count();
        let undone = on.records.iter().filter(|r| r.lbfgs_rejected).count();
        eprintln!(
            "relocated {relocated} of {iters}, reinserted {}, L-BFGS steps {steps}, undone {undone}",
            on.records.iter().map(|r| r.reinserted).sum::<usize>()
        );
        assert!(relocated > iters / 2 && steps > 0);
        for (a, b) in on.records.iter().zip(&off.records) {
            assert_eq!(
                (a.lbfgs_step, a.lbfgs_rejected),
                (b.lbfgs_step, b.lbfgs_rejected),
                "iteration {}",
                a.iteration
            );
            assert!(
                (a.energy - b.energy).abs() <= 1e-9 * b.energy,
                "iteration {}: F {} vs {}",
                a.iteration,
                a.energy,
                b.energy
            );
        }
        check_final(&boundary, &initial, &on);
        let again = on_threads(2, || run(&boundary, &initial, &sizing, &with(true)));
        assert_eq!(point_bits(&on), point_bits(&again));
    }
}

/// Review of the relocation: two regions (interface constrained), with and
/// without relocation, the same iterates; volumes and interface kept.
#[test]
fn relocation_with_two_regions_gives_the_iterates_of_the_rebuild() {
    let (boundary, initial) = two_region_case(300, 29);
    let sizing = SizingField::Constant(0.13);
    // F here is negative: the Fixed vertices on the interface x = 0.5 get
    // negative cell masses (pre-existing, cell.rs); only equality matters.
    for memory in [0, 5] {
        let with = |relocate: bool| LloydConfig {
            relocate,
            lbfgs_memory: memory,
            ..cfg(Restriction::Clip, 30)
        };
        let on = run(&boundary, &initial, &sizing, &with(true));
        let off = run(&boundary, &initial, &sizing, &with(false));
        let relocated = on.records.iter().filter(|r| r.relocated).count();
        eprintln!(
            "memory {memory}: relocated {relocated}, reinserted {}",
            on.records.iter().map(|r| r.reinserted).sum::<usize>()
        );
        assert!(relocated > 10);
        for (a, b) in on.records.iter().zip(&off.records) {
            assert!(
                (a.energy - b.energy).abs() <= 1e-9 * b.energy.abs(),
                "memory {memory}, iteration {}: F {} vs {}",
                a.iteration,
                a.energy,
                b.energy
            );
        }
        on.mesh.check(CheckOptions::delaunay()).unwrap();
        for r in [1, 2] {
            let vol: f64 = on
                .mesh
                .domain_tets()
                .filter(|&t| on.mesh.region(t) == r)
                .map(|t| on.mesh.volume(t))
                .sum();
            assert!((vol - 0.5).abs() < 1e-12, "region {r}: {vol}");
        }
        for t in on.mesh.domain_tets() {
            assert_eq!(on.mesh.region(t) == 1, centroid_x(&on.mesh, t) < 0.5);
        }
    }
}
