//! Insertion order: Biased Randomized Insertion Order (Amenta–Choi–Rote
//! 2003) with every round sorted along a 3D Hilbert curve, the order used by
//! CGAL's `spatial_sort`, Geogram and Gmsh HXT. Points close in the order are
//! close in space, so the walk from the previous insertion is short, while
//! the randomised rounds keep the expected cost of Bowyer–Watson optimal.

use glam::DVec3;

/// Bits per axis of the Hilbert key (3 × 21 = 63 bits).
const BITS: u32 = 21;

/// Hilbert index of a point quantised to `BITS` bits per axis: the index of
/// Skilling's transpose algorithm ("Programming the Hilbert curve", 2004;
/// [`tests`] keeps the textbook loop as the reference), computed level by
/// level through a finite-state table.
///
/// Skilling's "inverse undo" pass, at bit level `b` from the top, inverts
/// or exchanges the bits below `b` of the three coordinates depending on
/// their (already transformed) bits at `b`; so the bits below `b` have been
/// mapped by a signed permutation of the axes, one of 48, which is the
/// state ([`HILBERT_STEP`]). Per level: the three input bits and the state
/// give the three transformed bits and the next state. The Gray encoding
/// and its correction are then done on the interleaved key with shifts and
/// masks. No data-dependent branch; about a third of the instructions of
/// the bit loop.
fn hilbert_key(q: [u32; 3]) -> u64 {
    // Input bits interleaved: bit b of x0, x1, x2 at 3b + 2, 3b + 1, 3b.
    let w = (spread3(q[0]) << 2) | (spread3(q[1]) << 1) | spread3(q[2]);
    // The top level alone, then two levels per step ([`HILBERT_STEP2`]):
    // BITS is odd.
    const _: () = assert!(BITS % 2 == 1);
    let top = 3 * (BITS - 1);
    let e = HILBERT_STEP[((w >> top) & 7) as usize];
    let mut y = u64::from(e & 7) << top;
    let mut state = usize::from(e >> 3);
    for k in (0..BITS / 2).rev() {
        let sh = 6 * k;
        let e = HILBERT_STEP2[state * 64 + ((w >> sh) & 63) as usize];
        y |= u64::from(e & 63) << sh;
        state = usize::from(e >> 6);
    }
    // Gray encode: x1 ^= x0, then x2 ^= x1.
    const M0: u64 = 0x1249_2492_4924_9249;
    y ^= (y >> 1) & (M0 << 1);
    y ^= (y >> 1) & M0;
    // Every axis ^= t, bit k of t the parity of x2's bits above k.
    let mut t = (y & M0) >> 3;
    for sh in [3, 6, 12, 24, 48] {
        t ^= t >> sh;
    }
    y ^ (t * 7)
}

/// The axis orders of [`HILBERT_STEP`]'s states.
const PERMS: [[usize; 3]; 6] = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];

/// The level step of [`hilbert_key`]: entry `state * 8 + bits` (the input
/// bits of x0, x1, x2 at one level, as `x0 << 2 | x1 << 1 | x2`) is
/// `next_state << 3 | out`, `out` the transformed bits in the same layout.
/// State `perm * 8 + flips`: transformed axis k reads input axis
/// `PERMS[perm][k]`, inverted when bit `2 - k` of `flips` is set.
/// Skilling's step at a level, with transformed bits `y`: for each axis i
/// in order, if `y_i` invert axis 0 below the level, else exchange axes 0
/// and i below it.
const HILBERT_STEP: [u16; 384] = {
    let mut table = [0u16; 384];
    let mut state = 0;
    while state < 48 {
        let mut bits = 0;
        while bits < 8 {
            let mut perm = PERMS[state / 8];
            let mut flip = [(state >> 2) & 1, (state >> 1) & 1, state & 1];
            let input = [(bits >> 2) & 1, (bits >> 1) & 1, bits & 1];
            let y = [
                input[perm[0]] ^ flip[0],
                input[perm[1]] ^ flip[1],
                input[perm[2]] ^ flip[2],
            ];
            let mut i = 0;
            while i < 3 {
                if y[i] == 1 {
                    flip[0] ^= 1;
                } else if i != 0 {
                    let (p, f) = (perm[0], flip[0]);
                    perm[0] = perm[i];
                    flip[0] = flip[i];
                    perm[i] = p;
                    flip[i] = f;
                }
                i += 1;
            }
            let mut next = 0;
            while PERMS[next][0] != perm[0] || PERMS[next][1] != perm[1] {
                next += 1;
            }
            let next_state = next * 8 + (flip[0] << 2 | flip[1] << 1 | flip[2]);
            let out = y[0] << 2 | y[1] << 1 | y[2];
            table[state * 8 + bits] = (next_state << 3 | out) as u16;
            bits += 1;
        }
        state += 1;
    }
    table
};

