//! Seeded pseudo-random numbers without dependencies: SplitMix64 (Steele,
//! Lea, Flood 2014, as in `java.util.SplittableRandom`), and uniform random
//! points in a box.

use glam::DVec3;

/// The SplitMix64 generator: 64 bits of state, full period, fixed seeds.
#[derive(Clone, Debug)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        SplitMix64 { state: seed }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)` with 53 random bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

/// `n` points uniform in the box `[lo, hi]`, reproducible from `seed`.
pub fn random_points(n: usize, seed: u64, lo: DVec3, hi: DVec3) -> Vec<DVec3> {
    let mut rng = SplitMix64::new(seed);
    (0..n)
        .map(|_| {
            DVec3::new(
                rng.range(lo.x, hi.x),
                rng.range(lo.y, hi.y),
                rng.range(lo.z, hi.z),
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_reference_values() {
        // First outputs for seed 0 (reference implementation).
        let mut r = SplitMix64::new(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
    }

    #[test]
    fn points_are_in_the_box_and_reproducible() {
        let (lo, hi) = (DVec3::splat(-1.0), DVec3::new(1.0, 2.0, 3.0));
        let a = random_points(1000, 7, lo, hi);
        assert_eq!(a, random_points(1000, 7, lo, hi));
        assert_ne!(a, random_points(1000, 8, lo, hi));
        assert!(a.iter().all(|p| p.cmpge(lo).all() && p.cmplt(hi).all()));
    }
}
