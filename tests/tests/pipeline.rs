//! End-to-end properties of the pipeline on the project's fixtures: the
//! initial mesh is exactly constrained Delaunay (the pipeline verifies every
//! stage with `TetMesh::check`), conforms to the input surface (boundary
//! faces tile the input area; region volumes equal the enclosed volumes),
//! later stages keep validity and raise quality, and runs are deterministic.

use cvdt_pipeline::{case, run, to_volume_mesh, Config, Input, Stage};
use cvdt_sizing::SizingSpec;
use cvdt_tetmesh::EXTERIOR;
use glam::DVec3;
use std::collections::BTreeMap;
use std::path::Path;

fn fixture(name: &str) -> (Input, Config) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fixtures")
        .join(name);
    case::load(&p).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn signed_volume_of_surface(points: &[DVec3], tris: &[[u32; 3]]) -> f64 {
    tris.iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| points[i as usize]);
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}

fn area(points: &[DVec3], tris: &[[u32; 3]]) -> f64 {
    tris.iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| points[i as usize]);
            (b - a).cross(c - a).length() / 2.0
        })
        .sum()
}

/// Volume per region and the exported boundary area.
fn measure(
    outcome_mesh: &cvdt_tetmesh::TetMesh,
    face_refs: &std::collections::HashMap<[cvdt_tetmesh::VertId; 3], i32>,
) -> (BTreeMap<u32, f64>, f64) {
    let mut vol = BTreeMap::new();
    for t in outcome_mesh.domain_tets() {
        *vol.entry(outcome_mesh.region(t)).or_insert(0.0) += outcome_mesh.volume(t);
    }
    let vm = to_volume_mesh(outcome_mesh, face_refs);
    (vol, area(&vm.points, &vm.triangles))
}

#[test]
fn cube_initial_mesh_conforms_and_matches_the_paper_count() {
    let (input, mut config) = fixture("paper1_cube.ron");
    config.until = Stage::Initial;
    let out = run(&input, &config, &mut |_| {}).expect("meshing");
    let (vol, bnd_area) = measure(&out.initial.mesh, &out.face_refs);
    assert_eq!(vol.len(), 1);
    assert!((vol[&1] - 1.0).abs() < 1e-9, "volume {}", vol[&1]);
    let input_area = area(&input.points, &input.triangles);
    assert!(
        (bnd_area - input_area).abs() < 1e-9 * input_area,
        "{bnd_area} vs {input_area}"
    );
    // Every boundary face of the export has a surface id (it is a subface
    // of an input triangle).
    let vm = to_volume_mesh(&out.initial.mesh, &out.face_refs);
    assert!(vm.tri_refs.iter().all(|&r| r > 0));
    let n = out.initial.stats.elements() as f64;
    assert!((n - 7263.0).abs() < 0.25 * 7263.0, "{n} elements, paper 7263");
}

#[test]
fn cavity_is_a_hole_and_inclusions_are_regions() {
    // The shell: the cavity gets no tetrahedra.
    let (input, mut config) = fixture("shell.ron");
    config.until = Stage::Initial;
    config.sizing = Some(SizingSpec::Constant(0.25));
    let out = run(&input, &config, &mut |_| {}).expect("meshing shell");
    let (vol, _) = measure(&out.initial.mesh, &out.face_refs);
    let want = signed_volume_of_surface(&input.points, &input.triangles);
    assert_eq!(vol.keys().copied().collect::<Vec<_>>(), vec![1]);
    assert!((vol[&1] - want).abs() < 1e-9 * want, "{} vs {want}", vol[&1]);
    // Nine inclusions: ten regions, total volume 1.
    let (input, mut config) = fixture("paper3_inclusions.ron");
    config.until = Stage::Initial;
    config.sizing = Some(SizingSpec::Constant(0.15));
    let out = run(&input, &config, &mut |_| {}).expect("meshing inclusions");
    let (vol, _) = measure(&out.initial.mesh, &out.face_refs);
    assert_eq!(vol.len(), 10);
    let total: f64 = vol.values().sum();
    assert!((total - 1.0).abs() < 1e-9, "{total}");
    let inclusions = vol.values().filter(|&&v| (v - 0.002097).abs() < 1e-5).count();
    assert_eq!(inclusions, 9, "{vol:?}");
    assert!(out
        .initial
        .mesh
        .domain_tets()
        .all(|t| out.initial.mesh.region(t) != EXTERIOR));
}

