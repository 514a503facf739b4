//! The exact in-sphere and orientation signs in fixed-width integer
//! arithmetic, for points whose coordinates span at most 62 bits together.
//!
//! Every finite `f64` is an integer times a power of two. When the
//! coordinates, scaled by the power of two of the lowest set bit among
//! them, are all below `2^62` in magnitude — points whose coordinates have
//! comparable magnitudes, as the vertices of a mesh in a box do, down to
//! coordinates about a thousandth of the largest (between `2^-10` and
//! `2^-9`) when their significands are full — the determinant is a
//! polynomial in those integers: the coordinate differences fit in `i64`,
//! the 2x2 minors in `i128`, and the whole degree-5 in-sphere determinant
//! in 384 bits (the orientation's, of degree 3, in 192). Evaluating it there is exact, costs a
//! few hundred instructions with almost no branches, and needs no scratch.
//!
//! This is the case the adaptive predicate reaches most often in meshing:
//! nearly cospherical points, such as the vertices of a small sphere in a
//! unit box, where the `robust` crate's adaptive `insphere` works through
//! its expansion stages (about 5 µs a call here).
//!
//! The determinant is that of the 4x4 matrix whose rows are `p - e` and
//! `|p - e|²` for `p = a, b, c, d`, expanded along the lifted column into
//! the 3x3 determinants of the differences, each expanded along its `z`
//! column into the 2x2 minors of the `x, y` columns.

use crate::{Sign, P3};

/// A signed integer of 384 bits in two's complement, least significant
/// limb first (the determinant needs 323).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Wide([u64; 6]);

impl Wide {
    fn from_i128(x: i128) -> Wide {
        let fill = if x < 0 { u64::MAX } else { 0 };
        Wide([x as u64, (x >> 64) as u64, fill, fill, fill, fill])
    }

    fn is_negative(&self) -> bool {
        self.0[5] >> 63 == 1
    }

    fn sign(&self) -> Sign {
        if self.is_negative() {
            Sign::Negative
        } else if self.0.iter().all(|&l| l == 0) {
            Sign::Zero
        } else {
            Sign::Positive
        }
    }

    fn negate(&self) -> Wide {
        let mut out = [0u64; 6];
        let mut carry = 1u64;
        for (o, &l) in out.iter_mut().zip(&self.0) {
            let (s, c) = (!l).overflowing_add(carry);
            *o = s;
            carry = u64::from(c);
        }
        Wide(out)
    }

    fn add(&self, other: &Wide) -> Wide {
        let mut out = [0u64; 6];
        let mut carry = false;
        for k in 0..6 {
            let (s, c1) = self.0[k].overflowing_add(other.0[k]);
            let (s, c2) = s.overflowing_add(u64::from(carry));
            out[k] = s;
            carry = c1 || c2;
        }
        Wide(out)
    }

    /// `self · m` for `m ≥ 0`, the magnitude of the product below `2^383`.
    fn mul_u64(&self, m: u64) -> Wide {
        let negative = self.is_negative();
        let a = if negative { self.negate() } else { *self };
        let mut out = [0u64; 6];
        let mut carry = 0u128;
        for k in 0..6 {
            let p = u128::from(a.0[k]) * u128::from(m) + carry;
            out[k] = p as u64;
            carry = p >> 64;
        }
        let w = Wide(out);
        if negative {
            w.negate()
        } else {
            w
        }
    }

    /// `self · m`, the magnitude of the product below `2^383`.
    fn mul_i64(&self, m: i64) -> Wide {
        let w = self.mul_u64(m.unsigned_abs());
        if m < 0 {
            w.negate()
        } else {
            w
        }
    }

    /// `self · m`, the magnitude of the product below `2^383`.
    fn mul_u128(&self, m: u128) -> Wide {
        let lo = self.mul_u64(m as u64);
        let hi = self.mul_u64((m >> 64) as u64);
        // hi · 2^64: shift by one limb (exact: hi's magnitude < 2^319).
        let mut shifted = [0u64; 6];
        shifted[1..].copy_from_slice(&hi.0[..5]);
        lo.add(&Wide(shifted))
    }
}

/// Differences below this bound (`2^23`) keep the whole determinant in
/// `i128`.
const SMALL: u64 = 1 << 23;

/// The significand (with its sign) and the power of two of `x`'s lowest
/// set bit, `x = m · 2^e` with `m` odd; `None` for zero and non-finite `x`.
fn odd_parts(x: f64) -> Option<(i64, i32)> {
    if x == 0.0 || !x.is_finite() {
        return None;
    }
    let bits = x.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let frac = bits & ((1u64 << 52) - 1);
    let (m, e) = if biased == 0 {
        (frac, -1074)
    } else {
        (frac | (1u64 << 52), biased - 1075)
    };
    let tz = m.trailing_zeros();
    let m = (m >> tz) as i64;
    Some((if x < 0.0 { -m } else { m }, e + tz as i32))
}

/// The coordinates of `N` points as integers of one scale `2^low` (the
/// lowest set bit among them), each below `2^62` in magnitude; `None` when
/// they span more than 62 bits or one is not finite.
fn integers<const N: usize>(pts: [&P3; N]) -> Option<[[i64; 3]; N]> {
    let mut parts = [[(0i64, 0i32); 3]; N];
    let (mut low, mut high) = (i32::MAX, i32::MIN);
    for (row, p) in parts.iter_mut().zip(pts) {
        for k in 0..3 {
            let x = p[k];
            if x == 0.0 {
                continue;
            }
            let (m, s) = odd_parts(x)?;
            row[k] = (m, s);
            low = low.min(s);
            // |x| < 2^(s + bits of m).
            high = high.max(s + (64 - m.unsigned_abs().leading_zeros()) as i32);
        }
    }
    if low == i32::MAX {
        // Every coordinate is zero.
        return Some([[0; 3]; N]);
    }
    if high - low > 62 {
        return None;
    }
    let int = |(m, s): (i64, i32)| if m == 0 { 0 } else { m << (s - low) };
    Some(parts.map(|row| row.map(int)))
}

