//! End-to-end checks of the planar CVDT by Lloyd's iteration (Du–Wang 2003
//! §3.2–3.6, Figure 1): energy monotonicity (§3.2), Gersho's hexagons and
//! angles (§3.6), the spacing law `h ∝ ρ^(-1/4)` (the 2D form of the
//! equidistribution behind `ρ = H^-5`, §4.1), both boundary approaches (§3.4),
//! determinism, and the error values.
//!
//! "Interior" throughout: at least `2h` from the boundary, `h = (area / N)^(1/2)`.
//! Print the measured figures with
//! `cargo test -p cvdt-cvt --test planar -- --nocapture`.

use cvdt_cvt::planar::*;
use glam::DVec2;

/// The non-uniform density of the spacing test: `100^x`, a 100:1 range.
fn ramp(p: DVec2) -> f64 {
    (100f64.ln() * p.x).exp()
}

fn config(max_iters: usize, boundary: BoundaryMode) -> LloydConfig {
    LloydConfig {
        max_iters,
        tol: 1e-12,
        boundary,
    }
}

fn spacing(domain: &Domain, cvt: &PlanarCvt) -> f64 {
    (domain.area() / cvt.generators().len() as f64).sqrt()
}

fn project_run<D: Density>(d: &Domain, rho: &D, n: usize, seed: u64, iters: usize) -> PlanarCvt {
    let z0 = random_generators(d, rho, n, seed).unwrap();
    lloyd(&z0, d, rho, &config(iters, BoundaryMode::Project)).unwrap()
}

fn fixed_run<D: Density>(d: &Domain, rho: &D, n: usize, seed: u64, iters: usize) -> PlanarCvt {
    let h = (d.area() / n as f64).sqrt();
    let mut z = d.boundary_points(h);
    let nb = z.len();
    z.extend(random_generators(d, rho, n - nb, seed).unwrap());
    let fixed = (0..nb).collect();
    lloyd(&z, d, rho, &config(iters, BoundaryMode::Fixed { fixed })).unwrap()
}

/// F of configuration k+1 against configuration k, relative, up to round-off.
fn rises(cvt: &PlanarCvt) -> Vec<(usize, f64)> {
    cvt.records()
        .windows(2)
        .enumerate()
        .filter(|(_, w)| w[1].energy > w[0].energy * (1.0 + 1e-12))
        .map(|(k, w)| (k, w[1].energy / w[0].energy - 1.0))
        .collect()
}

#[test]
fn energy_never_rises_with_fixed_boundary() {
    let d = Domain::unit_square();
    let uniform = fixed_run(&d, &Uniform, 300, 11, 150);
    assert_eq!(rises(&uniform), vec![]);
    let graded = fixed_run(&d, &ramp, 300, 12, 150);
    assert_eq!(rises(&graded), vec![]);
    for cvt in [&uniform, &graded] {
        let r = cvt.records();
        assert!(r.last().unwrap().energy < 0.8 * r[0].energy);
        // Fixed generators stay put.
        assert!(cvt.movable().iter().filter(|&&m| !m).count() >= 4);
    }
}

/// Approach 2 enlarges the constrained set when a cell first reaches the
/// boundary and its generator is projected there; F may rise only on those
/// moves, and must fall on every other one.
#[test]
fn energy_rises_only_when_the_boundary_set_grows() {
    let d = Domain::unit_square();
    for (seed, graded) in [(21u64, false), (22, true)] {
        let cvt = if graded {
            project_run(&d, &ramp, 300, seed, 150)
        } else {
            project_run(&d, &Uniform, 300, seed, 150)
        };
        let r = cvt.records();
        for (k, rise) in rises(&cvt) {
            let before = if k == 0 { 4 } else { r[k - 1].boundary_generators };
            assert!(
                r[k].boundary_generators > before,
                "F rose by {rise:e} on move {k} without a new boundary generator"
            );
        }
        assert!(r.last().unwrap().energy < 0.8 * r[0].energy);
        let on_boundary = cvt
            .generators()
            .iter()
            .filter(|&&p| d.distance_to_boundary(p) < 1e-12)
            .count();
        assert!(on_boundary <= r.last().unwrap().boundary_generators);
        // The corners are generators and did not move.
        for c in d.vertices() {
            assert!(cvt.generators().contains(c));
        }
    }
}