#[test]
fn all_stages_stay_valid_and_improve_quality() {
    let (input, mut config) = fixture("torus.ron");
    config.sizing = Some(SizingSpec::Constant(0.2));
    config.lloyd.max_iters = 10;
    config.baseline = true;
    // run() verifies each stage with the exact checker (Delaunay for the
    // initial and CCVDT meshes, combinatorics and orientation after flips).
    let out = run(&input, &config, &mut |_| {}).expect("meshing torus");
    let names: Vec<&str> = out.stages.iter().map(|(k, _)| *k).collect();
    assert_eq!(names, ["ccvdt", "ccvdt_local", "local"]);
    let q0 = out.initial.stats.q_avg();
    let ccvdt = &out.stages[0].1.stats;
    let ccvdt_local = &out.stages[1].1.stats;
    assert!(ccvdt.q_avg() > q0, "CCVDT {} vs initial {q0}", ccvdt.q_avg());
    assert!(ccvdt_local.q_min() >= ccvdt.q_min());
    let want = signed_volume_of_surface(&input.points, &input.triangles);
    for (k, s) in &out.stages {
        let (vol, _) = measure(&s.mesh, s.face_refs(&out));
        let vm = to_volume_mesh(&s.mesh, s.face_refs(&out));
        assert!(
            vm.tri_refs.iter().all(|&r| r > 0),
            "{k}: a boundary face without surface id"
        );
        let v: f64 = vol.values().sum();
        assert!((v - want).abs() < 1e-9 * want, "{k}: volume {v} vs {want}");
    }
}

#[test]
fn same_input_same_bytes_whatever_the_thread_count() {
    let (input, mut config) = fixture("paper1_cube.ron");
    config.sizing = Some(SizingSpec::Constant(0.2));
    config.lloyd.max_iters = 4;
    let run_in = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let out = run(&input, &config, &mut |_| {}).expect("meshing");
            let (_, last) = out.final_stage();
            let vm = to_volume_mesh(&last.mesh, last.face_refs(&out));
            let mut bytes = Vec::new();
            cvdt_io::medit::write_mesh_to(&mut bytes, &vm).unwrap();
            bytes
        })
    };
    let a = run_in(1);
    let b = run_in(2);
    let c = run_in(2);
    assert!(!a.is_empty());
    assert!(a == b && b == c, "output differs between runs or thread counts");
}

/// Lloyd's energy F (over every cell, fixed vertices' too) never rises
/// between iterations that drop no generator, on reduced versions of the
/// three paper cases (the initial meshes of the pipeline, fixed boundary).
#[test]
fn lloyd_energy_decreases_on_the_paper_cases() {
    for (name, h) in [
        ("paper1_cube.ron", 0.15),
        ("paper2_cylinders.ron", 0.09),
        ("paper3_inclusions.ron", 0.12),
    ] {
        let (input, mut config) = fixture(name);
        config.until = Stage::Initial;
        config.sizing = Some(SizingSpec::Constant(h));
        let out = run(&input, &config, &mut |_| {}).expect("meshing");
        let cfg = cvdt_cvt::LloydConfig {
            max_iters: 5,
            full_energy: true,
            fixed_boundary: true,
            ..cvdt_cvt::LloydConfig::default()
        };
        let mut records = Vec::new();
        cvdt_cvt::lloyd(
            &out.boundary,
            &out.initial.mesh,
            &out.sizing,
            &cfg,
            &mut |r, _| records.push(r.clone()),
        )
        .expect("lloyd");
        assert!(records.len() >= 2, "{name}: {} iterations", records.len());
        let mut compared = 0;
        for w in records.windows(2) {
            if w[0].dropped.total() > 0 {
                continue;
            }
            compared += 1;
            assert!(
                w[1].energy <= w[0].energy * (1.0 + 1e-9),
                "{name}: F rose from {} to {} at iteration {}",
                w[0].energy,
                w[1].energy,
                w[1].iteration
            );
        }
        assert!(compared > 0, "{name}: every iteration dropped a generator");
    }
}

