//! Semi-static floating-point filters for `orient3d` and `insphere`, the
//! Delaunay kernel's hot predicates (Meyer–Pion 2008, "FPG: a code generator for fast
//! and certified geometric predicates"; the constants and the evaluation
//! order are those of CGAL's `Static_filters/Orientation_3.h` and
//! `Side_of_oriented_sphere_3.h`, Geogram's `orient_3d_filter` /
//! `side4_3d_filter` are equivalent).
//!
//! Each filter evaluates the determinant in `f64` over coordinate
//! differences and compares it with an error bound built from the largest
//! magnitudes of those differences. When the bound cannot certify the sign
//! (near-degenerate or degenerate input, or magnitudes outside the range in
//! which the bound is valid) the filter returns `None` and the caller falls
//! back to the exact predicate of this crate (with symbolic
//! perturbation where the caller needs it). A certified sign always equals
//! the exact one, so the filters never change an answer, only its cost.

use crate::{Sign, P3};

/// The larger of two magnitudes, one `maxsd` instruction. Unlike
/// [`f64::max`] it does not skip a NaN operand (it returns `b` when either
/// is NaN), which the filters do not need: a NaN coordinate difference
/// makes the determinant NaN, every comparison with the bound false, and
/// the filter abstains whatever the bound is. `f64::max` costs five more
/// instructions per call for its NaN rule, about a third of the in-sphere
/// filter.
#[inline(always)]
fn fmax(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

/// The smaller of two magnitudes (see [`fmax`] for NaN operands).
#[inline(always)]
fn fmin(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

/// The smallest and largest of three magnitudes, branch-free (the filters
/// only need the product of all three, which is symmetric, and the extremes).
#[inline(always)]
fn extremes(a: f64, b: f64, c: f64) -> (f64, f64) {
    (fmin(fmin(a, b), c), fmax(fmax(a, b), c))
}

/// Filtered orientation: the sign of `det[b-a, c-a, d-a]` (the convention of
/// `cvdt_predicates::orient3d`), or `None` when the filter cannot decide.
#[inline(always)]
pub fn orient3d_filter(a: &P3, b: &P3, c: &P3, d: &P3) -> Option<Sign> {
    let (pqx, pqy, pqz) = (b[0] - a[0], b[1] - a[1], b[2] - a[2]);
    let (prx, pry, prz) = (c[0] - a[0], c[1] - a[1], c[2] - a[2]);
    let (psx, psy, psz) = (d[0] - a[0], d[1] - a[1], d[2] - a[2]);
    let maxx = fmax(fmax(pqx.abs(), prx.abs()), psx.abs());
    let maxy = fmax(fmax(pqy.abs(), pry.abs()), psy.abs());
    let maxz = fmax(fmax(pqz.abs(), prz.abs()), psz.abs());
    let eps = 5.110_712_782_997_33e-15 * maxx * maxy * maxz;
    let (lo, hi) = extremes(maxx, maxy, maxz);
    // Outside [1e-97, 1e102] the bound may underflow or the determinant
    // overflow (this also rejects NaN magnitudes).
    if !(lo >= 1e-97 && hi < 1e102) {
        return None;
    }
    let m01 = pqx * pry - prx * pqy;
    let m02 = pqx * psy - psx * pqy;
    let m12 = prx * psy - psx * pry;
    let det = m01 * psz - m02 * prz + m12 * pqz;
    if det > eps {
        Some(Sign::Positive)
    } else if det < -eps {
        Some(Sign::Negative)
    } else {
        None
    }
}

/// The static error bound of [`orient3d_filter`] over every set of points
/// in the box `[lo, hi]` (see [`insphere_static_bound`], whose argument
/// and range it shares): `f64::INFINITY` outside that range.
pub fn orient3d_static_bound(lo: [f64; 3], hi: [f64; 3]) -> f64 {
    let e = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
    // Written so that a NaN fails.
    if !e.iter().all(|x| (1e-30..=1e30).contains(x)) {
        return f64::INFINITY;
    }
    5.110_712_782_997_33e-15 * e[0] * e[1] * e[2] * (1.0 + 1e-6)
}

/// [`orient3d`] with a static stage first: `bound` from
/// [`orient3d_static_bound`] of a box holding the four points. The exact
/// sign, at the cost of one determinant and one comparison when it clears
/// the bound.
#[inline(always)]
pub fn orient3d_static(a: &P3, b: &P3, c: &P3, d: &P3, bound: f64) -> Sign {
    let det = orient3d_det(a, b, c, d);
    if det > bound {
        Sign::Positive
    } else if det < -bound {
        Sign::Negative
    } else {
        orient3d(a, b, c, d)
    }
}

/// The orientation determinant in `f64`, evaluated as [`orient3d_filter`]
/// does.
#[inline(always)]
fn orient3d_det(a: &P3, b: &P3, c: &P3, d: &P3) -> f64 {
    let (pqx, pqy, pqz) = (b[0] - a[0], b[1] - a[1], b[2] - a[2]);
    let (prx, pry, prz) = (c[0] - a[0], c[1] - a[1], c[2] - a[2]);
    let (psx, psy, psz) = (d[0] - a[0], d[1] - a[1], d[2] - a[2]);
    let m01 = pqx * pry - prx * pqy;
    let m02 = pqx * psy - psx * pqy;
    let m12 = prx * psy - psx * pry;
    m01 * psz - m02 * prz + m12 * pqz
}

/// Filtered in-sphere test: Positive when `e` is strictly inside the sphere
/// through the positively oriented `a, b, c, d` (the convention of
/// `cvdt_predicates::insphere`), or `None` when the filter cannot decide.
#[inline(always)]
pub fn insphere_filter(a: &P3, b: &P3, c: &P3, d: &P3, e: &P3) -> Option<Sign> {
    let (det, eps) = insphere_det(a, b, c, d, e)?;
    if det > eps {
        Some(Sign::Positive)
    } else if det < -eps {
        Some(Sign::Negative)
    } else {
        None
    }
}

/// [`insphere_filter`] as two flags, `(positive, decided)`: `decided` when
/// the filter certifies a sign, `positive` when that sign is Positive. For
/// a caller that branches only on `decided` (almost always true) and uses
/// `positive` as a value, so that the sign, which is as likely one way as
/// the other, costs no mispredicted branch.
#[inline(always)]
pub fn insphere_filter_flags(a: &P3, b: &P3, c: &P3, d: &P3, e: &P3) -> (bool, bool) {
    match insphere_det(a, b, c, d, e) {
        // |det| > eps is det > eps or det < -eps (negation is exact, eps
        // is finite and non-negative, a NaN det fails both): one
        // comparison, no short-circuit branch.
        Some((det, eps)) => (det > eps, det.abs() > eps),
        None => (false, false),
    }
}

/// The error bound of the in-sphere filter over every set of points in the
/// box `[lo, hi]`: a static filter (Devillers–Pion 2003), the semi-static
/// bound of [`insphere_filter`] with each coordinate's largest difference
/// replaced by the box's extent along it, which bounds every (rounded)
/// difference of two points in the box: rounding is monotone and the
/// extent is itself one rounded subtraction. `f64::INFINITY` (the static
/// stage never decides) for a box with an extent outside `[1e-30, 1e30]`
/// or not finite. Inside that range no determinant overflows, and the
/// absolute error an underflow can add is over a hundred orders of
/// magnitude below the bound; the bound is still raised by `1e-6`
/// relative, for the rounding of its own product.
pub fn insphere_static_bound(lo: [f64; 3], hi: [f64; 3]) -> f64 {
    let e = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
    // Written so that a NaN fails.
    if !e.iter().all(|x| (1e-30..=1e30).contains(x)) {
        return f64::INFINITY;
    }
    let large = e[0].max(e[1]).max(e[2]);
    1.246_613_653_102_729_8e-13 * e[0] * e[1] * e[2] * (large * large) * (1.0 + 1e-6)
}

/// [`insphere_filter_flags`] with a static stage first: `bound` from
/// [`insphere_static_bound`] of a box holding all five points. When the
/// determinant clears it, the magnitudes of the differences (twelve
/// absolute values and their maxima) are not needed; otherwise the
/// semi-static bound is tried on the same determinant.
#[inline(always)]
pub fn insphere_filter_flags_static(a: &P3, b: &P3, c: &P3, d: &P3, e: &P3, bound: f64) -> (bool, bool) {
    let diffs = insphere_diffs(a, b, c, d, e);
    let det = insphere_det_of(&diffs);
    if det.abs() > bound {
        return (det > bound, true);
    }
    match semi_static_bound(&diffs) {
        Some(eps) => (det > eps, det.abs() > eps),
        None => (false, false),
    }
}

/// The coordinate differences `a - e`, `b - e`, `c - e`, `d - e`.
type Diffs = [[f64; 3]; 4];

#[inline(always)]
fn insphere_diffs(a: &P3, b: &P3, c: &P3, d: &P3, e: &P3) -> Diffs {
    [a, b, c, d].map(|q| [q[0] - e[0], q[1] - e[1], q[2] - e[2]])
}

/// The semi-static error bound of the in-sphere determinant over `diffs`,
/// or `None` outside the magnitude range in which it holds.
#[inline(always)]
fn semi_static_bound(diffs: &Diffs) -> Option<f64> {
    let [[ptx, pty, ptz], [qtx, qty, qtz], [rtx, rty, rtz], [stx, sty, stz]] = *diffs;
    let maxx = fmax(fmax(ptx.abs(), qtx.abs()), fmax(rtx.abs(), stx.abs()));
    let maxy = fmax(fmax(pty.abs(), qty.abs()), fmax(rty.abs(), sty.abs()));
    let maxz = fmax(fmax(ptz.abs(), qtz.abs()), fmax(rtz.abs(), stz.abs()));
    let (lo, hi) = extremes(maxx, maxy, maxz);
    // Outside [1e-58, 1e61] the bound may underflow or the determinant
    // overflow (this also rejects NaN magnitudes).
    if !(lo >= 1e-58 && hi < 1e61) {
        return None;
    }
    // CGAL's bound with its magnitudes sorted: the product of the three is
    // symmetric, and the lifted column is bounded through the largest.
    Some(1.246_613_653_102_729_8e-13 * maxx * maxy * maxz * (hi * hi))
}

/// The determinant of [`insphere_filter`] and its error bound, or `None`
/// outside the magnitude range of the bound.
#[inline(always)]
fn insphere_det(a: &P3, b: &P3, c: &P3, d: &P3, e: &P3) -> Option<(f64, f64)> {
    let diffs = insphere_diffs(a, b, c, d, e);
    let eps = semi_static_bound(&diffs)?;
    Some((insphere_det_of(&diffs), eps))
}

/// The in-sphere determinant in `f64` over the differences.
#[inline(always)]
fn insphere_det_of(diffs: &Diffs) -> f64 {
    let [[ptx, pty, ptz], [qtx, qty, qtz], [rtx, rty, rtz], [stx, sty, stz]] = *diffs;
    let pt2 = ptx * ptx + pty * pty + ptz * ptz;
    let qt2 = qtx * qtx + qty * qty + qtz * qtz;
    let rt2 = rtx * rtx + rty * rty + rtz * rtz;
    let st2 = stx * stx + sty * sty + stz * stz;
    // CGAL's determinant(pt, rt, qt, st) (rows; note r before q), expanded
    // by 2x2 minors of the first two columns.
    let (a00, a01, a02, a03) = (ptx, pty, ptz, pt2);
    let (a10, a11, a12, a13) = (rtx, rty, rtz, rt2);
    let (a20, a21, a22, a23) = (qtx, qty, qtz, qt2);
    let (a30, a31, a32, a33) = (stx, sty, stz, st2);
    let m01 = a10 * a01 - a00 * a11;
    let m02 = a20 * a01 - a00 * a21;
    let m03 = a30 * a01 - a00 * a31;
    let m12 = a20 * a11 - a10 * a21;
    let m13 = a30 * a11 - a10 * a31;
    let m23 = a30 * a21 - a20 * a31;
    let m012 = m12 * a02 - m02 * a12 + m01 * a22;
    let m013 = m13 * a02 - m03 * a12 + m01 * a32;
    let m023 = m23 * a02 - m03 * a22 + m02 * a32;
    let m123 = m23 * a12 - m13 * a22 + m12 * a32;
    m123 * a03 - m023 * a13 + m013 * a23 - m012 * a33
}

/// [`crate::orient3d`] through the filter: the exact answer, usually at
/// the cost of one floating-point determinant.
#[inline(always)]
pub fn orient3d(a: &P3, b: &P3, c: &P3, d: &P3) -> Sign {
    match orient3d_filter(a, b, c, d) {
        Some(s) => s,
        None => crate::orient3d(a, b, c, d),
    }
}

/// [`crate::insphere_sos`] through the filter.
#[inline(always)]
pub fn insphere_sos(
    a: crate::Indexed<'_>,
    b: crate::Indexed<'_>,
    c: crate::Indexed<'_>,
    d: crate::Indexed<'_>,
    e: crate::Indexed<'_>,
) -> Sign {
    match insphere_filter(a.p, b.p, c.p, d.p, e.p) {
        Some(s) => s,
        None => crate::insphere_sos(a, b, c, d, e),
    }
}

/// [`crate::hull_conflict_sos`] through the filter (its first, orientation
/// step).
#[inline(always)]
pub fn hull_conflict_sos(
    a: crate::Indexed<'_>,
    b: crate::Indexed<'_>,
    c: crate::Indexed<'_>,
    e: crate::Indexed<'_>,
) -> Sign {
    match orient3d_filter(a.p, b.p, c.p, e.p) {
        Some(s) => s,
        None => crate::hull_conflict_sos(a, b, c, e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{insphere, orient3d as exact_orient3d};

    use cvdt_test_support::SplitMix64;

    fn unit(r: &mut SplitMix64) -> f64 {
        (r.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn point(r: &mut SplitMix64, scale: f64, shift: f64) -> P3 {
        [
            unit(r) * scale + shift,
            unit(r) * scale + shift,
            unit(r) * scale + shift,
        ]
    }

    /// The filter either abstains or agrees with the exact predicate.
    fn check_orient(a: &P3, b: &P3, c: &P3, d: &P3) -> bool {
        let exact = exact_orient3d(a, b, c, d);
        match orient3d_filter(a, b, c, d) {
            Some(s) => {
                assert_eq!(s, exact, "orient3d filter wrong on {a:?} {b:?} {c:?} {d:?}");
                true
            }
            None => false,
        }
    }

    fn check_insphere(a: &P3, b: &P3, c: &P3, d: &P3, e: &P3) -> bool {
        // The filter's convention holds for either orientation of a, b, c, d
        // (the sign flips with it, as for the exact predicate).
        let exact = insphere(a, b, c, d, e);
        match insphere_filter(a, b, c, d, e) {
            Some(s) => {
                assert_eq!(s, exact, "insphere filter wrong on {a:?} {b:?} {c:?} {d:?} {e:?}");
                true
            }
            None => false,
        }
    }

    /// The bounding box of `pts`.
    fn bbox(pts: &[P3]) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in pts {
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        (lo, hi)
    }

    /// [`insphere_filter_flags_static`] with the bound of the box `lo, hi`
    /// (holding the five points) abstains or agrees with the exact
    /// predicate; returns whether the static stage alone decided.
    fn check_static(p: &[P3], lo: [f64; 3], hi: [f64; 3]) -> bool {
        let bound = insphere_static_bound(lo, hi);
        let (pos, decided) = insphere_filter_flags_static(&p[0], &p[1], &p[2], &p[3], &p[4], bound);
        if decided {
            let exact = insphere(&p[0], &p[1], &p[2], &p[3], &p[4]);
            let got = if pos { Sign::Positive } else { Sign::Negative };
            assert_eq!(got, exact, "static filter wrong on {p:?} in {lo:?} {hi:?}");
        }
        insphere_det_of(&insphere_diffs(&p[0], &p[1], &p[2], &p[3], &p[4])).abs() > bound
    }

    /// The static stage is right whenever it decides, on well-spread
    /// points (where it decides nearly always), on points nudged off a
    /// sphere by a few ulps, on tight clusters in a large box (tiny
    /// differences, the bound of the whole box) and at the ends of its
    /// magnitude range; with the semi-static stage after it, the flags
    /// decide exactly what the semi-static filter alone decides, or more.
    #[test]
    fn static_stage_agrees_with_exact() {
        let mut r = SplitMix64::new(41);
        let mut by_static = [0usize; 7];
        let n = 14_000;
        for k in 0..n {
            let case = k % 7;
            let p: Vec<P3> = match case {
                0 => (0..5).map(|_| point(&mut r, 1.0, 0.0)).collect(),
                1 => (0..5).map(|_| point(&mut r, 1e-6, 3.0)).collect(),
                2 => (0..5).map(|_| point(&mut r, 0.9e30, -0.4e30)).collect(),
                3 => (0..5).map(|_| point(&mut r, 1e-29, 1e-28)).collect(),
                4 => {
                    // A cluster of size 1e-9 somewhere in the unit box.
                    let c = point(&mut r, 1.0, 0.0);
                    (0..5)
                        .map(|_| {
                            let d = point(&mut r, 1e-9, 0.0);
                            [c[0] + d[0], c[1] + d[1], c[2] + d[2]]
                        })
                        .collect()
                }
                5 => {
                    // Five points rounded onto the sphere the box holds,
                    // the last nudged by a few ulps: determinants at the
                    // level of their own rounding error, which the static
                    // bound must cover.
                    let mut q: Vec<P3> = (0..5)
                        .map(|_| {
                            let (u, v) = (unit(&mut r) * std::f64::consts::TAU, unit(&mut r) * 2.0 - 1.0);
                            let w = (1.0 - v * v).sqrt();
                            [0.5 + 0.5 * w * u.cos(), 0.5 + 0.5 * w * u.sin(), 0.5 + 0.5 * v]
                        })
                        .collect();
                    let axis = (r.next_u64() % 3) as usize;
                    for _ in 0..(r.next_u64() % 4) {
                        q[4][axis] = q[4][axis].next_up();
                    }
                    q
                }
                _ => {
                    // Five points on a sphere of radius 0.01, the last
                    // nudged by a few ulps.
                    let c = point(&mut r, 1.0, 0.0);
                    let mut q: Vec<P3> = (0..5)
                        .map(|_| {
                            let (u, v) = (unit(&mut r) * std::f64::consts::TAU, unit(&mut r) * 2.0 - 1.0);
                            let w = (1.0 - v * v).sqrt();
                            [
                                c[0] + 0.01 * w * u.cos(),
                                c[1] + 0.01 * w * u.sin(),
                                c[2] + 0.01 * v,
                            ]
                        })
                        .collect();
                    let axis = (r.next_u64() % 3) as usize;
                    for _ in 0..(r.next_u64() % 4) {
                        q[4][axis] = q[4][axis].next_up();
                    }
                    q
                }
            };
            // The points' own box, or the unit box around a cluster.
            let (lo, hi) = if case == 4 || case == 6 {
                ([-0.1; 3], [1.1; 3])
            } else {
                bbox(&p)
            };
            by_static[case] += usize::from(check_static(&p, lo, hi));
            let (_, decided) = insphere_filter_flags_static(
                &p[0],
                &p[1],
                &p[2],
                &p[3],
                &p[4],
                insphere_static_bound(lo, hi),
            );
            if insphere_filter(&p[0], &p[1], &p[2], &p[3], &p[4]).is_some() {
                assert!(decided, "{p:?}");
            }
        }
        // Spread points: the static stage decides nearly all; a cluster
        // 1e-9 across in the unit box: none (its determinant is ~1e-45).
        for case in 0..4 {
            assert!(
                by_static[case] > n / 7 * 9 / 10,
                "case {case}: {}",
                by_static[case]
            );
        }
        assert_eq!(by_static[4], 0);
    }

    /// The static orientation is the exact one, on spread points (where
    /// its stage decides nearly always), nudged coplanar points, clusters in
    /// a large box and at the ends of its range; no bound outside it.
    #[test]
    fn static_orientation_is_exact() {
        let mut r = SplitMix64::new(43);
        let mut by_static = 0;
        let n = 8_000;
        for k in 0..n {
            let p: Vec<P3> = match k % 4 {
                0 => (0..4).map(|_| point(&mut r, 1.0, 0.0)).collect(),
                1 => (0..4).map(|_| point(&mut r, 0.9e30, -0.4e30)).collect(),
                2 => {
                    let c = point(&mut r, 1.0, 0.0);
                    (0..4)
                        .map(|_| {
                            let d = point(&mut r, 1e-9, 0.0);
                            [c[0] + d[0], c[1] + d[1], c[2] + d[2]]
                        })
                        .collect()
                }
                _ => {
                    let (a, b, c) = (
                        point(&mut r, 1.0, 0.0),
                        point(&mut r, 1.0, 0.0),
                        point(&mut r, 1.0, 0.0),
                    );
                    let (s, t) = (unit(&mut r), unit(&mut r));
                    let mut d = [0.0; 3];
                    for i in 0..3 {
                        d[i] = a[i] + s * (b[i] - a[i]) + t * (c[i] - a[i]);
                    }
                    for _ in 0..(r.next_u64() % 4) {
                        d[0] = d[0].next_up();
                    }
                    vec![a, b, c, d]
                }
            };
            let (lo, hi) = if k % 4 == 2 {
                ([-0.1; 3], [1.1; 3])
            } else {
                bbox(&p)
            };
            let bound = orient3d_static_bound(lo, hi);
            assert_eq!(
                orient3d_static(&p[0], &p[1], &p[2], &p[3], bound),
                exact_orient3d(&p[0], &p[1], &p[2], &p[3]),
                "{p:?}"
            );
            by_static += usize::from(k % 4 == 0 && orient3d_det(&p[0], &p[1], &p[2], &p[3]).abs() > bound);
        }
        assert!(by_static > n / 4 * 9 / 10, "{by_static}");
        for (lo, hi) in [
            ([0.0; 3], [1.0, 1.0, 1e-31]),
            ([0.0; 3], [1.0, f64::NAN, 1.0]),
            ([1.0; 3], [0.0; 3]),
        ] {
            assert_eq!(orient3d_static_bound(lo, hi), f64::INFINITY, "{lo:?} {hi:?}");
        }
    }

    /// Outside `[1e-30, 1e30]` per axis, or with a NaN or infinite
    /// coordinate, there is no static bound; exactly cospherical points
    /// are never decided with one.
    #[test]
    fn static_bound_range_and_degenerate_inputs() {
        let unit = ([0.0; 3], [1.0; 3]);
        assert!(insphere_static_bound(unit.0, unit.1).is_finite());
        for (lo, hi) in [
            ([0.0; 3], [1.0, 1.0, 1e-31]),
            ([0.0; 3], [1.0, 2e30, 1.0]),
            ([-1e30, 0.0, 0.0], [1e30, 1.0, 1.0]),
            ([0.0; 3], [1.0, f64::NAN, 1.0]),
            ([0.0, f64::NEG_INFINITY, 0.0], [1.0; 3]),
            ([1.0; 3], [0.0; 3]),
        ] {
            assert_eq!(insphere_static_bound(lo, hi), f64::INFINITY, "{lo:?} {hi:?}");
        }
        let mut r = SplitMix64::new(42);
        for _ in 0..2_000 {
            let mut g = || (r.next_u64() % 64) as f64 - 32.0;
            let (x0, y0, z0) = (g(), g(), g());
            let (x1, y1, z1) = (x0 + 1.0 + g().abs(), y0 + 1.0 + g().abs(), z0 + 1.0 + g().abs());
            let c = [
                [x0, y0, z0],
                [x1, y1, z0],
                [x1, y0, z1],
                [x0, y1, z1],
                [x1, y1, z1],
            ];
            let bound = insphere_static_bound([-32.0; 3], [100.0; 3]);
            let (_, decided) = insphere_filter_flags_static(&c[0], &c[1], &c[2], &c[3], &c[4], bound);
            assert!(!decided, "{c:?}");
        }
    }

    #[test]
    fn flags_equal_the_filter() {
        let mut r = SplitMix64::new(31);
        for k in 0..20_000 {
            let p: Vec<P3> = if k % 2 == 0 {
                (0..5).map(|_| point(&mut r, 1.0, 0.0)).collect()
            } else {
                (0..5)
                    .map(|_| {
                        let mut g = || ((r.next_u64() % 3) as f64 - 1.0) * 0.5;
                        [g(), g(), g()]
                    })
                    .collect()
            };
            let f = insphere_filter(&p[0], &p[1], &p[2], &p[3], &p[4]);
            let (pos, decided) = insphere_filter_flags(&p[0], &p[1], &p[2], &p[3], &p[4]);
            assert_eq!(decided, f.is_some());
            assert_eq!(pos, f == Some(Sign::Positive));
        }
    }

    #[test]
    fn random_inputs_agree_with_exact_and_are_mostly_decided() {
        let mut r = SplitMix64::new(11);
        let mut decided = (0, 0);
        for k in 0..20_000 {
            let (scale, shift) = match k % 4 {
                0 => (1.0, 0.0),
                1 => (1e-6, 3.0),
                2 => (1e6, -5e5),
                _ => (1.0, 1e3),
            };
            let p: Vec<P3> = (0..5).map(|_| point(&mut r, scale, shift)).collect();
            decided.0 += check_orient(&p[0], &p[1], &p[2], &p[3]) as usize;
            decided.1 += check_insphere(&p[0], &p[1], &p[2], &p[3], &p[4]) as usize;
        }
        assert!(decided.0 > 19_000, "orient3d filter decided {}", decided.0);
        assert!(decided.1 > 19_000, "insphere filter decided {}", decided.1);
    }

    #[test]
    fn near_degenerate_inputs_agree_with_exact() {
        // Points nudged off a plane and off a sphere by a few ulps: the
        // filter must abstain or be right.
        let mut r = SplitMix64::new(12);
        for _ in 0..20_000 {
            let a = point(&mut r, 1.0, 0.0);
            let b = point(&mut r, 1.0, 0.0);
            let c = point(&mut r, 1.0, 0.0);
            let (s, t) = (unit(&mut r), unit(&mut r));
            let mut d = [0.0; 3];
            for i in 0..3 {
                d[i] = a[i] + s * (b[i] - a[i]) + t * (c[i] - a[i]);
            }
            let k = (r.next_u64() % 3) as usize;
            let steps = (r.next_u64() % 7) as i64 - 3;
            for _ in 0..steps.abs() {
                d[k] = if steps > 0 {
                    d[k].next_up()
                } else {
                    d[k].next_down()
                };
            }
            check_orient(&a, &b, &c, &d);
            // A point on the unit sphere through four others, nudged.
            let sp = |r: &mut SplitMix64| {
                let (u, v) = (unit(r) * std::f64::consts::TAU, unit(r) * 2.0 - 1.0);
                let w = (1.0 - v * v).sqrt();
                [w * u.cos(), w * u.sin(), v]
            };
            let q: Vec<P3> = (0..5).map(|_| sp(&mut r)).collect();
            let mut e = q[4];
            e[k] = if steps > 0 {
                e[k].next_up()
            } else {
                e[k].next_down()
            };
            check_insphere(&q[0], &q[1], &q[2], &q[3], &e);
        }
    }

    #[test]
    fn exactly_degenerate_inputs_are_never_decided() {
        // Coplanar and cospherical integer configurations: the exact sign is
        // Zero, so the filter must abstain.
        let mut r = SplitMix64::new(13);
        for _ in 0..5_000 {
            let mut g = || (r.next_u64() % 64) as f64 - 32.0;
            let z = g();
            let pl: Vec<P3> = (0..4).map(|_| [g(), g(), z]).collect();
            assert_eq!(exact_orient3d(&pl[0], &pl[1], &pl[2], &pl[3]), Sign::Zero);
            assert_eq!(orient3d_filter(&pl[0], &pl[1], &pl[2], &pl[3]), None);
            // Five corners of one axis-aligned box lie on its circumsphere.
            let (x0, y0, z0) = (g(), g(), g());
            let (x1, y1, z1) = (x0 + 1.0 + g().abs(), y0 + 1.0 + g().abs(), z0 + 1.0 + g().abs());
            let corners: Vec<P3> = (0..8)
                .map(|m| {
                    [
                        if m & 1 == 0 { x0 } else { x1 },
                        if m & 2 == 0 { y0 } else { y1 },
                        if m & 4 == 0 { z0 } else { z1 },
                    ]
                })
                .collect();
            let c = [corners[0], corners[3], corners[5], corners[6], corners[7]];
            assert_eq!(insphere(&c[0], &c[1], &c[2], &c[3], &c[4]), Sign::Zero);
            assert_eq!(insphere_filter(&c[0], &c[1], &c[2], &c[3], &c[4]), None);
            check_orient(&c[0], &c[1], &c[2], &c[3]);
        }
    }

    #[test]
    fn nan_and_infinite_coordinates_abstain() {
        // The filters' max does not propagate NaN; the determinant does.
        let (o, x, y, z) = ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for k in 0..3 {
                let mut q = [0.2, 0.3, 0.1];
                q[k] = bad;
                assert_eq!(orient3d_filter(&o, &x, &y, &q), None, "{q:?}");
                assert_eq!(orient3d_filter(&q, &x, &y, &z), None, "{q:?}");
                assert_eq!(insphere_filter(&o, &x, &y, &z, &q), None, "{q:?}");
                assert_eq!(insphere_filter(&o, &q, &y, &z, &x), None, "{q:?}");
            }
        }
    }

    #[test]
    fn extreme_magnitudes_fall_back() {
        let a = [0.0, 0.0, 0.0];
        let t = 1e-100;
        assert_eq!(
            orient3d_filter(&a, &[t, 0.0, 0.0], &[0.0, t, 0.0], &[0.0, 0.0, t]),
            None
        );
        // The wrapper falls back to the exact predicate when the filter abstains.
        let (x, y) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        assert_eq!(orient3d(&a, &x, &y, &[1.0, 1.0, 0.0]), Sign::Zero);
        assert_eq!(orient3d(&a, &x, &y, &[1.0, 1.0, 1e-30]), Sign::Positive);
        let h = 1e70;
        let p = [[h, 0.0, 0.0], [0.0, h, 0.0], [0.0, 0.0, h], [-h, -h, -h]];
        assert_eq!(insphere_filter(&a, &p[0], &p[1], &p[2], &p[3]), None);
    }

    #[test]
    fn filtered_perturbed_predicates_equal_the_exact_ones() {
        let mut r = SplitMix64::new(99);
        // A lattice (massively cospherical) and random points.
        let mut pts: Vec<P3> = Vec::new();
        for x in 0..3 {
            for y in 0..3 {
                for z in 0..3 {
                    pts.push([x as f64, y as f64, z as f64]);
                }
            }
        }
        for _ in 0..30 {
            pts.push(point(&mut r, 2.0, 0.0));
        }
        let n = pts.len();
        let ix = |i: usize| crate::Indexed::new(&pts[i], i as u64);
        for _ in 0..4000 {
            let k: Vec<usize> = (0..5).map(|_| (r.next_u64() % n as u64) as usize).collect();
            let distinct = (0..5).all(|a| (a + 1..5).all(|b| k[a] != k[b]));
            if !distinct || exact_orient3d(&pts[k[0]], &pts[k[1]], &pts[k[2]], &pts[k[3]]).is_zero() {
                continue;
            }
            assert_eq!(
                insphere_sos(ix(k[0]), ix(k[1]), ix(k[2]), ix(k[3]), ix(k[4])),
                crate::insphere_sos(ix(k[0]), ix(k[1]), ix(k[2]), ix(k[3]), ix(k[4]))
            );
            assert_eq!(
                hull_conflict_sos(ix(k[0]), ix(k[1]), ix(k[2]), ix(k[4])),
                crate::hull_conflict_sos(ix(k[0]), ix(k[1]), ix(k[2]), ix(k[4]))
            );
        }
    }
}
