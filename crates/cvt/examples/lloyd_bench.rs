//! Timing of the constrained Lloyd iteration (Du–Wang 2003 §4) on a unit
//! cube probe: the cube's boundary tetrahedralization (surface grid `n × n`
//! per face, all fixed) plus `interior` random points, as the
//! `perf_probe_27k_tets` test builds it (n = 8, 4000 points: about 28k
//! tetrahedra). Prints, per iteration, the milliseconds spent on the cells
//! (`centroids`) and on the rebuild, then their means.
//!
//! ```text
//! RAYON_NUM_THREADS=1 cargo run --release -p cvdt-cvt --example lloyd_bench -- \
//!     [iters=5] [sizing=const|spheres] [restrict=clip|paper] [n=8] [interior=4000] \
//!     [energy=partial|full]
//! ```
//!
//! `partial` (the pipeline's default) integrates only the free vertices'
//! cells; `full` also the surface vertices' (the whole energy F).
//!
//! `spheres` is the sizing of `fixtures/paper3_inclusions.ron` (a ramp from
//! nine spheres); `const` is `H = 0.063`.

use cvdt_cvt::{lloyd, LloydConfig, Restriction};
use cvdt_delaunay3d::{Delaunay, Inserted};
use cvdt_sizing::{Field, Primitive, SizingField};
use cvdt_test_support::{box_mesh, random_points};
use cvdt_tetmesh::{TetId, TetMesh, VertId, VertKind, EXTERIOR};
use glam::DVec3;

/// The Delaunay mesh of `points`, finite tetrahedra region 1, hull faces
/// constrained, every vertex fixed.
fn closed_mesh(points: &[DVec3]) -> TetMesh {
    let (mut mesh, _) = Delaunay::from_points(points).expect("box points");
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
        mesh.set_vert_kind(VertId(v as u32), VertKind::Fixed);
    }
    mesh
}

fn spheres() -> SizingField {
    let mut parts = vec![Primitive::Sphere {
        centre: [0.5; 3],
        radius: 0.08,
    }];
    for x in [0.25, 0.75] {
        for y in [0.25, 0.75] {
            for z in [0.25, 0.75] {
                parts.push(Primitive::Sphere {
                    centre: [x, y, z],
                    radius: 0.08,
                });
            }
        }
    }
    SizingField::from(Field::Ramp {
        from: Primitive::Union(parts),
        h_min: 0.02,
        slope: 0.9,
        h_max: 0.1,
        d_max: f64::INFINITY,
    })
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, d: &str| args.get(i).cloned().unwrap_or_else(|| d.to_string());
    let iters: usize = arg(0, "5").parse().expect("iters");
    let sizing = match arg(1, "const").as_str() {
        "spheres" => spheres(),
        _ => SizingField::Constant(0.063),
    };
    let restrict = match arg(2, "clip").as_str() {
        "paper" => Restriction::PaperRule,
        _ => Restriction::Clip,
    };
    let n: usize = arg(3, "8").parse().expect("n");
    let interior: usize = arg(4, "4000").parse().expect("interior");
    let full_energy = arg(5, "partial") == "full";
    let (points, _) = box_mesh(DVec3::ZERO, DVec3::ONE, n);
    let boundary = closed_mesh(&points);
    let mut d = Delaunay::from_mesh(boundary.clone());
    for p in random_points(interior, 21, DVec3::splat(0.02), DVec3::splat(0.98)) {
        let r = d.insert(p, VertKind::Interior, TetId::NONE);
        assert!(matches!(r, Ok(Inserted::New(_))));
    }
    let initial = d.into_mesh();
    let cfg = LloydConfig {
        max_iters: iters,
        tol: 0.0,
        restrict,
        full_energy,
        ..LloydConfig::default()
    };
    let (mut sc, mut sr) = (0.0, 0.0);
    let out = lloyd(&boundary, &initial, &sizing, &cfg, &mut |r, _| {
        println!(
            "it {} tets {} centroids {:.2} ms rebuild {:.2} ms total {:.2} ms F {:.9e}",
            r.iteration,
            r.tets,
            r.centroid_seconds * 1e3,
            r.rebuild_seconds * 1e3,
            (r.centroid_seconds + r.rebuild_seconds) * 1e3,
            r.energy
        );
        sc += r.centroid_seconds;
        sr += r.rebuild_seconds;
    })
    .expect("lloyd");
    let k = out.iterations.max(1) as f64;
    println!(
        "mean over {} iterations: centroids {:.2} ms rebuild {:.2} ms total {:.2} ms",
        out.iterations,
        sc / k * 1e3,
        sr / k * 1e3,
        (sc + sr) / k * 1e3
    );
}