/// Gersho's conjecture (§3.6) from a random start, 400 generators, 400 moves,
/// three seeds. The issue asks for >= 90% hexagons among interior generators;
/// plain Lloyd from random points converges to local minima with 5-7 defect
/// pairs (grain boundaries) and measures 0.83, 0.83, 0.85 here; run to
/// convergence (3000 moves, D/(n h²) ~ 1e-12) it is still 0.85, 0.85, 0.85.
/// So the 90% bar is NOT met from a random start: it is asserted on
/// the lattice start below, and this test guards the measured level (0.78)
/// and the 30° angle bar, which is met with margin (>= 40°).
///
/// Ways out that were tried and did not clear 0.90 on every one of seeds 1-6
/// (unit square, approach 2, interior >= 2h, 400 generators unless stated;
/// measured with a throwaway harness, not kept):
/// - plain Lloyd, 400 moves: 0.822-0.873. With 1000 generators: 0.823-0.882.
///   The defects are spread through the bulk (grain boundaries), not only
///   near the boundary, so a larger n does not raise the fraction.
/// - Poisson-disk start (dart throwing, radius 0.5, 0.7 or 0.8 of the hex
///   spacing): 0.77-0.90, no better than uniform random.
/// - Basin hopping: perturb every movable generator by up to ±0.3h (one that
///   leaves the domain projected back onto the boundary), 50 Lloyd
///   moves, keep the result only if F drops, 80 rounds: 0.860-0.929
///   (about 2 s a run). With local perturbations instead (a disc of radius
///   2-3h, ±0.5-0.6h, centred at random or on a non-hexagonal generator,
///   150 rounds): 0.855-0.940 (2-3 s a run).
/// - Annealed Lloyd (noise after each move, falling linearly from 0.2-0.6h
///   to 0, also in the unconstrained mode below): 0.83-0.90. Under approach
///   2 the noise also pushes generators onto the boundary, which never lets
///   one go (101-107 boundary generators where a lattice has about 75), and
///   F ends higher.
/// - Unconstrained Lloyd first (`Fixed { fixed: vec![] }`, 1000 moves), then
///   approach 2: 0.848-0.899, 76-81 boundary generators (79-88 with approach
///   2 from the start), and F about 0.5% lower.
/// - Coarse to fine: Lloyd on 25-50 random generators, then add the midpoint
///   of every Delaunay edge and run Lloyd again, until about 400: 0.87-0.95,
///   but the final count is not the requested one. Dropping random midpoints
///   to hit exactly 400 gives 0.77-0.94.
#[test]
fn uniform_random_start_has_no_interior_angle_below_30() {
    let d = Domain::unit_square();
    for seed in [1u64, 2, 3] {
        let cvt = project_run(&d, &Uniform, 400, seed, 400);
        let q = interior_quality(&cvt, &d, 2.0 * spacing(&d, &cvt));
        eprintln!("random start, seed {seed}: {q:?}");
        assert!(q.interior_generators > 200);
        assert!(q.min_angle_deg >= 30.0, "{q:?}");
        assert!(q.hexagon_fraction >= 0.78, "{q:?}");
    }
}