/// The differences `p - o` of integer points below `2^62` (below `2^63`).
fn differences<const N: usize>(p: &[[i64; 3]; N], o: &[i64; 3]) -> [[i64; 3]; N] {
    p.map(|r| [r[0] - o[0], r[1] - o[1], r[2] - o[2]])
}

/// The exact sign of `det[p - e, |p - e|²]` (rows `p = a, b, c, d`), the
/// opposite of [`crate::insphere`]'s, when the coordinates fit in 62 bits
/// together; `None` otherwise (the caller then uses the general adaptive
/// predicate).
pub(crate) fn insphere_determinant(a: &P3, b: &P3, c: &P3, d: &P3, e: &P3) -> Option<Sign> {
    let [ia, ib, ic, id, ie] = integers([a, b, c, d, e])?;
    let q = differences(&[ia, ib, ic, id], &ie);
    if q.iter().flatten().all(|x| x.unsigned_abs() < SMALL) {
        Some(small_determinant(&q))
    } else {
        Some(wide_determinant(&q))
    }
}

/// The exact sign of `det[b - a, c - a, d - a]` ([`crate::orient3d`]'s)
/// when the coordinates fit in 62 bits together; `None` otherwise.
pub(crate) fn orient3d_determinant(a: &P3, b: &P3, c: &P3, d: &P3) -> Option<Sign> {
    let [ia, ib, ic, id] = integers([a, b, c, d])?;
    let [u, v, w] = differences(&[ib, ic, id], &ia);
    // Along the z column: u_z m(v, w) - v_z m(u, w) + w_z m(u, v), minors
    // below 2^127, the determinant below 2^192.
    let m = |p: &[i64; 3], q: &[i64; 3]| {
        i128::from(p[0]) * i128::from(q[1]) - i128::from(p[1]) * i128::from(q[0])
    };
    let terms = [(m(&v, &w), u[2]), (m(&u, &w), -v[2]), (m(&u, &v), w[2])];
    let mut total = Wide::from_i128(0);
    for (minor, z) in terms {
        total = total.add(&Wide::from_i128(minor).mul_i64(z));
    }
    Some(total.sign())
}

/// The pairs `i < j` of rows whose 2x2 minors of the `x, y` columns,
/// `m(i, j) = x_i y_j - y_i x_j`, the 3x3 determinants use, in this order.
const PAIRS: [(usize, usize); 6] = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];

/// The 3x3 determinant of the rows other than `r`, `(q0, q1, q2)` in
/// increasing order, along the z column, `z_q0 m(q1, q2) - z_q1 m(q0, q2)`
/// plus `z_q2 m(q0, q1)`; per row `r`, `(row q, index of the minor in
/// PAIRS, negated)` for the three terms.
const DET3: [[(usize, usize, bool); 3]; 4] = [
    [(1, 5, false), (2, 4, true), (3, 3, false)],
    [(0, 5, false), (2, 2, true), (3, 1, false)],
    [(0, 4, false), (1, 2, true), (3, 0, false)],
    [(0, 3, false), (1, 1, true), (2, 0, false)],
];

/// The minors of `q` (each below `2^127` for differences below `2^63`).
fn minors(q: &[[i64; 3]; 4]) -> [i128; 6] {
    PAIRS.map(|(i, j)| i128::from(q[i][0]) * i128::from(q[j][1]) - i128::from(q[i][1]) * i128::from(q[j][0]))
}

/// The determinant of the differences `q` (below [`SMALL`]) in `i128`:
/// minors below `2^47`, 3x3 determinants below `2^72`, lifts below `2^48`,
/// the determinant below `2^122`.
fn small_determinant(q: &[[i64; 3]; 4]) -> Sign {
    let minor = minors(q);
    let mut total = 0i128;
    // Along the lifted column: D = -l_0 det3(1,2,3) + l_1 det3(0,2,3)
    // - l_2 det3(0,1,3) + l_3 det3(0,1,2), with l_r = |q_r|².
    for r in 0..4 {
        let mut det3 = 0i128;
        for &(row, k, negated) in &DET3[r] {
            let t = minor[k] * i128::from(q[row][2]);
            det3 += if negated { -t } else { t };
        }
        let lift: i128 = q[r].iter().map(|&x| i128::from(x) * i128::from(x)).sum();
        let term = det3 * lift;
        total += if r % 2 == 0 { -term } else { term };
    }
    match total.cmp(&0) {
        std::cmp::Ordering::Less => Sign::Negative,
        std::cmp::Ordering::Equal => Sign::Zero,
        std::cmp::Ordering::Greater => Sign::Positive,
    }
}

