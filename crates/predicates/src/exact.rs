//! The exact in-sphere sign in fixed-width integer arithmetic, for five
//! points whose coordinates span at most 62 bits together.
//!
//! Every finite `f64` is an integer times a power of two. When the fifteen
//! coordinates, scaled by the power of two of the lowest set bit among
//! them, are all below `2^62` in magnitude — points whose coordinates have
//! comparable magnitudes, as the vertices of a mesh in a box do, down to
//! coordinates about `2^-9` times the largest when their significands are
//! full — the determinant is a polynomial in those integers: the coordinate
//! differences fit in `i64`, the 2x2 minors in `i128`, and the whole
//! degree-5 determinant in 384 bits. Evaluating it there is exact, costs a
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
}
