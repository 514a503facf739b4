//! Probe: Delaunay of random points on the unit sphere (timing only):
//! `cargo run --release -p cvdt-delaunay3d --example sphere_probe -- 100000`.
use cvdt_delaunay3d::Delaunay;
use glam::DVec3;
fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(100_000);
    let mut s = 12345u64;
    let mut r = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let pts: Vec<DVec3> = (0..n)
        .map(|_| loop {
            let p = DVec3::new(r(), r(), r()) * 2.0 - 1.0;
            let l = p.length();
            if l > 0.1 && l <= 1.0 {
                break p / l;
            }
        })
        .collect();
    let t = std::time::Instant::now();
    let (mesh, _) = Delaunay::from_points(&pts).expect("tetrahedralization");
    println!(
        "{n} points on a sphere: {:.3} s, {} tets",
        t.elapsed().as_secs_f64(),
        mesh.num_live_tets()
    );
}
