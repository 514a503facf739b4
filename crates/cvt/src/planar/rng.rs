//! Deterministic initial generators: the kernel's SplitMix64 generator and
//! rejection sampling of points in a convex domain with point density
//! proportional to `ρ^(1/2)`, the asymptotic CVT point density in the plane
//! (spacing `h ∝ ρ^(-1/4)`, Du–Wang 2003 §3.6 and §4.1 in 2D), so Lloyd starts
//! near the right distribution. Same seed, same points, on every platform.

use glam::DVec2;

use super::{Density, Domain, Error};

/// The kernel's SplitMix64 (one generator for the whole project).
pub use cvdt_delaunay3d::sort::SplitMix64;

/// `n` points strictly inside `domain`, distributed with density proportional
/// to `ρ^(1/2)`, from the fixed `seed`.
///
/// The rejection bound is the largest `ρ^(1/2)` on a 64 × 64 grid over the
/// bounding box, so a density with a sharper peak than the grid resolves is
/// sampled slightly flattened there; Lloyd corrects it. Errors if the density
/// is not finite and positive on the grid points inside the domain.
pub fn random_generators<D: Density + ?Sized>(
    domain: &Domain,
    density: &D,
    n: usize,
    seed: u64,
) -> Result<Vec<DVec2>, Error> {
    let (lo, hi) = domain.bounding_box();
    let size = hi - lo;
    let mut bound = 0.0f64;
    for i in 0..=64 {
        for j in 0..=64 {
            let p = lo + size * DVec2::new(i as f64 / 64.0, j as f64 / 64.0);
            if domain.contains(p) {
                let r = density.rho(p);
                if !(r.is_finite() && r > 0.0) {
                    return Err(Error::BadDensity { x: p.x, y: p.y });
                }
                bound = bound.max(r.sqrt());
            }
        }
    }
    let mut rng = SplitMix64::new(seed);
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let p = lo + size * DVec2::new(rng.next_f64(), rng.next_f64());
        let u = rng.next_f64();
        if !domain.contains(p) || domain.distance_to_boundary(p) <= 0.0 {
            continue;
        }
        let r = density.rho(p);
        if !(r.is_finite() && r > 0.0) {
            return Err(Error::BadDensity { x: p.x, y: p.y });
        }
        if u * bound < r.sqrt() {
            out.push(p);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_are_inside_and_repeatable() {
        let d = Domain::unit_square();
        let a = random_generators(&d, &|_: DVec2| 1.0, 100, 7).unwrap();
        let b = random_generators(&d, &|_: DVec2| 1.0, 100, 7).unwrap();
        assert_eq!(a, b);
        assert!(a.iter().all(|&p| d.contains(p)));
    }
}
