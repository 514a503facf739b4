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
    match static_extents(lo, hi) {
        Some(e) => 5.110_712_782_997_33e-15 * e[0] * e[1] * e[2] * (1.0 + 1e-6),
        None => f64::INFINITY,
    }
}

/// The extents of the box `[lo, hi]` when each lies in `[1e-30, 1e30]`,
/// the range of the static bounds ([`insphere_static_bound`]).
fn static_extents(lo: [f64; 3], hi: [f64; 3]) -> Option<[f64; 3]> {
    let e = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
    // Written so that a NaN fails.
    e.iter().all(|x| (1e-30..=1e30).contains(x)).then_some(e)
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
    let Some(e) = static_extents(lo, hi) else {
        return f64::INFINITY;
    };
    let large = e[0].max(e[1]).max(e[2]);
    1.246_613_653_102_729_8e-13 * e[0] * e[1] * e[2] * (large * large) * (1.0 + 1e-6)
}

/// [`insphere_filter`] as two flags, `(positive, decided)`, with a static
/// stage first: `bound` from [`insphere_static_bound`] of a box holding all
/// five points (`f64::INFINITY`: the semi-static filter alone). `decided`
/// when a sign is certified, `positive` when it is Positive: for a caller
/// that branches only on `decided` (almost always true) and uses
/// `positive` as a value, so that the sign, as likely one way as the
/// other, costs no mispredicted branch. When the determinant clears
/// `bound`, the magnitudes of the differences (twelve absolute values and
/// their maxima) are not needed; otherwise the semi-static bound is tried
/// on the same determinant.
#[inline(always)]
pub fn insphere_filter_flags_static(a: &P3, b: &P3, c: &P3, d: &P3, e: &P3, bound: f64) -> (bool, bool) {
    let diffs = insphere_diffs(a, b, c, d, e);
    let det = insphere_det_of(&diffs);
    if det.abs() > bound {
        return (det > bound, true);
    }
    match semi_static_bound(&diffs) {
        // |det| > eps is det > eps or det < -eps (negation is exact, eps
        // is finite and non-negative, a NaN det fails both): one
        // comparison, no short-circuit branch.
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

    use cvdt_test_support::{cospherical_integer_points, SplitMix64};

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
            // No static bound: the semi-static filter alone.
            let (pos, decided) =
                insphere_filter_flags_static(&p[0], &p[1], &p[2], &p[3], &p[4], f64::INFINITY);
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

    // ---- adversarial sets for the static stage ---------------------------

    /// `2^k`, exactly, for `k` in the normal range.
    fn pow2(k: i32) -> f64 {
        assert!((-1022..=1023).contains(&k));
        f64::from_bits(((1023 + k) as u64) << 52)
    }

    /// Five distinct entries of `pts`: at random, or (`slab`) five
    /// consecutive ones in the order of one axis, so that the box is thin
    /// along that axis (the bound must use the largest extent for the
    /// lifted column, not that of one axis).
    fn pick5(r: &mut SplitMix64, pts: &[[i64; 3]], slab: bool) -> [[i64; 3]; 5] {
        if slab {
            let axis = (r.next_u64() % 3) as usize;
            let mut sorted = pts.to_vec();
            sorted.sort_unstable_by_key(|p| p[axis]);
            let at = (r.next_u64() % (sorted.len() as u64 - 4)) as usize;
            return std::array::from_fn(|k| sorted[at + k]);
        }
        let mut k = [0usize; 5];
        let mut n = 0;
        while n < 5 {
            let i = (r.next_u64() % pts.len() as u64) as usize;
            if !k[..n].contains(&i) {
                k[n] = i;
                n += 1;
            }
        }
        k.map(|i| pts[i])
    }

    /// Integer points `x` shifted by `c` and scaled by `2^k` (exactly).
    fn place<const N: usize>(x: &[[i64; 3]; N], c: [i64; 3], k: i32) -> [P3; N] {
        x.map(|q| std::array::from_fn(|a| (q[a] + c[a]) as f64 * pow2(k)))
    }

    /// The formula of [`insphere_static_bound`] without its range check.
    fn unchecked_insphere_bound(lo: [f64; 3], hi: [f64; 3]) -> f64 {
        let e = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
        let large = e[0].max(e[1]).max(e[2]);
        1.246_613_653_102_729_8e-13 * e[0] * e[1] * e[2] * (large * large) * (1.0 + 1e-6)
    }

    /// Exactly cospherical sets (so every certified sign is wrong) whose
    /// determinants are pure rounding error: the static stage, with the
    /// bound of the tightest box (their own), never decides, at every
    /// power-of-two scale of its range, for boxes thin along one axis too;
    /// and the rounding error comes within a small factor of the bound, so
    /// that a bound too small by that factor fails here. Outside the
    /// range, where the determinant's products underflow or overflow, the
    /// formula without its range check would certify wrong signs; the
    /// bound is infinite there and nothing is decided.
    #[test]
    fn static_stage_never_decides_exactly_cospherical_sets() {
        let mut r = SplitMix64::new(51);
        let (mut worst, mut nonzero, mut total) = (0f64, 0usize, 0usize);
        let (mut wrong_unchecked_low, mut wrong_unchecked_high, mut finite_outside) =
            (0usize, 0usize, 0usize);
        for round in 0..24 {
            let bits = [4, 12, 20][round % 3];
            let pts = cospherical_integer_points(&mut r, bits);
            let c: [i64; 3] = std::array::from_fn(|_| (r.next_u64() % (1 << 20)) as i64 - (1 << 19));
            // The coordinates have about 2 bits + 8 bits: scales that
            // keep every extent within [1e-30, 1e30] (2^±99).
            let top = 2 * bits as i32 + 10;
            for j in 0..400 {
                let q = pick5(&mut r, &pts, j % 2 == 1);
                if (0..3).any(|a| q.iter().all(|x| x[a] == q[0][a])) {
                    // Flat along an axis: no static bound.
                    continue;
                }
                if j == 0 {
                    let p = place(&q, c, 0);
                    assert_eq!(insphere(&p[0], &p[1], &p[2], &p[3], &p[4]), Sign::Zero);
                }
                let k = (r.next_u64() % 150) as i32 - 75 - top / 2;
                let p = place(&q, c, k);
                let (lo, hi) = bbox(&p);
                let bound = insphere_static_bound(lo, hi);
                assert!(bound.is_finite(), "{lo:?} {hi:?}");
                let det = insphere_det_of(&insphere_diffs(&p[0], &p[1], &p[2], &p[3], &p[4]));
                total += 1;
                nonzero += usize::from(det != 0.0);
                worst = worst.max(det.abs() / bound);
                let (_, decided) = insphere_filter_flags_static(&p[0], &p[1], &p[2], &p[3], &p[4], bound);
                assert!(
                    !decided,
                    "cospherical {p:?} decided, det {det:e}, bound {bound:e}"
                );
                // Where the products of five differences are subnormal
                // (2^-1030 or so), and where they overflow.
                for k in [-1030 / 5 - top, -1060 / 5 - top, 1024 / 5 - top + 6] {
                    let p = place(&q, c, k);
                    let (lo, hi) = bbox(&p);
                    let bound = insphere_static_bound(lo, hi);
                    let (_, decided) = insphere_filter_flags_static(&p[0], &p[1], &p[2], &p[3], &p[4], bound);
                    assert!(!decided, "cospherical {p:?} decided at 2^{k}");
                    finite_outside += usize::from(bound.is_finite());
                    let det = insphere_det_of(&insphere_diffs(&p[0], &p[1], &p[2], &p[3], &p[4]));
                    if det.abs() > unchecked_insphere_bound(lo, hi) {
                        *(if k < 0 {
                            &mut wrong_unchecked_low
                        } else {
                            &mut wrong_unchecked_high
                        }) += 1;
                    }
                }
            }
        }
        // Non-vacuous: most determinants are not exactly zero, and some
        // come within 1/300 of the bound.
        assert!(nonzero > total / 2, "{nonzero} of {total}");
        assert!(worst > 1.0 / 300.0, "worst |det| / bound {worst:e}");
        assert!(
            wrong_unchecked_low > 0 && wrong_unchecked_high > 0,
            "{wrong_unchecked_low} {wrong_unchecked_high}"
        );
        assert_eq!(finite_outside, 0, "a static bound outside the range");
    }

    /// Exactly cospherical integer sets found by a search over 4.5 million
    /// five-point sets of [`cospherical_integer_points`] (and their
    /// orderings and reflections): those whose rounding error comes
    /// closest to the static bound of their own box, about 1/126 of it.
    /// The bound is about 1100 units in the last place of its magnitude
    /// product, for a worst case that real sets do not approach.
    const WORST_COSPHERICAL: [[[i64; 3]; 5]; 3] = [
        [
            [-28165347984682, -49817505854476, 94797117339980],
            [-74070815176886, 81768125109580, -9436748789948],
            [62286911190986, 88634893071260, 22929470058452],
            [-59329687576694, 29228702612908, 88810108029700],
            [77453017523210, -78696570019252, -8333313649636],
        ],
        [
            [-19785596885, 17715976660, 23687381920],
            [-24144774595, -21961795360, -14181930040],
            [19040991061, -24124833248, 17940201100],
            [-14437717517, -26803495220, 18426684244],
            [25281536701, 24971132440, -1924625168],
        ],
        [
            [2153635780, -8805057974, 12334891868],
            [-6844375060, -12459685162, 5676929284],
            [-7250663980, 3181663766, 13100444188],
            [-7127937820, -7860749974, 11032581868],
            [13064458940, 7888402262, 1187338516],
        ],
    ];

    /// The sets of [`WORST_COSPHERICAL`] are exactly cospherical, come
    /// within 1/130 of the static bound, and are never decided, at every
    /// power-of-two scale of the range (a bound too small by a factor of
    /// 130 fails here).
    #[test]
    fn static_stage_never_decides_the_worst_cospherical_sets() {
        for q in &WORST_COSPHERICAL {
            let p = place(q, [0; 3], 0);
            assert_eq!(insphere(&p[0], &p[1], &p[2], &p[3], &p[4]), Sign::Zero);
            let (lo, hi) = bbox(&p);
            let det = insphere_det_of(&insphere_diffs(&p[0], &p[1], &p[2], &p[3], &p[4]));
            assert!(det.abs() > insphere_static_bound(lo, hi) / 130.0, "{det:e}");
            let mut scales = 0;
            for k in -200..=120 {
                let p = place(q, [0; 3], k);
                let (lo, hi) = bbox(&p);
                let bound = insphere_static_bound(lo, hi);
                scales += usize::from(bound.is_finite());
                let (_, decided) = insphere_filter_flags_static(&p[0], &p[1], &p[2], &p[3], &p[4], bound);
                assert!(!decided, "{p:?}");
            }
            // 2^±99 is 1e±30: the whole range, but for the spread of the
            // extents.
            assert!(scales > 180, "{scales}");
        }
    }

    /// The sets of [`cospherical_integer_points`] with one coordinate of one point
    /// moved by one to three units: in-sphere determinants a few units
    /// from zero among terms of up to 2^250 or so (at unit scale), whose
    /// exact sign (the same at every power-of-two scale) the static stage
    /// must give whenever it decides, for the tightest box and for boxes
    /// thin along one axis, at scales across its whole range.
    #[test]
    fn static_stage_agrees_with_exact_on_nudged_cospherical_sets() {
        let mut r = SplitMix64::new(52);
        let (mut by_static, mut tried) = ([0usize; 4], [0usize; 4]);
        for round in 0..32 {
            let bits = [4, 12, 16, 20][round % 4];
            let pts = cospherical_integer_points(&mut r, bits);
            let c: [i64; 3] = std::array::from_fn(|_| (r.next_u64() % (1 << 20)) as i64 - (1 << 19));
            let top = 2 * bits as i32 + 10;
            for j in 0..100 {
                let mut q = pick5(&mut r, &pts, j % 2 == 1);
                let (who, axis) = ((r.next_u64() % 5) as usize, (r.next_u64() % 3) as usize);
                q[who][axis] += [-3, -2, -1, 1, 2, 3][(r.next_u64() % 6) as usize];
                if (0..3).any(|a| q.iter().all(|x| x[a] == q[0][a])) {
                    continue;
                }
                let p = place(&q, c, 0);
                let exact = insphere(&p[0], &p[1], &p[2], &p[3], &p[4]);
                if exact == Sign::Zero {
                    // Moved onto the sphere (or plane) of the other four.
                    continue;
                }
                for _ in 0..8 {
                    let k = (r.next_u64() % 150) as i32 - 75 - top / 2;
                    let p = place(&q, c, k);
                    let (lo, hi) = bbox(&p);
                    let bound = insphere_static_bound(lo, hi);
                    assert!(bound.is_finite());
                    let (pos, decided) =
                        insphere_filter_flags_static(&p[0], &p[1], &p[2], &p[3], &p[4], bound);
                    if decided {
                        let got = if pos { Sign::Positive } else { Sign::Negative };
                        assert_eq!(got, exact, "{p:?} at 2^{k}");
                    }
                    let det = insphere_det_of(&insphere_diffs(&p[0], &p[1], &p[2], &p[3], &p[4]));
                    by_static[round % 4] += usize::from(det.abs() > bound);
                    tried[round % 4] += 1;
                }
            }
        }
        // One unit out of 2^16 or 2^32 per coordinate: decided by the
        // static stage; out of 2^40, often (determinants near the bound);
        // out of 2^48, mostly not.
        let share = |i: usize| by_static[i] as f64 / tried[i] as f64;
        assert!(share(0) > 0.9 && share(1) > 0.9, "{by_static:?} of {tried:?}");
        assert!(share(2) > 0.1 && share(2) < 0.9, "{by_static:?} of {tried:?}");
        assert!(share(3) < 0.5, "{by_static:?} of {tried:?}");
    }

    /// The extents of the boxes of the range-end tests: both ends of the
    /// range, and between.
    const EXTENTS: [f64; 5] = [1e-30, 1e-15, 1.0, 1e15, 1e30];

    /// Boxes `[E, 2E]` along each axis (so that the rounded extent is `E`
    /// and the coordinates stay within the exact predicates' range), with
    /// every combination of [`EXTENTS`]: mixing `1e-30` and `1e30` along
    /// different axes, and each point set of `sets` in each box, to be
    /// checked against the exact predicate whenever the static filter
    /// decides.
    fn range_end_boxes(mut each: impl FnMut([f64; 3], [f64; 3])) {
        for ex in EXTENTS {
            for ey in EXTENTS {
                for ez in EXTENTS {
                    let e = [ex, ey, ez];
                    let hi = e.map(|x| 2.0 * x);
                    assert_eq!([hi[0] - e[0], hi[1] - e[1], hi[2] - e[2]], e);
                    each(e, hi);
                }
            }
        }
    }

    /// At the ends of the range and across it, in boxes mixing the
    /// smallest and the largest extents: five corners of the box (exactly
    /// cospherical, never to be decided), corners moved by a few ulps
    /// (nearly cospherical points spanning the box), random points, a
    /// point a few ulps from another (a tiny difference beside huge ones)
    /// and a tight cluster in the box; every decision the exact one.
    #[test]
    fn static_stage_agrees_with_exact_at_the_range_ends() {
        let mut r = SplitMix64::new(53);
        let mut decided_on_corners = 0usize;
        let mut by_static = [0usize; 2];
        range_end_boxes(|lo, hi| {
            let bound = insphere_static_bound(lo, hi);
            assert!(bound.is_finite() && bound > 0.0, "{lo:?}");
            let corner =
                |m: usize| -> P3 { std::array::from_fn(|a| if m & (1 << a) == 0 { lo[a] } else { hi[a] }) };
            let inside =
                |r: &mut SplitMix64| -> P3 { std::array::from_fn(|a| lo[a] + unit(r) * (hi[a] - lo[a])) };
            let nudge = |r: &mut SplitMix64, p: &mut P3| {
                for _ in 0..1 + r.next_u64() % 3 {
                    let a = (r.next_u64() % 3) as usize;
                    // Towards the inside of the box.
                    p[a] = if p[a] == hi[a] {
                        p[a].next_down()
                    } else {
                        p[a].next_up()
                    };
                }
            };
            for _ in 0..40 {
                let m: [usize; 5] = {
                    let mut k = [0usize; 5];
                    let mut n = 0;
                    while n < 5 {
                        let i = (r.next_u64() % 8) as usize;
                        if !k[..n].contains(&i) {
                            k[n] = i;
                            n += 1;
                        }
                    }
                    k
                };
                let p = m.map(corner);
                assert_eq!(insphere(&p[0], &p[1], &p[2], &p[3], &p[4]), Sign::Zero);
                let (_, decided) = insphere_filter_flags_static(&p[0], &p[1], &p[2], &p[3], &p[4], bound);
                decided_on_corners += usize::from(decided);
                let mut p = p;
                let who = (r.next_u64() % 5) as usize;
                nudge(&mut r, &mut p[who]);
                by_static[0] += usize::from(check_static(&p, lo, hi));
                let mut p: Vec<P3> = (0..5).map(|_| inside(&mut r)).collect();
                by_static[1] += usize::from(check_static(&p, lo, hi));
                // The last point a few ulps from another (moved inwards,
                // so still in the box).
                let from = (r.next_u64() % 4) as usize;
                p[4] = p[from];
                nudge(&mut r, &mut p[4]);
                check_static(&p, lo, hi);
                // A cluster 2^-40 of the box across.
                let at = inside(&mut r);
                let p: Vec<P3> = (0..5)
                    .map(|_| {
                        std::array::from_fn(|a| {
                            (at[a] + unit(&mut r) * (hi[a] - lo[a]) * pow2(-40)).min(hi[a])
                        })
                    })
                    .collect();
                assert!(!check_static(&p, lo, hi), "{p:?}");
            }
        });
        assert_eq!(decided_on_corners, 0);
        // Random points spanning a box: mostly decided by the static stage.
        assert!(by_static[1] > 125 * 40 * 8 / 10, "{by_static:?}");
    }

    /// Four integer points exactly on one plane, `o + s u + t v` with `u`,
    /// `v` of `bits` bits and `s`, `t` of 10: coordinates of about `bits +
    /// 11` bits, so that the orientation determinant's products are
    /// rounded. `slab`: `u` and `v` short along one axis, so that the box
    /// is thin along it.
    fn plane_points(r: &mut SplitMix64, bits: u32, slab: bool) -> [[i64; 3]; 4] {
        let mut g = |b: u32| (r.next_u64() % (2 << b)) as i64 - (1 << b);
        let axis = (g(2).rem_euclid(3)) as usize;
        let o: [i64; 3] = std::array::from_fn(|_| g(20));
        let mut vec =
            || -> [i64; 3] { std::array::from_fn(|a| if slab && a == axis { g(bits / 4) } else { g(bits) }) };
        let (u, v) = (vec(), vec());
        let mut coef = || (g(10), g(10));
        std::array::from_fn(|_| {
            let (s, t) = coef();
            std::array::from_fn(|a| o[a] + s * u[a] + t * v[a])
        })
    }

    /// The formula of [`orient3d_static_bound`] without its range check.
    fn unchecked_orient3d_bound(lo: [f64; 3], hi: [f64; 3]) -> f64 {
        let e = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
        5.110_712_782_997_33e-15 * e[0] * e[1] * e[2] * (1.0 + 1e-6)
    }

    /// The orientation's static stage on exactly coplanar integer sets
    /// (pure rounding error, never to be decided) and on the same sets
    /// with one coordinate moved by a unit (whose exact sign it must give),
    /// for the tightest box, boxes thin along an axis, at scales across
    /// the range; outside it, where the products underflow or overflow,
    /// the formula without its range check would certify wrong signs.
    #[test]
    fn static_orientation_on_exactly_and_nearly_coplanar_sets() {
        let mut r = SplitMix64::new(54);
        let (mut worst, mut nonzero, mut total) = (0f64, 0usize, 0usize);
        let (mut by_static, mut tried) = ([0usize; 4], [0usize; 4]);
        let (mut wrong_unchecked, mut finite_outside) = ([0usize; 2], 0usize);
        for round in 0..8000 {
            let size = round % 4;
            let bits = [8, 20, 30, 40][size];
            let q = plane_points(&mut r, bits, round % 8 >= 4);
            if (0..3).any(|a| q.iter().all(|x| x[a] == q[0][a])) {
                continue;
            }
            let top = bits as i32 + 12;
            let p = place(&q, [0; 3], 0);
            if round < 400 {
                assert_eq!(exact_orient3d(&p[0], &p[1], &p[2], &p[3]), Sign::Zero);
            }
            let mut moved = q;
            moved[(r.next_u64() % 4) as usize][(r.next_u64() % 3) as usize] += 1;
            let pm = place(&moved, [0; 3], 0);
            let exact = exact_orient3d(&pm[0], &pm[1], &pm[2], &pm[3]);
            for _ in 0..4 {
                let k = (r.next_u64() % 150) as i32 - 75 - top / 2;
                let p = place(&q, [0; 3], k);
                let (lo, hi) = bbox(&p);
                let bound = orient3d_static_bound(lo, hi);
                assert!(bound.is_finite());
                let det = orient3d_det(&p[0], &p[1], &p[2], &p[3]);
                total += 1;
                nonzero += usize::from(det != 0.0);
                worst = worst.max(det.abs() / bound);
                assert_eq!(
                    orient3d_static(&p[0], &p[1], &p[2], &p[3], bound),
                    Sign::Zero,
                    "{p:?}"
                );
                let p = place(&moved, [0; 3], k);
                let (lo, hi) = bbox(&p);
                let bound = orient3d_static_bound(lo, hi);
                if exact != Sign::Zero {
                    assert_eq!(orient3d_static(&p[0], &p[1], &p[2], &p[3], bound), exact, "{p:?}");
                    by_static[size] += usize::from(orient3d_det(&p[0], &p[1], &p[2], &p[3]).abs() > bound);
                    tried[size] += 1;
                }
            }
            // Products of three differences subnormal, and overflowing.
            for k in [-1060 / 3 - top, 1024 / 3 - top + 4] {
                let p = place(&q, [0; 3], k);
                let (lo, hi) = bbox(&p);
                let bound = orient3d_static_bound(lo, hi);
                assert_eq!(
                    orient3d_static(&p[0], &p[1], &p[2], &p[3], bound),
                    Sign::Zero,
                    "{p:?} at 2^{k}"
                );
                finite_outside += usize::from(bound.is_finite());
                let det = orient3d_det(&p[0], &p[1], &p[2], &p[3]);
                if det.abs() > unchecked_orient3d_bound(lo, hi) {
                    wrong_unchecked[usize::from(k > 0)] += 1;
                }
            }
        }
        assert!(nonzero > total / 2, "{nonzero} of {total}");
        assert!(worst > 1.0 / 100.0, "worst |det| / bound {worst:e}");
        assert!(
            wrong_unchecked[0] > 0 && wrong_unchecked[1] > 0,
            "{wrong_unchecked:?}"
        );
        assert_eq!(finite_outside, 0, "a static bound outside the range");
    }

    /// [`static_stage_agrees_with_exact_at_the_range_ends`] for the
    /// orientation: four corners of the box (on a face or a diagonal
    /// plane for many choices), the same moved by a few ulps, random
    /// points, a point a few ulps from another and a tight cluster, in
    /// boxes mixing the extreme extents; always the exact sign.
    #[test]
    fn static_orientation_is_exact_at_the_range_ends() {
        let mut r = SplitMix64::new(55);
        let (mut coplanar_corners, mut by_static) = (0usize, 0usize);
        range_end_boxes(|lo, hi| {
            let bound = orient3d_static_bound(lo, hi);
            assert!(bound.is_finite() && bound > 0.0, "{lo:?}");
            let check = |p: &[P3]| -> bool {
                let exact = exact_orient3d(&p[0], &p[1], &p[2], &p[3]);
                assert_eq!(
                    orient3d_static(&p[0], &p[1], &p[2], &p[3], bound),
                    exact,
                    "{p:?} in {lo:?} {hi:?}"
                );
                orient3d_det(&p[0], &p[1], &p[2], &p[3]).abs() > bound
            };
            let corner =
                |m: usize| -> P3 { std::array::from_fn(|a| if m & (1 << a) == 0 { lo[a] } else { hi[a] }) };
            let inside =
                |r: &mut SplitMix64| -> P3 { std::array::from_fn(|a| lo[a] + unit(r) * (hi[a] - lo[a])) };
            let nudge = |r: &mut SplitMix64, p: &mut P3| {
                for _ in 0..1 + r.next_u64() % 3 {
                    let a = (r.next_u64() % 3) as usize;
                    p[a] = if p[a] == hi[a] {
                        p[a].next_down()
                    } else {
                        p[a].next_up()
                    };
                }
            };
            for _ in 0..40 {
                let mut p: Vec<P3> = (0..4).map(|_| corner((r.next_u64() % 8) as usize)).collect();
                coplanar_corners += usize::from(exact_orient3d(&p[0], &p[1], &p[2], &p[3]) == Sign::Zero);
                check(&p);
                let who = (r.next_u64() % 4) as usize;
                nudge(&mut r, &mut p[who]);
                check(&p);
                let mut p: Vec<P3> = (0..4).map(|_| inside(&mut r)).collect();
                by_static += usize::from(check(&p));
                let from = (r.next_u64() % 3) as usize;
                p[3] = p[from];
                nudge(&mut r, &mut p[3]);
                check(&p);
                let at = inside(&mut r);
                let p: Vec<P3> = (0..4)
                    .map(|_| {
                        std::array::from_fn(|a| {
                            (at[a] + unit(&mut r) * (hi[a] - lo[a]) * pow2(-40)).min(hi[a])
                        })
                    })
                    .collect();
                assert!(!check(&p), "{p:?}");
            }
        });
        assert!(coplanar_corners > 1000, "{coplanar_corners}");
        assert!(by_static > 125 * 40 * 8 / 10, "{by_static}");
    }
}