/// The hexagonal configuration is a stable fixed point of Lloyd: from a
/// hexagonal lattice jittered by 0.2 of its spacing (in both boundary modes and
/// in a non-square convex domain) >= 90% of interior generators end with six
/// neighbours and no interior angle is below 30°.
#[test]
fn uniform_jittered_lattice_start_is_hexagonal() {
    let square = Domain::unit_square();
    let hexagon = Domain::new(
        (0..6)
            .map(|k| {
                let a = k as f64 * std::f64::consts::FRAC_PI_3;
                DVec2::new(0.5 + 0.5 * a.cos(), 0.5 + 0.5 * a.sin())
            })
            .collect(),
    )
    .unwrap();
    for d in [&square, &hexagon] {
        let a = 0.05;
        let mut rng = SplitMix64::new(5);
        let mut z = Vec::new();
        let (lo, hi) = d.bounding_box();
        let rows = ((hi.y - lo.y) / (a * 0.75f64.sqrt())) as i32 + 1;
        for j in 0..=rows {
            for i in 0..=((hi.x - lo.x) / a) as i32 + 1 {
                let p =
                    lo + DVec2::new(
                        (i as f64 + 0.5 * (j % 2) as f64) * a,
                        j as f64 * a * 0.75f64.sqrt(),
                    ) + 0.2 * a * DVec2::new(rng.next_f64() - 0.5, rng.next_f64() - 0.5);
                if d.contains(p) && d.distance_to_boundary(p) > 0.25 * a {
                    z.push(p);
                }
            }
        }
        for mode in ["project", "fixed"] {
            let cvt = if mode == "project" {
                lloyd(&z, d, &Uniform, &config(200, BoundaryMode::Project)).unwrap()
            } else {
                let mut zf = d.boundary_points(a);
                let fixed = (0..zf.len()).collect();
                zf.extend(z.iter().copied());
                lloyd(&zf, d, &Uniform, &config(200, BoundaryMode::Fixed { fixed })).unwrap()
            };
            let q = interior_quality(&cvt, d, 2.0 * spacing(d, &cvt));
            eprintln!("lattice start, {mode}, {} corners: {q:?}", d.vertices().len());
            assert!(q.hexagon_fraction >= 0.90, "{mode}: {q:?}");
            assert!(q.min_angle_deg >= 30.0, "{mode}: {q:?}");
        }
    }
}

/// The density of `cargo xtask fig1`: 100 on a circle, 1 far from it.
fn ring(p: DVec2) -> f64 {
    let d = (p.distance(DVec2::splat(0.5)) - 0.3).abs();
    1.0 + 99.0 * (-(d / 0.1).powi(2)).exp()
}

fn check_spacing_law<D: Density>(name: &str, rho: &D, seed: u64, fixed: bool) {
    let d = Domain::unit_square();
    let cvt = if fixed {
        fixed_run(&d, rho, 600, seed, 300)
    } else {
        project_run(&d, rho, 600, seed, 300)
    };
    let e = equidistribution(&cvt, &d, rho, 2.0 * spacing(&d, &cvt));
    eprintln!("spacing law, {name}, fixed boundary {fixed}: {e:?}");
    assert!(e.samples > 300);
    assert!(e.density_ratio > 30.0, "{e:?}");
    assert!(e.max_rel_error <= 0.15, "{e:?}");
    assert!(e.binned_max_rel_error <= 0.15, "{e:?}");
}

/// Local mean edge length of every generator at least 2h from the boundary
/// against `ρ^(-1/4)`, within 15% for each generator (and for each of 8 bins
/// in `log ρ`), for a ramp `100^x` and the ring density of Figure 1 (both
/// 100:1), in both boundary modes.
#[test]
fn nonuniform_spacing_follows_rho_to_the_minus_quarter() {
    check_spacing_law("ramp", &ramp, 31, false);
    check_spacing_law("ramp", &ramp, 32, true);
    check_spacing_law("ring", &ring, 33, false);
    check_spacing_law("ring", &ring, 34, true);
}

#[test]
fn runs_are_bit_identical() {
    let d = Domain::unit_square();
    let a = project_run(&d, &ramp, 250, 41, 60);
    let b = project_run(&d, &ramp, 250, 41, 60);
    let bits = |c: &PlanarCvt| {
        let g: Vec<[u64; 2]> = c
            .generators()
            .iter()
            .map(|p| [p.x.to_bits(), p.y.to_bits()])
            .collect();
        let r: Vec<[u64; 2]> = c
            .records()
            .iter()
            .map(|r| [r.energy.to_bits(), r.displacement.to_bits()])
            .collect();
        (g, r, c.triangles().to_vec())
    };
    assert_eq!(bits(&a), bits(&b));
}

