//! Snapshot regressions (insta, RON): per-stage statistics of reduced
//! versions of the three paper cases (coarse sizes, few Lloyd iterations,
//! seconds each), rounded to a stable precision. Regenerate with
//! `cargo xtask snapshots`; under `CI=true` a mismatch fails.

use cvdt_pipeline::{case, run, Config, Input, Outcome};
use cvdt_quality::Stats;
use cvdt_sizing::SizingSpec;
use std::collections::BTreeMap;
use std::path::Path;

fn fixture(name: &str) -> (Input, Config) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fixtures")
        .join(name);
    case::load(&p).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn round(x: f64) -> f64 {
    (x * 1e3).round() / 1e3
}

/// The stable part of a stage's statistics.
fn summary(s: &Stats) -> BTreeMap<&'static str, f64> {
    let b = s.bins().counts();
    BTreeMap::from([
        ("elements", s.elements() as f64),
        ("vertices", s.vertices() as f64),
        ("q_0.7_1.0", b[0] as f64),
        ("q_0.4_0.7", b[1] as f64),
        ("q_0.1_0.4", b[2] as f64),
        ("q_0.0_0.1", b[3] as f64),
        ("q_min", round(s.q_min())),
        ("q_avg", round(s.q_avg())),
        ("dihedral_min_deg", round(s.dihedral_min_deg())),
        ("dihedral_max_deg", round(s.dihedral_max_deg())),
    ])
}

fn stages(out: &Outcome) -> BTreeMap<&'static str, BTreeMap<&'static str, f64>> {
    let mut m = BTreeMap::from([("initial", summary(&out.initial.stats))]);
    for (k, s) in &out.stages {
        m.insert(k, summary(&s.stats));
    }
    m
}

fn reduced(name: &str, h: f64) -> BTreeMap<&'static str, BTreeMap<&'static str, f64>> {
    let (input, mut config) = fixture(name);
    config.sizing = Some(SizingSpec::Constant(h));
    config.lloyd.max_iters = 3;
    config.baseline = true;
    let out = run(&input, &config, &mut |_| {}).expect("meshing");
    stages(&out)
}

#[test]
fn paper1_cube_reduced() {
    insta::assert_ron_snapshot!(reduced("paper1_cube.ron", 0.2));
}

#[test]
fn paper2_cylinders_reduced() {
    insta::assert_ron_snapshot!(reduced("paper2_cylinders.ron", 0.25));
}

#[test]
fn paper3_inclusions_reduced() {
    insta::assert_ron_snapshot!(reduced("paper3_inclusions.ron", 0.2));
}
