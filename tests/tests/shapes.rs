//! The whole pipeline (initial mesh, CCVDT, CCVDT + Local, and the LOCAL
//! baseline) on the generated shapes of the boundary-recovery issue, at
//! coarse sizes: every stage's mesh passes the exact checker (the pipeline
//! verifies it and fails otherwise) and keeps the domain's volume (outer
//! shells minus cavities; inclusions are regions of it). Quality: no
//! element with Q < 0.1 at the end and a mean Q above the initial mesh's,
//! except where the input forbids it (see each test).

use cvdt_pipeline::{run, Config, Input};
use cvdt_sizing::SizingSpec;
use cvdt_test_support as shapes;
use cvdt_test_support::TriSurface;

fn enclosed_volume(s: &TriSurface) -> f64 {
    s.1.iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| s.0[v as usize]);
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}

/// What the final mesh must show.
#[derive(Clone, Copy)]
struct Bar {
    /// No element with Q < 0.1.
    no_bad: bool,
    /// Mean Q above the initial mesh's.
    better_mean: bool,
}

const FULL: Bar = Bar {
    no_bad: true,
    better_mean: true,
};

fn mesh(name: &str, s: &TriSurface, h: f64, bar: Bar) {
    let input = Input {
        points: s.0.clone(),
        triangles: s.1.clone(),
        tri_refs: vec![1; s.1.len()],
        point_sizes: None,
        faces: None,
    };
    let mut config = Config {
        sizing: Some(SizingSpec::Constant(h)),
        baseline: true,
        ..Config::default()
    };
    config.lloyd.max_iters = 30;
    let out = run(&input, &config, &mut |_| {}).unwrap_or_else(|e| panic!("{name}: {e}"));
    // Outer shells minus cavities (each shell's signed volume: cavities
    // enclose negative volume, inclusions lie inside an outer shell).
    let want: f64 = out
        .surface
        .shells()
        .iter()
        .filter(|sh| sh.kind != cvdt_boundary_recovery::surface::ShellKind::Inclusion)
        .map(|sh| sh.volume)
        .sum();
    assert!(want > 0.0 && want <= enclosed_volume(s) + 1e-12, "{name}: {want}");
    let volume = |m: &cvdt_tetmesh::TetMesh| m.domain_tets().map(|t| m.volume(t)).sum::<f64>();
    assert!(
        (volume(&out.initial.mesh) - want).abs() < 1e-9 * want,
        "{name}: initial volume"
    );
    for (stage, r) in &out.stages {
        let v = volume(&r.mesh);
        assert!(
            (v - want).abs() < 1e-9 * want,
            "{name} {stage}: volume {v} vs {want}"
        );
    }
    let (_, last) = out.final_stage();
    let q0 = out.initial.stats.q_avg();
    let (bad0, bad) = (
        out.initial.stats.bins().counts()[3],
        last.stats.bins().counts()[3],
    );
    assert!(bad <= bad0, "{name}: {bad} elements with Q < 0.1, {bad0} before");
    if bar.no_bad {
        assert_eq!(bad, 0, "{name}: elements with Q < 0.1 remain");
    }
    if bar.better_mean {
        assert!(
            last.stats.q_avg() > q0,
            "{name}: mean Q {} after, {q0} before",
            last.stats.q_avg()
        );
    }
    assert!(
        last.stats.q_min() >= out.initial.stats.q_min(),
        "{name}: Q_min fell"
    );
}

#[test]
fn torus() {
    mesh("torus", &shapes::torus(1.0, 0.35, 48, 16), 0.15, FULL);
}

#[test]
fn nested_spheres() {
    mesh("nested spheres", &shapes::nested_spheres(2), 0.25, FULL);
}

#[test]
fn cube_with_a_cavity() {
    mesh("box with cavity", &shapes::box_with_cavity(4), 0.2, FULL);
}

/// A plate 0.2 thick at H = 0.15: about one element through the thickness,
/// so smoothing trades mean quality for the worst elements (measured: mean
/// 0.346 -> 0.281, Q < 0.1: 1372 -> 15; with flips only after CCVDT, 508
/// remain). Asserted: fewer bad elements, Q_min up, not the mean.
#[test]
fn plate_with_through_holes() {
    let bar = Bar {
        no_bad: false,
        better_mean: false,
    };
    mesh(
        "plate with holes",
        &shapes::plate_with_holes(3, 1.0, 0.2),
        0.15,
        bar,
    );
}

/// A wall of 1/20 at H = 0.1, thinner than the §4.3 band (0.25 H on each
/// side): the band is capped at a quarter of the wall's thickness, so
/// Lloyd keeps the vertices inside the wall (measured: mean Q
/// 0.515 initial, 0.534 final, LOCAL 0.530; with the uncapped band every
/// free vertex was dropped and the final mean was 0.439).
#[test]
fn box_with_a_wall_of_one_twentieth() {
    mesh("thin-walled box", &shapes::thin_walled_box(6), 0.1, FULL);
}

/// Fans of 4.5° triangles: every tetrahedron standing on one is bad, and
/// the surface is kept, so some bad elements must remain.
#[test]
fn slivery_triangles() {
    let bar = Bar {
        no_bad: false,
        better_mean: true,
    };
    mesh("slivery box", &shapes::slivery_box(8), 0.25, bar);
}