/// Two levels of [`HILBERT_STEP`] at once: entry `state * 64 + bits` (the
/// input bits of the higher level in bits 3..6, of the lower in 0..3) is
/// `next_state << 6 | out`, `out` the two levels' transformed bits in the
/// same layout (6 KiB, half the table steps of the level loop).
const HILBERT_STEP2: [u16; 3072] = {
    let mut table = [0u16; 3072];
    let mut state = 0;
    while state < 48 {
        let mut bits = 0;
        while bits < 64 {
            let e1 = HILBERT_STEP[state * 8 + (bits >> 3)] as usize;
            let e2 = HILBERT_STEP[(e1 >> 3) * 8 + (bits & 7)] as usize;
            let out = (e1 & 7) << 3 | (e2 & 7);
            table[state * 64 + bits] = ((e2 >> 3) << 6 | out) as u16;
            bits += 1;
        }
        state += 1;
    }
    table
};

/// The low 21 bits of `x` moved to every third bit (bit b to bit 3b).
fn spread3(x: u32) -> u64 {
    let mut v = u64::from(x) & 0x1f_ffff;
    v = (v | (v << 32)) & 0x001f_0000_0000_ffff;
    v = (v | (v << 16)) & 0x001f_0000_ff00_00ff;
    v = (v | (v << 8)) & 0x100f_00f0_0f00_f00f;
    v = (v | (v << 4)) & 0x10c3_0c30_c30c_30c3;
    v = (v | (v << 2)) & 0x1249_2492_4924_9249;
    v
}

/// SplitMix64 (Steele, Lea & Flood 2014; Vigna's constants): the small
/// deterministic generator of the BRIO shuffle, also used by other stages
/// that need seeded randomness. Same seed, same sequence, on every platform.
#[derive(Clone, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)` with 53 random bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `0..n` (n > 0), slightly biased for huge n, which is fine
    /// for a shuffle.
    pub fn below(&mut self, n: usize) -> usize {
        (((self.next_u64() >> 11) as u128 * n as u128) >> 53) as usize
    }
}

/// Sort `order` (indices into `points`) along the Hilbert curve of the
/// bounding box of those points.
pub fn hilbert_sort(points: &[DVec3], order: &mut [u32]) {
    sort_by_key(order, |_, i| points[i as usize]);
}

/// Sort `order` along the Hilbert curve of its points' bounding box,
/// `point(k, order[k])` giving the point of `order[k]`.
fn sort_by_key(order: &mut [u32], point: impl Fn(usize, u32) -> DVec3) {
    if order.len() < 2 {
        return;
    }
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for k in 0..order.len() {
        let p = point(k, order[k]);
        lo = lo.min(p);
        hi = hi.max(p);
    }
    let ext = (hi - lo).max_element().max(f64::MIN_POSITIVE);
    let scale = ((1u64 << BITS) - 1) as f64 / ext;
    let mut keyed: Vec<(u64, u32)> = (0..order.len())
        .map(|k| {
            let d = (point(k, order[k]) - lo) * scale;
            let q = [d.x as u32, d.y as u32, d.z as u32];
            (hilbert_key(q), order[k])
        })
        .collect();
    sort_keyed(&mut keyed);
    for (o, (_, i)) in order.iter_mut().zip(keyed) {
        *o = i;
    }
}

