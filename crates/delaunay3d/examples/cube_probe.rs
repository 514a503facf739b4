//! Probe: Delaunay of uniform random points in the unit cube (the points of
//! `cargo xtask bench delaunay`'s cube 1e5 case for seed 1), timing plus a
//! hash of the tetrahedron and adjacency arrays in slot order, to check that
//! an optimisation leaves the output bit-identical:
//! `cargo run --release -p cvdt-delaunay3d --example cube_probe -- 100000 1 [reps]`.
//! With a fourth argument `inc`, the second half of the points is inserted
//! one by one through `Delaunay::insert` into the mesh of the first half,
//! with regions set and a few faces constrained (the non-bulk path); with
//! `sort`, only the BRIO order is timed and hashed; `lattice` (n^3 grid
//! points) and `sphere` (n points on the unit sphere) replace the cube.
use cvdt_delaunay3d::Delaunay;
use cvdt_tetmesh::{TetId, VertKind};
use glam::DVec3;

fn fnv(h: u64, x: u32) -> u64 {
    (h ^ u64::from(x)).wrapping_mul(0x100_0000_01b3)
}

fn main() {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(100_000);
    let seed: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(1);
    let reps: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(1);
    // The bench's xorshift generator.
    let mut s = seed;
    let mut r = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let mode = args.next();
    let pts: Vec<DVec3> = match mode.as_deref() {
        // Degenerate inputs: an m^3 lattice (n = m), points on a sphere.
        Some("lattice") => (0..n * n * n)
            .map(|i| DVec3::new((i / (n * n)) as f64, (i / n % n) as f64, (i % n) as f64))
            .collect(),
        Some("sphere") => (0..n)
            .map(|_| loop {
                let p = DVec3::new(r(), r(), r()) * 2.0 - 1.0;
                let l = p.length();
                if l > 0.1 && l <= 1.0 {
                    break p / l;
                }
            })
            .collect(),
        _ => (0..n).map(|_| DVec3::new(r(), r(), r())).collect(),
    };
    if mode.as_deref() == Some("sort") {
        let mut best = f64::INFINITY;
        let mut h = 0xcbf2_9ce4_8422_2325u64;
        for _ in 0..reps {
            let t = std::time::Instant::now();
            let order = cvdt_delaunay3d::sort::brio_order(&pts, 0xC0FFEE);
            best = best.min(t.elapsed().as_secs_f64());
            h = order.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &i| fnv(h, i));
        }
        println!("brio_order of {n} points: best {best:.3} s, hash {h:016x}");
        return;
    }
    if mode.as_deref() == Some("inc") {
        let (mut mesh, _) = Delaunay::from_points(&pts[..n / 2]).expect("tetrahedralization");
        let tets: Vec<TetId> = mesh.live_tets().collect();
        for (k, &t) in tets.iter().enumerate() {
            if !mesh.is_hull(t) {
                mesh.set_region(t, 1 + (k % 3) as u32);
                if k % 97 == 0 && !mesh.is_hull(mesh.adj(t, 0).tet()) {
                    mesh.set_constrained(t, 0, true);
                }
            }
        }
        let mut d = Delaunay::from_mesh(mesh);
        let t = std::time::Instant::now();
        let mut blocked = 0;
        for &p in &pts[n / 2..] {
            if d.insert(p, VertKind::Interior, TetId::NONE).is_err() {
                blocked += 1;
            }
        }
        let secs = t.elapsed().as_secs_f64();
        let mesh = d.into_mesh();
        let mut h = 0xcbf2_9ce4_8422_2325u64;
        for (k, r) in mesh.tet_records().iter().enumerate() {
            let t = TetId(k as u32);
            for i in 0..4 {
                h = fnv(fnv(h, r.verts[i].0), r.adj[i].0);
            }
            if mesh.is_live(t) {
                h = fnv(fnv(h, mesh.region(t)), u32::from(mesh.constraint_bits(t)));
            }
        }
        for v in 0..mesh.num_points() as u32 {
            h = fnv(h, mesh.vert_tet(cvdt_tetmesh::VertId(v)).0);
        }
        println!(
            "incremental {} points: {secs:.3} s, {blocked} blocked, hash {h:016x}",
            n - n / 2
        );
        return;
    }
    let mut best = f64::INFINITY;
    let mut hash = 0;
    for _ in 0..reps {
        let t = std::time::Instant::now();
        let (mesh, _) = Delaunay::from_points(&pts).expect("tetrahedralization");
        best = best.min(t.elapsed().as_secs_f64());
        let mut h = 0xcbf2_9ce4_8422_2325u64;
        for r in mesh.tet_records() {
            for k in 0..4 {
                h = fnv(fnv(h, r.verts[k].0), r.adj[k].0);
            }
        }
        hash = h;
    }
    println!(
        "{} points: best {best:.3} s ({:.3} M pts/s), hash {hash:016x}",
        pts.len(),
        pts.len() as f64 / best / 1e6
    );
}
