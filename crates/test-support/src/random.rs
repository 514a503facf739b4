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

/// The Hamilton product of two integer quaternions `a + bi + cj + dk`.
fn qmul(p: [i64; 4], q: [i64; 4]) -> [i64; 4] {
    [
        p[0] * q[0] - p[1] * q[1] - p[2] * q[2] - p[3] * q[3],
        p[0] * q[1] + p[1] * q[0] + p[2] * q[3] - p[3] * q[2],
        p[0] * q[2] - p[1] * q[3] + p[2] * q[0] + p[3] * q[1],
        p[0] * q[3] + p[1] * q[2] - p[2] * q[1] + p[3] * q[0],
    ]
}

/// Integer points exactly on one sphere about the origin, with generic
/// coordinates of up to `2 bits + 9` bits (`bits` at most 21, so that they
/// stay below 2^52): `q i q̄` (the vector `(a² + b² − c² − d², 2(ad + bc),
/// 2(bd − ac))`, whose norm is `|q|²`) for `q = α β`, `α` random with
/// entries of magnitude at most `2^bits` and `β` every integer quaternion
/// of norm 65. That is the 150 or so integer points of the sphere of
/// radius 65, turned by `α` and scaled by `|α|²`, on the sphere of radius
/// `65 |α|²`: exactly cospherical sets whose in-sphere determinants, in
/// floating point, are rounded (for `bits` above a few), for tests of
/// filters that must never certify a sign there. Sorted, distinct.
pub fn cospherical_integer_points(rng: &mut SplitMix64, bits: u32) -> Vec<[i64; 3]> {
    assert!(bits <= 21, "coordinates must stay below 2^52");
    let b = 1u64 << bits;
    let alpha: [i64; 4] = std::array::from_fn(|_| (rng.next_u64() % (2 * b + 1)) as i64 - b as i64);
    let mut pts = Vec::new();
    for a in -8i64..=8 {
        for bb in -8i64..=8 {
            for c in -8i64..=8 {
                for d in -8i64..=8 {
                    if a * a + bb * bb + c * c + d * d != 65 {
                        continue;
                    }
                    let [a, b, c, d] = qmul(alpha, [a, bb, c, d]);
                    pts.push([
                        a * a + b * b - c * c - d * d,
                        2 * (a * d + b * c),
                        2 * (b * d - a * c),
                    ]);
                }
            }
        }
    }
    pts.sort_unstable();
    pts.dedup();
    pts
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
    fn cospherical_points_are_on_one_sphere() {
        let mut r = SplitMix64::new(1);
        for bits in [0, 4, 12, 21] {
            let pts = cospherical_integer_points(&mut r, bits);
            assert!(pts.len() > 100 || bits == 0, "{}", pts.len());
            let norm = |p: &[i64; 3]| p.iter().map(|&x| i128::from(x) * i128::from(x)).sum::<i128>();
            assert!(pts.iter().all(|p| norm(p) == norm(&pts[0])));
            assert!(pts.iter().all(|p| p.iter().all(|x| x.abs() < 1 << 52)));
        }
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
