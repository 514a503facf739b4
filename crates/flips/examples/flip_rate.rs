//! Throughput of the Du–Wang 2003 §5 flips (Joe 1995;
//! Freitag–Ollivier-Gooch 1997) on a random Delaunay mesh: random legal
//! flips per second, and `optimise` / `local_baseline` wall time.
//!
//! `cargo run --release -p cvdt-flips --example flip_rate [points]`

use cvdt_delaunay3d::Delaunay;
use cvdt_flips::{flip23, flip32, flip44, local_baseline, optimise, FlipConfig, LocalConfig, TET_EDGES};
use cvdt_test_support::{random_points, SplitMix64};
use cvdt_tetmesh::{TetFace, TetId, TetMesh};
use glam::DVec3;
use std::time::Instant;

fn mesh(n: usize) -> TetMesh {
    let (mut m, _) = Delaunay::from_points(&random_points(n, 1, DVec3::ZERO, DVec3::ONE)).expect("delaunay");
    let finite: Vec<TetId> = m.finite_tets().collect();
    for t in finite {
        m.set_region(t, 1);
    }
    m
}

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(50_000);
    let base = mesh(n);
    println!("{n} points, {} finite tets", base.finite_tets().count());

    let mut m = base.clone();
    let mut rng = SplitMix64::new(2);
    let (mut tried, mut done) = (0usize, [0usize; 3]);
    let start = Instant::now();
    while done.iter().sum::<usize>() < 200_000 {
        tried += 1;
        let t = TetId((rng.next_u64() % m.num_tet_slots() as u64) as u32);
        if !m.is_live(t) {
            continue;
        }
        let kind = (rng.next_u64() % 3) as usize;
        let [i, j] = TET_EDGES[(rng.next_u64() % 6) as usize];
        let v = m.tet(t);
        let ok = match kind {
            0 => flip23(&mut m, TetFace::new(t, i)).is_ok(),
            1 => flip32(&mut m, t, v[i], v[j]).is_ok(),
            _ => flip44(&mut m, t, v[i], v[j], 0).is_ok(),
        };
        if ok {
            done[kind] += 1;
        }
    }
    let s = start.elapsed().as_secs_f64();
    let total: usize = done.iter().sum();
    println!(
        "random legal flips: {total} ({:?} 2-3/3-2/4-4) of {tried} attempts in {s:.3} s: {:.2} M flips/s, {:.2} M attempts/s",
        done,
        total as f64 / s / 1e6,
        tried as f64 / s / 1e6
    );

    let mut m = base.clone();
    let start = Instant::now();
    let r = optimise(&mut m, &FlipConfig::default());
    let s = start.elapsed().as_secs_f64();
    println!(
        "optimise: {r:?} in {s:.3} s ({:.0} flips/s)",
        r.flips() as f64 / s
    );

    let mut m = base.clone();
    let start = Instant::now();
    let r = local_baseline(&mut m, &LocalConfig::default());
    println!("local_baseline: {r:?} in {:.3} s", start.elapsed().as_secs_f64());
}