/// The determinant of the differences `q` (below `2^63`) in 384 bits: 3x3
/// determinants below `2^192`, lifts below `2^128`, the determinant below
/// `2^322`.
fn wide_determinant(q: &[[i64; 3]; 4]) -> Sign {
    let minor = minors(q);
    let mut total = Wide::from_i128(0);
    for r in 0..4 {
        let mut det3 = Wide::from_i128(0);
        for &(row, k, negated) in &DET3[r] {
            let t = Wide::from_i128(minor[k]).mul_i64(q[row][2]);
            det3 = det3.add(&if negated { t.negate() } else { t });
        }
        let lift: u128 = q[r].iter().map(|&x| u128::from(x.unsigned_abs()).pow(2)).sum();
        let term = det3.mul_u128(lift);
        total = total.add(&if r % 2 == 0 { term.negate() } else { term });
    }
    total.sign()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The `robust` crate's adaptive predicate, in this crate's convention.
    fn reference(a: &P3, b: &P3, c: &P3, d: &P3, e: &P3) -> Sign {
        Sign::of(robust::insphere(
            crate::c3(a),
            crate::c3(b),
            crate::c3(c),
            crate::c3(d),
            crate::c3(e),
        ))
        .flip()
    }

    /// A xorshift stream in [0, 1).
    fn stream(mut s: u64) -> impl FnMut() -> f64 {
        move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// Checks five points against the reference, through the integer path
    /// and through [`crate::insphere`]; returns whether the integer path
    /// took them.
    fn agree(pts: &[P3; 5]) -> bool {
        let [a, b, c, d, e] = pts;
        let expect = reference(a, b, c, d, e);
        assert_eq!(crate::insphere(a, b, c, d, e), expect, "{pts:?}");
        match insphere_determinant(a, b, c, d, e) {
            // The determinant's sign is the opposite of the predicate's.
            Some(s) => {
                assert_eq!(s.flip(), expect, "{pts:?}");
                true
            }
            None => false,
        }
    }

    #[test]
    fn wide_arithmetic_matches_i128() {
        let mut r = stream(2);
        for _ in 0..10_000 {
            let x = ((r() - 0.5) * 2f64.powi(100)) as i128;
            let y = ((r() - 0.5) * 2f64.powi(20)) as i64;
            let z = ((r() - 0.5) * 2f64.powi(100)) as i128;
            assert_eq!(Wide::from_i128(x).mul_i64(y), Wide::from_i128(x * i128::from(y)));
            assert_eq!(
                Wide::from_i128(x).add(&Wide::from_i128(z)),
                Wide::from_i128(x + z)
            );
            assert_eq!(Wide::from_i128(x).negate(), Wide::from_i128(-x));
            let m = (r() * 2f64.powi(26)) as u128;
            assert_eq!(Wide::from_i128(x).mul_u128(m), Wide::from_i128(x * m as i128));
            assert_eq!(Wide::from_i128(x).sign(), Sign::of(x as f64));
        }
        // Beyond 128 bits: (2^127 - 1) · (2^128 - 1) · (2^63 - 1), and back
        // by the identity a · m · n - a · (m · n) = 0 in pieces.
        let a = Wide::from_i128(i128::MAX);
        let big = a.mul_u128(u128::MAX).mul_i64(i64::MAX);
        assert_eq!(big.sign(), Sign::Positive);
        assert_eq!(big.negate().sign(), Sign::Negative);
        assert_eq!(big.add(&big.negate()).sign(), Sign::Zero);
        let parts = a
            .mul_u128(u128::MAX)
            .mul_i64(i64::MAX - 1)
            .add(&a.mul_u128(u128::MAX));
        assert_eq!(parts, big);
    }

    #[test]
    fn odd_parts_reassemble() {
        let mut r = stream(4);
        for _ in 0..10_000 {
            let x = (r() - 0.5) * 2f64.powi((r() * 200.0) as i32 - 100);
            let (m, e) = odd_parts(x).unwrap();
            assert!(m % 2 != 0);
            assert_eq!(m as f64 * 2f64.powi(e), x);
        }
        assert_eq!(odd_parts(0.0), None);
        assert_eq!(odd_parts(f64::NAN), None);
        assert_eq!(odd_parts(5e-324), Some((1, -1074)));
        assert_eq!(odd_parts(-0.75), Some((-3, -2)));
    }

    /// The `robust` crate's orientation, in this crate's convention.
    fn orient_reference(a: &P3, b: &P3, c: &P3, d: &P3) -> Sign {
        Sign::of(robust::orient3d(
            crate::c3(a),
            crate::c3(b),
            crate::c3(c),
            crate::c3(d),
        ))
        .flip()
    }

    /// Orientations on grids (coplanar ties), near-coplanar points rounded
    /// onto tilted planes, and spreads too wide for the integers.
    #[test]
    fn orientation_agrees_with_the_adaptive_predicate() {
        let mut r = stream(13);
        let (mut taken, mut zeros) = (0, 0);
        for k in 0..30_000 {
            let pts: [P3; 4] = match k % 3 {
                0 => std::array::from_fn(|_| [r(), r(), r()].map(|x| (x * 8.0).floor() / 8.0)),
                1 => std::array::from_fn(|_| {
                    let (s, t) = (r(), r());
                    [s, t, 0.3 + 0.7 * s - 0.2 * t]
                }),
                _ => std::array::from_fn(|_| [r(), r() * 1e-12, r()]),
            };
            let [a, b, c, d] = &pts;
            let expect = orient_reference(a, b, c, d);
            assert_eq!(crate::orient3d(a, b, c, d), expect, "{pts:?}");
            if let Some(s) = orient3d_determinant(a, b, c, d) {
                assert_eq!(s, expect, "{pts:?}");
                taken += 1;
                zeros += (s == Sign::Zero) as usize;
            }
        }
        assert!(taken > 15_000 && zeros > 100, "{taken} {zeros}");
        let wide = [
            [1e-30, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        assert_eq!(orient3d_determinant(&wide[0], &wide[1], &wide[2], &wide[3]), None);
    }

    /// The i128 and 384-bit evaluations agree where both apply, and grids
    /// whose differences reach past `SMALL` agree with the reference.
    #[test]
    fn both_integer_evaluations_agree() {
        let mut r = stream(9);
        for k in 0..20_000 {
            let bits = 18 + k % 8;
            let scale = 2f64.powi(bits);
            // A grid point near another, so that the determinant is small.
            let base = [r(), r(), r()].map(|x| (x * scale).floor() / scale);
            let pts: [P3; 5] =
                std::array::from_fn(|_| base.map(|x| x + ((r() * 64.0).floor() - 32.0) / scale));
            agree(&pts);
            let q: [[i64; 3]; 4] = std::array::from_fn(|i| {
                std::array::from_fn(|c| (((pts[i][c] - pts[4][c]) * scale).round()) as i64)
            });
            assert_eq!(small_determinant(&q), wide_determinant(&q), "{q:?}");
            let far: [P3; 5] = std::array::from_fn(|_| [r(), r(), r()].map(|x| (x * scale).floor() / scale));
            agree(&far);
        }
    }

    /// Random points on a grid of step 2^-20: mostly decided by the
    /// magnitude, with ties on the grid.
    #[test]
    fn agrees_with_the_adaptive_predicate_on_grid_points() {
        let mut r = stream(11);
        let mut g = || (r() * 1024.0).floor() / 1_048_576.0;
        let mut taken = 0;
        for _ in 0..20_000 {
            let pts: [P3; 5] = std::array::from_fn(|_| [g(), g(), g()]);
            taken += agree(&pts) as usize;
        }
        assert!(taken > 19_000);
    }

    /// Points rounded onto small spheres in a unit box and onto the unit
    /// sphere about the origin, nearly cospherical: the case the adaptive
    /// predicate works hardest on.
    #[test]
    fn agrees_with_the_adaptive_predicate_near_cospherical() {
        let mut r = stream(5);
        let mut taken = 0;
        let mut signs = [0usize; 3];
        let cases = [
            ([0.5, 0.25, 0.75], 0.08),
            ([0.5, 0.25, 0.75], 1e-3),
            ([0.0; 3], 1.0),
        ];
        for k in 0..30_000 {
            let (centre, radius) = cases[k % 3];
            let pts: [P3; 5] = std::array::from_fn(|_| {
                let (u, v) = (r() * 2.0 - 1.0, r() * std::f64::consts::TAU);
                let w = (1.0 - u * u).sqrt();
                [
                    centre[0] + radius * w * v.cos(),
                    centre[1] + radius * w * v.sin(),
                    centre[2] + radius * u,
                ]
            });
            if agree(&pts) {
                taken += 1;
                signs[(reference(&pts[0], &pts[1], &pts[2], &pts[3], &pts[4]).as_i32() + 1) as usize] += 1;
            }
        }
        assert!(taken > 20_000, "{taken}");
        // Both signs occur: the points are not all decided one way.
        assert!(signs[0] > 1000 && signs[2] > 1000, "{signs:?}");
    }

    /// Integer points of a sphere of radius 5 (exactly cospherical: zero),
    /// the same with a coordinate of the fifth moved by an ulp (both
    /// signs), negative and zero coordinates, and a spread too wide for
    /// the integers (left to the adaptive predicate).
    #[test]
    fn exact_zeros_one_ulp_away_and_wide_spreads() {
        let on: Vec<P3> = (-5i32..=5)
            .flat_map(|x| (-5i32..=5).flat_map(move |y| (-5i32..=5).map(move |z| (x, y, z))))
            .filter(|&(x, y, z)| x * x + y * y + z * z == 25)
            .map(|(x, y, z)| [f64::from(x) * 0.125, f64::from(y) * 0.125, f64::from(z) * 0.125])
            .collect();
        assert!(on.len() > 20);
        let mut zeros = 0;
        for i in 0..on.len() {
            let pts = [
                on[i],
                on[(i + 3) % on.len()],
                on[(i + 7) % on.len()],
                on[(i + 12) % on.len()],
                on[(i + 19) % on.len()],
            ];
            assert!(agree(&pts));
            let [a, b, c, d, e] = &pts;
            if insphere_determinant(a, b, c, d, e) == Some(Sign::Zero) {
                zeros += 1;
            }
            for k in 0..3 {
                for up in [true, false] {
                    let mut q = pts;
                    q[4][k] = if up {
                        q[4][k].next_up()
                    } else {
                        q[4][k].next_down()
                    };
                    // An ulp of a nonzero coordinate stays within 62 bits
                    // (one next to zero is a subnormal: too wide).
                    assert_eq!(agree(&q), pts[4][k] != 0.0);
                }
            }
        }
        assert!(zeros > 0);
        let wide = [
            [1e-30, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.3, 0.3, 0.3],
        ];
        assert!(!agree(&wide));
        let all_zero = [[0.0; 3]; 5];
        assert_eq!(
            insphere_determinant(
                &all_zero[0],
                &all_zero[1],
                &all_zero[2],
                &all_zero[3],
                &all_zero[4]
            ),
            Some(Sign::Zero)
        );
    }

    /// A xorshift stream of 64-bit words.
    fn words(mut s: u64) -> impl FnMut() -> u64 {
        move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        }
    }

    /// `2^e` for `-1074 <= e <= 1023`, built from its bits (subnormal
    /// powers included).
    fn pow2(e: i32) -> f64 {
        assert!((-1074..=1023).contains(&e));
        if e >= -1022 {
            f64::from_bits(((e + 1023) as u64) << 52)
        } else {
            f64::from_bits(1u64 << (e + 1074))
        }
    }

    /// `pts` times `2^t`, when every coordinate scales exactly (no bit
    /// falls below the subnormal range or past the largest finite value).
    fn scaled<const N: usize>(pts: &[P3; N], t: i32) -> Option<[P3; N]> {
        // In two halves, so that the factors are finite and normal; each
        // step is exact when the final product is.
        let times = |x: f64, t: i32| x * pow2(t / 2) * pow2(t - t / 2);
        let s = pts.map(|p| p.map(|x| times(x, t)));
        let back = s.map(|p| p.map(|x| times(x, -t)));
        (back == *pts && s.iter().flatten().all(|x| x.is_finite())).then_some(s)
    }

    /// The 384-bit value as three 128-bit words, least significant first.
    fn halves(w: &Wide) -> [u128; 3] {
        std::array::from_fn(|k| u128::from(w.0[2 * k]) | u128::from(w.0[2 * k + 1]) << 64)
    }

    /// Addition modulo 2^384 through 128-bit words: independent of
    /// `Wide::add`'s 64-bit limbs.
    fn add_by_halves(x: &Wide, y: &Wide) -> Wide {
        let (x, y) = (halves(x), halves(y));
        let mut out = [0u64; 6];
        let mut carry = false;
        for k in 0..3 {
            let (s, c1) = x[k].overflowing_add(y[k]);
            let (s, c2) = s.overflowing_add(u128::from(carry));
            carry = c1 || c2;
            out[2 * k] = s as u64;
            out[2 * k + 1] = (s >> 64) as u64;
        }
        Wide(out)
    }

    /// `x · m` modulo 2^384 by doubling and adding.
    fn mul_by_doubling(x: &Wide, m: u128) -> Wide {
        let (mut acc, mut p) = (Wide([0; 6]), *x);
        for bit in 0..128 {
            if m >> bit & 1 == 1 {
                acc = add_by_halves(&acc, &p);
            }
            p = add_by_halves(&p, &p);
        }
        acc
    }

    /// The 384-bit operations on arbitrary bit patterns (the whole width,
    /// both signs, limbs of all ones and of zeros) against addition through
    /// 128-bit words and multiplication by doubling: all of them are
    /// arithmetic modulo 2^384, so only the final determinant has to fit.
    #[test]
    fn wide_arithmetic_on_full_width_values() {
        let mut r = words(21);
        let special = [0, 1, u64::MAX, 1 << 63, u64::MAX >> 1];
        for k in 0..3_000 {
            let mut limb = |i: usize| {
                if (k + i).is_multiple_of(7) {
                    special[(k / 7 + i) % special.len()]
                } else {
                    r()
                }
            };
            let x = Wide(std::array::from_fn(&mut limb));
            let y = Wide(std::array::from_fn(|i| limb(i + 3)));
            let m64 = if k % 5 == 0 {
                special[k / 5 % special.len()]
            } else {
                r()
            };
            let m128 = u128::from(r()) << 64 | u128::from(m64);
            let zero = Wide([0; 6]);
            assert_eq!(x.add(&y), add_by_halves(&x, &y));
            assert_eq!(x.add(&x.negate()), zero);
            assert_eq!(x.negate().negate(), x);
            assert_eq!(
                x.mul_u64(m64),
                mul_by_doubling(&x, u128::from(m64)),
                "{x:?} {m64}"
            );
            assert_eq!(x.mul_u128(m128), mul_by_doubling(&x, m128), "{x:?} {m128}");
            let s = m64 as i64;
            let expect = mul_by_doubling(&x, u128::from(s.unsigned_abs()));
            let expect = if s < 0 { expect.negate() } else { expect };
            assert_eq!(x.mul_i64(s), expect);
            // The sign reads the top bit; zero only for all-zero limbs.
            let top = x.0[5] >> 63 == 1;
            assert_eq!(x.sign() == Sign::Negative, top);
            assert_eq!(x.sign() == Sign::Zero, x == zero);
        }
        // Products of the largest magnitudes the determinants produce, in
        // both signs, where mul_u128's shifted half is non-zero.
        let minor = 2 * ((1i128 << 63) - 2).pow(2);
        for z in [i64::MAX - 1, -(i64::MAX - 1), 1, -1] {
            let lift = 3 * ((1u128 << 63) - 2).pow(2);
            let w = Wide::from_i128(minor).mul_i64(z).mul_u128(lift);
            let neg = Wide::from_i128(-minor).mul_i64(z).mul_u128(lift);
            assert_eq!(w.negate(), neg);
            assert_eq!(w.sign(), if z > 0 { Sign::Positive } else { Sign::Negative });
        }
    }

    /// `odd_parts` at the ends of the range: the largest finite values,
    /// the smallest normal, the subnormals, signed zeros and non-finite
    /// values; every power of two; random bit patterns reassembled.
    #[test]
    fn odd_parts_at_the_extremes() {
        assert_eq!(odd_parts(f64::MAX), Some(((1 << 53) - 1, 971)));
        assert_eq!(odd_parts(-f64::MAX), Some((-((1 << 53) - 1), 971)));
        assert_eq!(odd_parts(f64::MIN_POSITIVE), Some((1, -1022)));
        assert_eq!(
            odd_parts(f64::MIN_POSITIVE.next_down()),
            Some(((1 << 52) - 1, -1074))
        );
        assert_eq!(odd_parts(-5e-324), Some((-1, -1074)));
        assert_eq!(odd_parts(1e-323), Some((1, -1073)));
        for x in [-0.0, 0.0, f64::INFINITY, f64::NEG_INFINITY, f64::NAN, -f64::NAN] {
            assert_eq!(odd_parts(x), None, "{x}");
        }
        for e in -1074..=1023 {
            assert_eq!(odd_parts(pow2(e)), Some((1, e)));
            assert_eq!(odd_parts(-pow2(e)), Some((-1, e)));
        }
        let mut r = words(8);
        for k in 0..20_000 {
            let mut bits = r();
            if k % 4 == 0 {
                // A subnormal.
                bits &= (1 << 63) | ((1 << 52) - 1);
            }
            let x = f64::from_bits(bits);
            if x == 0.0 || !x.is_finite() {
                continue;
            }
            let (m, e) = odd_parts(x).unwrap();
            assert!(m % 2 != 0 && m.unsigned_abs() < 1 << 53);
            // Exact: the product is x, which is representable.
            assert_eq!(m as f64 * pow2(e), x, "{x:e}");
        }
    }

    /// Points whose coordinates span exactly 62 bits (the integer path,
    /// differences up to 2^63 - 2^10) and exactly 63 (left to the adaptive
    /// predicate): full 53-bit significands at the top, odd integers and
    /// signed zeros at the bottom, both signs.
    #[test]
    fn spreads_of_62_and_63_bits() {
        let mut r = words(31);
        let mut f = stream(32);
        for k in 0..20_000 {
            let high = 62 + (k % 2) as i32;
            let mut big = || {
                let m = (r() >> 11) | (1 << 52);
                let x = m as f64 * pow2(high - 53);
                if r() & 1 == 0 {
                    -x
                } else {
                    x
                }
            };
            let mut pts: [P3; 5] = std::array::from_fn(|_| std::array::from_fn(|_| big()));
            for p in pts.iter_mut() {
                for x in p.iter_mut() {
                    match (f() * 6.0) as u32 {
                        0 => *x = ((f() * 2000.0).floor() - 1000.0) * 2.0 + 1.0,
                        1 => *x = if f() < 0.5 { 0.0 } else { -0.0 },
                        _ => {}
                    }
                }
            }
            // The lowest bit 2^0 and the highest 2^(high - 1).
            pts[(k / 2) % 4][k % 3] = 1.0;
            pts[(k / 2 + 1) % 4][(k + 1) % 3] = big();
            let taken = agree(&pts);
            assert_eq!(taken, high == 62, "{pts:?}");
            let [a, b, c, d, _] = &pts;
            let expect = orient_reference(a, b, c, d);
            assert_eq!(crate::orient3d(a, b, c, d), expect, "{pts:?}");
            let s = orient3d_determinant(a, b, c, d);
            assert_eq!(s, (high == 62).then_some(expect), "{pts:?}");
        }
        // The largest integers of a 62-bit spread, 2^62 - 2^9, against ±1
        // and zeros: differences, minors and lifts all near their bounds
        // (2^63, 2^127, 3 · 2^126) at once.
        let top = ((1u64 << 53) - 1) as f64 * 512.0;
        // Every subset spans at most 62 bits: all take the integer path.
        let values = [top, -top, 1.0, -1.0, 0.0, -0.0, top - 512.0, 512.0 - top];
        for _ in 0..20_000 {
            let pts: [P3; 5] = std::array::from_fn(|_| std::array::from_fn(|_| values[(r() % 8) as usize]));
            let [a, b, c, d, _] = &pts;
            assert!(agree(&pts), "{pts:?}");
            let expect = orient_reference(a, b, c, d);
            assert_eq!(crate::orient3d(a, b, c, d), expect, "{pts:?}");
            assert_eq!(orient3d_determinant(a, b, c, d), Some(expect), "{pts:?}");
        }
    }

    /// Exact zeros and their neighbours with differences near 2^62: the
    /// integer points of a sphere of radius 5 about a lattice centre,
    /// scaled by 2^k, with one zero coordinate moved to a small odd
    /// integer (the spread is then k + 3 or k + 4 bits), and the points of
    /// the plane x = 3z - 2y through (1, 1, 1) with y, z multiples of 2^9
    /// below 2^59, one coordinate then moved by an ulp or by 2.
    #[test]
    fn large_scale_lattice_spheres_and_planes() {
        let on: Vec<[i32; 3]> = (-5i32..=5)
            .flat_map(|x| (-5i32..=5).flat_map(move |y| (-5i32..=5).map(move |z| [x, y, z])))
            .filter(|&[x, y, z]| x * x + y * y + z * z == 25)
            .collect();
        let mut r = words(41);
        let mut signs = [0usize; 3];
        let (mut taken, mut left) = (0, 0);
        for k in 0..6_000 {
            let shift = 40 + k % 21;
            let centre = [0, 1, 2].map(|_| (r() % 3) as i32 - 1);
            let pick = |r: &mut dyn FnMut() -> u64| on[(r() % on.len() as u64) as usize];
            let mut pts: [P3; 5] = std::array::from_fn(|_| {
                let p = pick(&mut r);
                std::array::from_fn(|c| f64::from(p[c] + centre[c]) * pow2(shift))
            });
            // Five points of one sphere: zero whatever the orientation.
            let [a, b, c, d, e] = &pts;
            assert_eq!(insphere_determinant(a, b, c, d, e), Some(Sign::Zero));
            assert_eq!(crate::insphere(a, b, c, d, e), Sign::Zero);
            let zeros: Vec<(usize, usize)> = (0..15)
                .map(|i| (i / 3, i % 3))
                .filter(|&(p, c)| pts[p][c] == 0.0)
                .collect();
            if zeros.is_empty() {
                continue;
            }
            let (p, c) = zeros[(r() % zeros.len() as u64) as usize];
            pts[p][c] = (r() % 7) as f64 * 2.0 - 5.0;
            if agree(&pts) {
                taken += 1;
                let [a, b, c, d, e] = &pts;
                signs[(reference(a, b, c, d, e).as_i32() + 1) as usize] += 1;
            } else {
                left += 1;
            }
        }
        assert!(taken > 3_000 && left > 100, "{taken} {left}");
        assert!(signs[0] > 500 && signs[2] > 500, "{signs:?}");

        let mut f = stream(42);
        let mut nonzero = 0;
        for k in 0..10_000 {
            let mut coarse = || ((r() >> 13) as i64 - (1 << 50)) as f64 * 512.0;
            let mut pts: [P3; 4] = std::array::from_fn(|_| {
                let (y, z) = (coarse(), coarse());
                [3.0 * z - 2.0 * y, y, z]
            });
            pts[k % 4] = [1.0, 1.0, 1.0];
            let [a, b, c, d] = &pts;
            assert_eq!(orient3d_determinant(a, b, c, d), Some(Sign::Zero), "{pts:?}");
            assert_eq!(crate::orient3d(a, b, c, d), Sign::Zero, "{pts:?}");
            let (i, j) = ((f() * 4.0) as usize, (f() * 3.0) as usize);
            match k % 3 {
                0 => pts[i][j] = pts[i][j].next_up(),
                1 => pts[i][j] = pts[i][j].next_down(),
                // (1, 1, 1) off the plane by 2.
                _ => pts[k % 4][j] += 2.0,
            }
            let [a, b, c, d] = &pts;
            let expect = orient_reference(a, b, c, d);
            assert_eq!(crate::orient3d(a, b, c, d), expect, "{pts:?}");
            if let Some(s) = orient3d_determinant(a, b, c, d) {
                assert_eq!(s, expect, "{pts:?}");
                nonzero += (s != Sign::Zero) as usize;
            }
        }
        assert!(nonzero > 7_000, "{nonzero}");
    }

    /// Scaling every coordinate by a power of two keeps both signs: near-
    /// cospherical and grid configurations scaled into the subnormal range
    /// and up to 2^960, where the adaptive predicate under- or overflows
    /// but the integers are exact, against the reference unscaled.
    #[test]
    fn power_of_two_scalings_down_to_subnormals_and_up_to_huge() {
        let mut r = stream(51);
        let shifts = [-1060, -1040, -1000, -700, -300, 300, 700, 900, 960];
        let mut checked = 0;
        for k in 0..3_000 {
            let pts: [P3; 5] = if k % 2 == 0 {
                let mut g = || (r() * 1024.0).floor() / 1024.0;
                std::array::from_fn(|_| [g(), g(), g()])
            } else {
                std::array::from_fn(|_| {
                    let (u, v) = (r() * 2.0 - 1.0, r() * std::f64::consts::TAU);
                    let w = (1.0 - u * u).sqrt();
                    [
                        0.5 + 0.25 * w * v.cos(),
                        0.75 + 0.25 * w * v.sin(),
                        0.625 + 0.25 * u,
                    ]
                })
            };
            let [a, b, c, d, e] = &pts;
            let expect = reference(a, b, c, d, e);
            let orient = orient_reference(a, b, c, d);
            let Some(s) = insphere_determinant(a, b, c, d, e) else {
                continue;
            };
            assert_eq!(s.flip(), expect);
            for &t in &shifts {
                let Some(q) = scaled(&pts, t) else {
                    continue;
                };
                let [a, b, c, d, e] = &q;
                assert_eq!(insphere_determinant(a, b, c, d, e), Some(s), "{t} {pts:?}");
                assert_eq!(crate::insphere(a, b, c, d, e), expect, "{t} {pts:?}");
                assert_eq!(orient3d_determinant(a, b, c, d), Some(orient), "{t} {pts:?}");
                assert_eq!(crate::orient3d(a, b, c, d), orient, "{t} {pts:?}");
                checked += 1;
            }
        }
        assert!(checked > 15_000, "{checked}");
    }

    /// Coordinates that are small multiples of the smallest subnormal,
    /// with -0.0 and 0.0 mixed (both are the integer 0), against the
    /// reference on the same points scaled by 2^1000 (no underflow).
    #[test]
    fn subnormals_and_signed_zeros() {
        let mut r = stream(61);
        let (mut zeros, mut decided) = (0, 0);
        for _ in 0..20_000 {
            let mut g = || match (r() * 10.0) as i32 {
                0 => 0.0,
                1 => -0.0,
                n => f64::from(n - 5) * 5e-324,
            };
            let pts: [P3; 5] = std::array::from_fn(|_| [g(), g(), g()]);
            let up = scaled(&pts, 1000).unwrap();
            let [a, b, c, d, e] = &pts;
            let [ua, ub, uc, ud, ue] = &up;
            let expect = reference(ua, ub, uc, ud, ue);
            assert_eq!(crate::insphere(a, b, c, d, e), expect, "{pts:?}");
            assert_eq!(insphere_determinant(a, b, c, d, e), Some(expect.flip()));
            let orient = orient_reference(ua, ub, uc, ud);
            assert_eq!(crate::orient3d(a, b, c, d), orient, "{pts:?}");
            assert_eq!(orient3d_determinant(a, b, c, d), Some(orient));
            // -0.0 and 0.0 swapped give the same answers.
            let flipped = pts.map(|p| p.map(|x| if x == 0.0 { -x } else { x }));
            let [a, b, c, d, e] = &flipped;
            assert_eq!(crate::insphere(a, b, c, d, e), expect, "{flipped:?}");
            assert_eq!(crate::orient3d(a, b, c, d), orient, "{flipped:?}");
            zeros += (expect == Sign::Zero) as usize;
            decided += (expect != Sign::Zero) as usize;
        }
        assert!(zeros > 100 && decided > 10_000, "{zeros} {decided}");
        for bad in [
            [0.0, f64::NAN, 1.0],
            [f64::INFINITY, 0.0, 0.0],
            [0.0, 0.0, -f64::INFINITY],
        ] {
            let mut pts = [[1.0, 2.0, 3.0]; 5];
            pts[3] = bad;
            let [a, b, c, d, e] = &pts;
            assert_eq!(insphere_determinant(a, b, c, d, e), None);
            assert_eq!(orient3d_determinant(a, b, c, d), None);
        }
    }

    /// Differences at the switch between the i128 and the 384-bit
    /// evaluations (magnitudes 2^23 - 2 .. 2^23 + 1, and the largest i128
    /// terms: all twelve at 2^23 - 1), through points against the
    /// reference and directly between the two evaluations.
    #[test]
    fn differences_at_the_i128_bound() {
        let mut r = words(71);
        let near = [
            SMALL as i64 - 2,
            SMALL as i64 - 1,
            SMALL as i64,
            SMALL as i64 + 1,
            0,
            1,
        ];
        let (mut small, mut wide) = (0, 0);
        for k in 0..20_000 {
            let mut entry = || {
                let v = if k % 2 == 0 {
                    SMALL as i64 - 1
                } else {
                    near[(r() % 6) as usize]
                };
                if r() & 1 == 0 {
                    -v
                } else {
                    v
                }
            };
            let q: [[i64; 3]; 4] = std::array::from_fn(|_| std::array::from_fn(|_| entry()));
            if q.iter().flatten().all(|x| x.unsigned_abs() < SMALL) {
                assert_eq!(small_determinant(&q), wide_determinant(&q), "{q:?}");
                small += 1;
            } else {
                wide += 1;
            }
            // As points about an odd centre (so the scale is 1).
            let centre = [(r() % 1000) as f64 * 2.0 + 1.0, -3.0, 5.0];
            let mut pts = [centre; 5];
            for i in 0..4 {
                for c in 0..3 {
                    pts[i][c] = centre[c] + q[i][c] as f64;
                }
            }
            assert!(agree(&pts), "{pts:?}");
            let [a, b, c, d, e] = &pts;
            assert_eq!(insphere_determinant(a, b, c, d, e), Some(wide_determinant(&q)));
        }
        assert!(small > 9_000 && wide > 5_000, "{small} {wide}");
        // All twelve differences at ±(2^n - 1), the largest determinants
        // for their magnitude: past the switch an i128 evaluation would
        // overflow (from about n = 25), the answers must not.
        for k in 0..8_000 {
            let n = 21 + k % 10;
            let v = (1i64 << n) - 1;
            let q: [[i64; 3]; 4] =
                std::array::from_fn(|_| std::array::from_fn(|_| if r() & 1 == 0 { -v } else { v }));
            let centre = [1.0, -3.0, 5.0];
            let mut pts = [centre; 5];
            for i in 0..4 {
                for c in 0..3 {
                    pts[i][c] = centre[c] + q[i][c] as f64;
                }
            }
            assert!(agree(&pts), "{pts:?}");
        }
    }

    /// Nearly cospherical and nearly coplanar points rounded in boxes of
    /// one binade and wider, then a coordinate moved by one to three ulps.
    #[test]
    fn rounded_then_moved_by_ulps() {
        let mut r = stream(81);
        let boxes = [(1.0, 1.0), (0.25, 3.75), (1000.0, 1.0), (-2.0, 4.0)];
        let mut taken = 0;
        for k in 0..20_000 {
            let (lo, w) = boxes[k % 4];
            let mut g = || lo + w * r();
            let centre = [g(), g(), g()];
            let radius = w * (0.05 + 0.2 * r());
            let mut pts: [P3; 5] = std::array::from_fn(|_| {
                let (u, v) = (r() * 2.0 - 1.0, r() * std::f64::consts::TAU);
                let s = (1.0 - u * u).sqrt();
                [
                    centre[0] + radius * s * v.cos(),
                    centre[1] + radius * s * v.sin(),
                    centre[2] + radius * u,
                ]
            });
            let (i, c) = ((r() * 5.0) as usize, (r() * 3.0) as usize);
            for _ in 0..1 + (r() * 3.0) as usize {
                pts[i][c] = if k % 2 == 0 {
                    pts[i][c].next_up()
                } else {
                    pts[i][c].next_down()
                };
            }
            taken += agree(&pts) as usize;
            // The first three points and a fourth rounded onto their plane.
            let [a, b, c, _, _] = pts;
            let (s, t) = (r(), r());
            let mut d: P3 = std::array::from_fn(|j| a[j] + s * (b[j] - a[j]) + t * (c[j] - a[j]));
            let j = (r() * 3.0) as usize;
            if k % 3 == 0 {
                d[j] = d[j].next_up();
            }
            let expect = orient_reference(&a, &b, &c, &d);
            assert_eq!(crate::orient3d(&a, &b, &c, &d), expect);
            if let Some(o) = orient3d_determinant(&a, &b, &c, &d) {
                assert_eq!(o, expect);
            }
        }
        assert!(taken > 9_000, "{taken}");
    }

    /// Coordinates at and next to ±2^k for k in a window of 10, so that
    /// the spreads fall on both sides of 62 bits (2^k has one set bit,
    /// its neighbours 53 or 52 bits below and above).
    #[test]
    fn coordinates_next_to_powers_of_two() {
        let mut r = words(91);
        let (mut taken, mut left, mut tiny) = (0, 0, 0);
        for k in 0..20_000 {
            let base = [-40, 0, 150, -1030][k % 4];
            let mut g = || {
                let x = pow2(base + (r() % 10) as i32);
                let x = match r() % 4 {
                    0 => x.next_down(),
                    1 => x.next_up(),
                    2 => 0.0,
                    _ => x,
                };
                if r() & 1 == 0 {
                    -x
                } else {
                    x
                }
            };
            let pts: [P3; 5] = std::array::from_fn(|_| [g(), g(), g()]);
            if base == -1030 {
                // Subnormal products: the reference scaled up by 2^1000.
                let [a, b, c, d, e] = &pts;
                let [ua, ub, uc, ud, ue] = &scaled(&pts, 1000).unwrap();
                let expect = reference(ua, ub, uc, ud, ue);
                if let Some(s) = insphere_determinant(a, b, c, d, e) {
                    assert_eq!(s.flip(), expect, "{pts:?}");
                    assert_eq!(crate::insphere(a, b, c, d, e), expect, "{pts:?}");
                    tiny += 1;
                }
                let orient = orient_reference(ua, ub, uc, ud);
                if let Some(s) = orient3d_determinant(a, b, c, d) {
                    assert_eq!(s, orient, "{pts:?}");
                    assert_eq!(crate::orient3d(a, b, c, d), orient, "{pts:?}");
                }
                continue;
            }
            if agree(&pts) {
                taken += 1;
            } else {
                left += 1;
            }
            let [a, b, c, d, _] = &pts;
            let expect = orient_reference(a, b, c, d);
            assert_eq!(crate::orient3d(a, b, c, d), expect, "{pts:?}");
            if let Some(s) = orient3d_determinant(a, b, c, d) {
                assert_eq!(s, expect, "{pts:?}");
            }
        }
        assert!(
            taken > 2_000 && left > 2_000 && tiny > 500,
            "{taken} {left} {tiny}"
        );
    }
}