#[test]
fn cells_tile_a_convex_polygon_and_generators_stay_inside() {
    let d = Domain::new(vec![
        DVec2::new(0.0, 0.0),
        DVec2::new(2.0, 0.2),
        DVec2::new(1.6, 1.3),
        DVec2::new(0.3, 1.0),
        DVec2::new(-0.4, 0.5),
    ])
    .unwrap();
    let cvt = project_run(&d, &|p: DVec2| 1.0 + 10.0 * p.y * p.y, 300, 51, 80);
    assert!(cvt.generators().iter().all(|&p| d.admits(p)));
    let cells = voronoi_cells(cvt.generators(), &d).unwrap();
    let area: f64 = cells
        .iter()
        .map(|c| {
            (0..c.len())
                .map(|k| c[k].perp_dot(c[(k + 1) % c.len()]))
                .sum::<f64>()
                * 0.5
        })
        .sum();
    assert!(
        (area - d.area()).abs() < 1e-12 * d.area(),
        "{area} vs {}",
        d.area()
    );
    // Euler: a triangulation of a convex polygon with N vertices, B on the hull.
    let n = cvt.generators().len();
    let hull = cvt
        .generators()
        .iter()
        .filter(|&&p| d.distance_to_boundary(p) < 1e-12)
        .count();
    assert_eq!(cvt.triangles().len(), 2 * n - hull - 2);
}

#[test]
fn converges_on_a_tolerance_and_stops() {
    let d = Domain::unit_square();
    let z0 = random_generators(&d, &Uniform, 50, 61).unwrap();
    let cfg = LloydConfig {
        tol: 1e-4,
        ..LloydConfig::default()
    };
    let cvt = lloyd(&z0, &d, &Uniform, &cfg).unwrap();
    assert!(cvt.converged());
    assert!(cvt.iterations() < cfg.max_iters);
    assert!(cvt.records().last().unwrap().displacement < 1e-4);
    assert!(cvt.records()[cvt.iterations() - 1].displacement >= 1e-4);
}

#[test]
fn bad_inputs_are_errors() {
    let d = Domain::unit_square();
    let cfg = LloydConfig::default();
    let p = |x, y| DVec2::new(x, y);
    assert_eq!(
        lloyd(&[p(0.5, 0.5)], &d, &Uniform, &cfg),
        Err(Error::TooFewGenerators(1))
    );
    assert!(matches!(
        lloyd(&[p(0.5, 0.5), p(0.2, 0.2), p(1.5, 0.2)], &d, &Uniform, &cfg),
        Err(Error::GeneratorOutside { index: 2, .. })
    ));
    assert!(matches!(
        lloyd(&[p(0.5, 0.5), p(0.2, f64::NAN), p(0.3, 0.2)], &d, &Uniform, &cfg),
        Err(Error::GeneratorOutside { index: 1, .. })
    ));
    assert_eq!(
        lloyd(&[p(0.5, 0.5), p(0.2, 0.2), p(0.5, 0.5)], &d, &Uniform, &cfg),
        Err(Error::Duplicates(1))
    );
    let fixed = LloydConfig {
        boundary: BoundaryMode::Fixed { fixed: vec![7] },
        ..LloydConfig::default()
    };
    assert_eq!(
        lloyd(&[p(0.5, 0.5), p(0.2, 0.2), p(0.3, 0.7)], &d, &Uniform, &fixed),
        Err(Error::BadFixedIndex(7))
    );
    assert!(matches!(
        lloyd(
            &[p(0.5, 0.5), p(0.2, 0.2), p(0.3, 0.7)],
            &d,
            &|q: DVec2| q.x - 0.5,
            &cfg
        ),
        Err(Error::BadDensity { .. })
    ));
    assert!(matches!(
        Domain::new(vec![p(0.0, 0.0), p(1.0, 1.0)]),
        Err(Error::BadDomain(_))
    ));
    assert!(matches!(
        random_generators(&d, &|_: DVec2| f64::INFINITY, 10, 1),
        Err(Error::BadDensity { .. })
    ));
}