/// Mean `|e| / h` over the edges of `tets` that are (`on_surface`) or are
/// not edges of `triangles`, counted once each: an independent
/// recomputation of `sizing_conformity` for a constant size `h`.
fn mean_edge_over_h(
    points: &[DVec3],
    tets: &[[u32; 4]],
    triangles: &[[u32; 3]],
    h: f64,
    on_surface: bool,
) -> f64 {
    use std::collections::BTreeSet;
    let key = |a: u32, b: u32| (a.min(b), a.max(b));
    let surface: BTreeSet<_> = triangles
        .iter()
        .flat_map(|t| [key(t[0], t[1]), key(t[1], t[2]), key(t[0], t[2])])
        .collect();
    let edges: BTreeSet<_> = tets
        .iter()
        .flat_map(|t| (0..4).flat_map(move |a| (a + 1..4).map(move |b| key(t[a], t[b]))))
        .filter(|e| surface.contains(e) == on_surface)
        .collect();
    let sum: f64 = edges
        .iter()
        .map(|&(a, b)| (points[a as usize] - points[b as usize]).length())
        .sum();
    sum / edges.len() as f64 / h
}

#[test]
fn sizing_conformity_is_the_mean_edge_over_h_and_the_default_follows_h() {
    let (input, mut config) = fixture("torus.ron");
    let h = 0.2;
    config.sizing = Some(SizingSpec::Constant(h));
    config.until = Stage::Initial;
    let out = run(&input, &config, &mut |_| {}).expect("meshing torus");
    let stats = &out.initial.stats;
    let vm = to_volume_mesh(&out.initial.mesh, &out.face_refs);
    for (key, on_surface) in [("edge_h_volume", false), ("edge_h_surface", true)] {
        let got = stats.measure(key).unwrap_or_else(|| panic!("{key} missing"));
        let want = mean_edge_over_h(&vm.points, &vm.tets, &vm.triangles, h, on_surface);
        assert!(
            (got - want).abs() < 1e-12 * want,
            "{key}: {got} vs brute force {want}"
        );
    }
    // The default refinement follows H: volume edges neither much shorter
    // nor much longer than H (with filter 0.9 they are ~1.3 H).
    let volume = stats.measure("edge_h_volume").unwrap();
    assert!((0.85..1.2).contains(&volume), "volume edges {volume} H");
}

/// `gradation` lowers the size where it grows too fast: on a torus sized
/// by a ramp of slope 1.5 from one of its surface vertices, a bound of 0.3
/// gives a size never above the ramp, growing at most about 0.3 along the
/// mesh edges (except those at the ramp's point, where the field's own
/// minimum is finer than the gradation grid), and more elements; every
/// stage is still verified by `run`.
#[test]
fn gradation_limits_the_growth_of_the_size() {
    use cvdt_sizing::{Field, Primitive};
    let (input, mut config) = fixture("torus.ron");
    config.sizing = Some(SizingSpec::Analytic(Field::Ramp {
        from: Primitive::Point(input.points[0].to_array()),
        h_min: 0.06,
        slope: 1.5,
        h_max: 0.4,
        d_max: f64::INFINITY,
    }));
    config.until = Stage::Initial;
    let plain = run(&input, &config, &mut |_| {}).expect("meshing torus");
    config.gradation = Some(0.3);
    let graded = run(&input, &config, &mut |_| {}).expect("meshing torus, graded");
    let (n0, n1) = (plain.initial.stats.elements(), graded.initial.stats.elements());
    assert!(n1 > n0, "graded {n1} elements, plain {n0}");
    let mesh = &graded.initial.mesh;
    let h = |v: u32| graded.sizing.eval(mesh.point(cvdt_tetmesh::VertId(v)));
    let ramp = |v: u32| plain.sizing.eval(mesh.point(cvdt_tetmesh::VertId(v)));
    let mut worst: f64 = 0.0;
    for [a, b] in cvdt_sizing::mesh_edges(mesh) {
        assert!(h(a) <= ramp(a) && h(b) <= ramp(b));
        if a == 0 {
            continue;
        }
        let len = (mesh.point(cvdt_tetmesh::VertId(a)) - mesh.point(cvdt_tetmesh::VertId(b))).length();
        worst = worst.max((h(a) - h(b)).abs() / len);
    }
    assert!(
        worst <= 1.15 * 0.3,
        "size grows by {worst} per unit length along an edge"
    );
}