/// Sort `(key, index)` pairs, the result that of `sort_unstable` (a total
/// order: the indices are distinct): one bucket pass on the top bits of the
/// key, then each bucket sorted by comparison. Hilbert keys of spread
/// points fill the key range, so the buckets hold a few pairs each and the
/// whole sort costs about two linear passes, a fraction of a comparison
/// sort's work; skewed keys only make some buckets larger, and a bucket is
/// sorted by the same comparison sort, so the result never depends on the
/// distribution.
fn sort_keyed(keyed: &mut Vec<(u64, u32)>) {
    let n = keyed.len();
    if n < 1024 {
        keyed.sort_unstable();
        return;
    }
    // About four pairs per bucket, at most 2^20 buckets (4 MiB of counts).
    let bits = (usize::BITS - 1 - n.leading_zeros())
        .saturating_sub(2)
        .clamp(8, 20);
    let shift = 3 * BITS - bits;
    let mut start = vec![0u32; (1usize << bits) + 1];
    for &(k, _) in keyed.iter() {
        start[(k >> shift) as usize + 1] += 1;
    }
    for b in 1..start.len() {
        start[b] += start[b - 1];
    }
    let mut out = vec![(0u64, 0u32); n];
    let mut next = start.clone();
    for &(k, i) in keyed.iter() {
        let b = (k >> shift) as usize;
        out[next[b] as usize] = (k, i);
        next[b] += 1;
    }
    for w in start.windows(2) {
        let bucket = &mut out[w[0] as usize..w[1] as usize];
        if bucket.len() > 1 {
            bucket.sort_unstable();
        }
    }
    *keyed = out;
}

