//! Time per call of `orient3d`, `insphere` and `insphere_sos` on random
//! (non-degenerate) inputs, on points rounded onto a small sphere (nearly
//! cospherical: past every floating-point filter), and on exactly
//! degenerate ones (lattice points, integer points of a sphere), where the
//! exact stage runs and the perturbation is taken. `robust_insphere` is
//! the `robust` crate's adaptive predicate on the same inputs, the
//! baseline of this crate's exact integer stage.
//!
//! Run with `cargo bench -p cvdt-predicates --bench predicates`. Each
//! benchmark evaluates a batch of `BATCH` calls; criterion's per-iteration
//! time divided by `BATCH` is the time per call.

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use cvdt_predicates::{insphere, insphere_sos, orient3d, orient3d_sos, Indexed, P3};
use std::time::Duration;

const BATCH: usize = 1024;

/// A small fixed-seed generator (SplitMix64), so the bench needs no `rand`.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

fn random_points(n: usize, rng: &mut Rng) -> Vec<P3> {
    (0..n).map(|_| [rng.unit(), rng.unit(), rng.unit()]).collect()
}

/// Tuples of five points: (a, b, c, d) positively oriented, plus e.
fn tuples(points: &[P3], rng: &mut Rng, n: usize) -> Vec<[usize; 5]> {
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let mut t = [0usize; 5];
        for x in &mut t {
            *x = rng.below(points.len());
        }
        let distinct = (0..5).all(|i| (i + 1..5).all(|j| t[i] != t[j]));
        if !distinct {
            continue;
        }
        match orient3d(&points[t[0]], &points[t[1]], &points[t[2]], &points[t[3]]) {
            cvdt_predicates::Sign::Zero => continue,
            cvdt_predicates::Sign::Negative => t.swap(0, 1),
            cvdt_predicates::Sign::Positive => {}
        }
        out.push(t);
    }
    out
}

fn lattice(n: i32) -> Vec<P3> {
    let mut out = Vec::new();
    for x in 0..n {
        for y in 0..n {
            for z in 0..n {
                out.push([x as f64, y as f64, z as f64]);
            }
        }
    }
    out
}

fn sphere25() -> Vec<P3> {
    let mut out = Vec::new();
    for x in -5i32..=5 {
        for y in -5i32..=5 {
            for z in -5i32..=5 {
                if x * x + y * y + z * z == 25 {
                    out.push([x as f64, y as f64, z as f64]);
                }
            }
        }
    }
    out
}

/// Points rounded onto the sphere of radius 0.08 about (0.5, 0.5, 0.5),
/// like the vertices of one of the paper's inclusions.
fn small_sphere(n: usize, rng: &mut Rng) -> Vec<P3> {
    (0..n)
        .map(|_| {
            let (u, v) = (2.0 * rng.unit() - 1.0, std::f64::consts::TAU * rng.unit());
            let w = (1.0 - u * u).sqrt();
            [0.5 + 0.08 * w * v.cos(), 0.5 + 0.08 * w * v.sin(), 0.5 + 0.08 * u]
        })
        .collect()
}

fn bench_set(c: &mut Criterion, name: &str, points: &[P3], tuples: &[[usize; 5]]) {
    let mut g = c.benchmark_group(name);
    g.throughput(Throughput::Elements(BATCH as u64));
    g.sample_size(20);
    g.warm_up_time(Duration::from_millis(200));
    g.measurement_time(Duration::from_millis(600));
    let p = |i: usize| &points[i];
    g.bench_function("orient3d", |b| {
        b.iter(|| {
            let mut acc = 0i32;
            for t in tuples {
                acc += orient3d(p(t[0]), p(t[1]), p(t[2]), p(t[4])).as_i32();
            }
            black_box(acc)
        })
    });
    g.bench_function("orient3d_sos", |b| {
        b.iter(|| {
            let mut acc = 0i32;
            for t in tuples {
                let ix = |k: usize| Indexed::new(p(t[k]), t[k] as u64);
                acc += orient3d_sos(ix(0), ix(1), ix(2), ix(4)).as_i32();
            }
            black_box(acc)
        })
    });
    g.bench_function("insphere", |b| {
        b.iter(|| {
            let mut acc = 0i32;
            for t in tuples {
                acc += insphere(p(t[0]), p(t[1]), p(t[2]), p(t[3]), p(t[4])).as_i32();
            }
            black_box(acc)
        })
    });
    g.bench_function("robust_insphere", |b| {
        let c = |q: &P3| robust::Coord3D {
            x: q[0],
            y: q[1],
            z: q[2],
        };
        b.iter(|| {
            let mut acc = 0.0;
            for t in tuples {
                acc += robust::insphere(c(p(t[0])), c(p(t[1])), c(p(t[2])), c(p(t[3])), c(p(t[4]))).signum();
            }
            black_box(acc)
        })
    });
    g.bench_function("insphere_sos", |b| {
        b.iter(|| {
            let mut acc = 0i32;
            for t in tuples {
                let ix = |k: usize| Indexed::new(p(t[k]), t[k] as u64);
                acc += insphere_sos(ix(0), ix(1), ix(2), ix(3), ix(4)).as_i32();
            }
            black_box(acc)
        })
    });
    g.finish();
}

fn predicates(c: &mut Criterion) {
    let mut rng = Rng(0x5eed);
    let random = random_points(4096, &mut rng);
    let t = tuples(&random, &mut rng, BATCH);
    bench_set(c, "random", &random, &t);

    let near = small_sphere(4096, &mut rng);
    let t = tuples(&near, &mut rng, BATCH);
    bench_set(c, "near_cospherical", &near, &t);

    let lat = lattice(4);
    let t = tuples(&lat, &mut rng, BATCH);
    bench_set(c, "lattice", &lat, &t);

    let sph = sphere25();
    let t = tuples(&sph, &mut rng, BATCH);
    bench_set(c, "cospherical", &sph, &t);
}

criterion_group!(benches, predicates);
criterion_main!(benches);