/// The BRIO order of `points`: a seeded shuffle split into rounds growing
/// by a factor of 8, each round Hilbert-sorted. Deterministic.
///
/// The points are copied once in shuffled order, so that every round reads
/// its bounding box and keys sequentially instead of gathering each point
/// twice from random places (a temporary of 24 bytes per point, freed
/// before the caller builds its mesh).
pub fn brio_order(points: &[DVec3], seed: u64) -> Vec<u32> {
    let n = points.len();
    let mut order: Vec<u32> = (0..n as u32).collect();
    let mut rng = SplitMix64::new(seed);
    for i in (1..n).rev() {
        let j = rng.below(i + 1);
        order.swap(i, j);
    }
    // Round boundaries from the end: the last round holds 7/8 of the points.
    let mut ends = vec![n];
    let mut m = n;
    while m > 2000 {
        m /= 8;
        ends.push(m);
    }
    ends.push(0);
    ends.reverse();
    let shuffled: Vec<DVec3> = order.iter().map(|&i| points[i as usize]).collect();
    for w in ends.windows(2) {
        let round = &shuffled[w[0]..w[1]];
        sort_by_key(&mut order[w[0]..w[1]], |k, _| round[k]);
    }
    order
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The textbook form of Skilling's transpose (branches and a bit loop),
    /// the reference [`hilbert_key`] must equal.
    fn hilbert_key_reference(q: [u32; 3]) -> u64 {
        let mut x = q;
        let m = 1u32 << (BITS - 1);
        let mut bit = m;
        while bit > 1 {
            let p = bit - 1;
            for i in 0..3 {
                if x[i] & bit != 0 {
                    x[0] ^= p;
                } else {
                    let t = (x[0] ^ x[i]) & p;
                    x[0] ^= t;
                    x[i] ^= t;
                }
            }
            bit >>= 1;
        }
        for i in 1..3 {
            x[i] ^= x[i - 1];
        }
        let mut t = 0;
        let mut bit = m;
        while bit > 1 {
            if x[2] & bit != 0 {
                t ^= bit - 1;
            }
            bit >>= 1;
        }
        for v in &mut x {
            *v ^= t;
        }
        let mut key = 0u64;
        for b in (0..BITS).rev() {
            for v in &x {
                key = (key << 1) | u64::from((v >> b) & 1);
            }
        }
        key
    }

    #[test]
    fn hilbert_key_equals_the_reference() {
        let mut rng = SplitMix64::new(3);
        let top = (1u32 << BITS) - 1;
        let check = |q: [u32; 3]| assert_eq!(hilbert_key(q), hilbert_key_reference(q), "{q:?}");
        for q in [
            [0, 0, 0],
            [top, top, top],
            [top, 0, 0],
            [0, top, 0],
            [0, 0, top],
            [1, 2, 3],
        ] {
            check(q);
        }
        for _ in 0..100_000 {
            let r = rng.next_u64();
            let q = [r as u32 & top, (r >> 21) as u32 & top, (r >> 42) as u32 & top];
            check(q);
        }
    }

    #[test]
    fn hilbert_key_is_a_bijection_on_a_small_grid_with_unit_steps() {
        // On a 2^k grid (top bits only) consecutive keys are face-adjacent cells.
        let shift = BITS - 3;
        let mut cells: Vec<(u64, [u32; 3])> = Vec::new();
        for x in 0..8u32 {
            for y in 0..8u32 {
                for z in 0..8u32 {
                    let q = [x << shift, y << shift, z << shift];
                    cells.push((hilbert_key(q) >> (3 * shift), [x, y, z]));
                }
            }
        }
        cells.sort_unstable();
        for (k, c) in cells.iter().enumerate() {
            assert_eq!(c.0, k as u64, "keys are 0..512 without gaps");
        }
        for w in cells.windows(2) {
            let d: u32 = (0..3).map(|i| w[0].1[i].abs_diff(w[1].1[i])).sum();
            assert_eq!(
                d, 1,
                "consecutive Hilbert cells are neighbours: {:?} {:?}",
                w[0].1, w[1].1
            );
        }
    }

    #[test]
    fn bucketed_sort_equals_sort_unstable() {
        let mut rng = SplitMix64::new(5);
        for &(n, spread) in &[
            (5000usize, 63u32),
            (100_000, 63),
            (50_000, 40),
            (3000, 8),
            (20_000, 0),
        ] {
            let mut v: Vec<(u64, u32)> = (0..n as u32)
                .map(|i| {
                    let k = if spread == 0 {
                        7
                    } else {
                        rng.next_u64() >> (64 - spread)
                    };
                    // Keys up to 63 bits, top-aligned like Hilbert keys, with ties.
                    ((k << (63 - spread.max(1))) & ((1 << 63) - 1), i ^ 0x5555)
                })
                .collect();
            for k in 0..v.len() / 10 {
                let j = (k * 7919) % v.len();
                v[j].0 = v[k].0;
            }
            let mut a = v.clone();
            a.sort_unstable();
            sort_keyed(&mut v);
            assert_eq!(a, v, "n = {n}, spread = {spread}");
        }
    }

    #[test]
    fn splitmix_reference_values() {
        // First outputs of SplitMix64 seeded with 0 (Vigna's splitmix64.c).
        let mut r = SplitMix64::new(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        let x = r.next_f64();
        assert!((0.0..1.0).contains(&x));
    }

    #[test]
    fn brio_is_a_deterministic_permutation() {
        let mut rng = SplitMix64::new(7);
        let pts: Vec<DVec3> = (0..10_000)
            .map(|_| {
                DVec3::new(
                    rng.next_u64() as f64,
                    rng.next_u64() as f64,
                    rng.next_u64() as f64,
                )
            })
            .collect();
        let a = brio_order(&pts, 1);
        let b = brio_order(&pts, 1);
        assert_eq!(a, b);
        let mut s = a.clone();
        s.sort_unstable();
        assert!(s.iter().enumerate().all(|(i, &v)| v == i as u32));
    }
}
