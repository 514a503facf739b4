//! Exact geometric predicates with symbolic perturbation.
//!
//! Every topological decision in cvdt goes through this crate. The
//! predicates are evaluated exactly with Shewchuk's adaptive floating-point
//! expansions (through the `robust` crate) — `insphere` and `orient3d`
//! first by a semi-static filter and, for coordinates spanning at most 62
//! bits, in fixed-width integers (`exact`), which is where nearly
//! cospherical or coplanar mesh points end up — then made non-degenerate by
//! Simulation of Simplicity keyed by vertex index (Edelsbrunner–Mücke 1990,
//! in the form of Devillers–Teillaud 2011, "Perturbations for Delaunay and
//! weighted Delaunay 3D triangulations").
//!
//! # Orientation convention (pinned by the test `convention_is_right_handed`)
//!
//! * `orient3d(a, b, c, d)` is the sign of `det[b - a, c - a, d - a]`, i.e.
//!   **Positive** when the tetrahedron `(a, b, c, d)` has positive signed
//!   volume: `d` lies on the side of the plane `abc` into which the normal
//!   `(b - a) × (c - a)` points, so `abc` is counter-clockwise seen from
//!   `d`. The unit tetrahedron
//!   `(0, e1, e2, e3)` is Positive. A cvdt tetrahedron is stored positively
//!   oriented.
//! * `orient2d(a, b, c)` is Positive when `a, b, c` turn counter-clockwise.
//! * `incircle(a, b, c, d)` is Positive when `d` lies strictly inside the
//!   circle through the counter-clockwise triangle `a, b, c`.
//! * `insphere(a, b, c, d, e)` is Positive when `e` lies strictly inside the
//!   sphere through the *positively oriented* tetrahedron `a, b, c, d`.
//!
//! Note that these signs are the opposite of Shewchuk's `orient3d`/`insphere`
//! (which call the unit tetrahedron negative); this crate hides that.
//!
//! # Symbolic perturbation
//!
//! [`insphere_sos`] perturbs the lifted coordinate `|p|²` of every point by
//! `ε^(N - index)`, with `ε` infinitesimal: the point with the **largest
//! index** is perturbed most. Expanding the 5×5 determinant along the lifted
//! column, the first non-zero term of the expansion, taken in decreasing index
//! order, is `(-1)^(k+1) · orient3d(the other four, in order)` for the point at
//! position `k`. For five points of which four form a non-degenerate
//! tetrahedron the answer is therefore never zero, and because it is a function
//! of the perturbed point set alone, every caller (every tetrahedron sharing a
//! face) gets a consistent answer.

mod exact;
pub mod filter;

use std::fmt;

/// The sign of a predicate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(i8)]
pub enum Sign {
    /// Strictly negative.
    Negative = -1,
    /// Exactly zero (degenerate).
    Zero = 0,
    /// Strictly positive.
    Positive = 1,
}

impl Sign {
    /// The sign of an exactly evaluated `f64`.
    #[inline]
    pub fn of(x: f64) -> Sign {
        if x > 0.0 {
            Sign::Positive
        } else if x < 0.0 {
            Sign::Negative
        } else {
            Sign::Zero
        }
    }

    /// The opposite sign.
    #[inline]
    #[must_use]
    pub fn flip(self) -> Sign {
        match self {
            Sign::Negative => Sign::Positive,
            Sign::Zero => Sign::Zero,
            Sign::Positive => Sign::Negative,
        }
    }

    /// `self` if `positive`, else its opposite.
    #[inline]
    #[must_use]
    pub fn flip_if(self, flip: bool) -> Sign {
        if flip {
            self.flip()
        } else {
            self
        }
    }

    /// As `-1`, `0` or `1`.
    #[inline]
    pub fn as_i32(self) -> i32 {
        self as i8 as i32
    }

    /// True when strictly positive.
    #[inline]
    pub fn is_positive(self) -> bool {
        self == Sign::Positive
    }

    /// True when strictly negative.
    #[inline]
    pub fn is_negative(self) -> bool {
        self == Sign::Negative
    }

    /// True when zero.
    #[inline]
    pub fn is_zero(self) -> bool {
        self == Sign::Zero
    }
}

impl std::ops::Mul for Sign {
    type Output = Sign;
    #[inline]
    fn mul(self, rhs: Sign) -> Sign {
        match self.as_i32() * rhs.as_i32() {
            1 => Sign::Positive,
            -1 => Sign::Negative,
            _ => Sign::Zero,
        }
    }
}

/// A point in 3D as `[x, y, z]`.
pub type P3 = [f64; 3];
/// A point in 2D as `[x, y]`.
pub type P2 = [f64; 2];

#[inline]
fn c3(p: &P3) -> robust::Coord3D<f64> {
    robust::Coord3D {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

#[inline]
fn c2(p: &P2) -> robust::Coord<f64> {
    robust::Coord { x: p[0], y: p[1] }
}

/// Exact orientation of `a, b, c` in the plane: Positive when counter-clockwise.
#[inline]
pub fn orient2d(a: &P2, b: &P2, c: &P2) -> Sign {
    Sign::of(robust::orient2d(c2(a), c2(b), c2(c)))
}

/// Exact collinearity of three points in 3D: true iff `orient2d` is zero on
/// all three coordinate projections (the cross product `(b-a)×(c-a)` is
/// exactly zero).
pub fn collinear3d(a: &P3, b: &P3, c: &P3) -> bool {
    (0..3).all(|k| {
        let (i, j) = ((k + 1) % 3, (k + 2) % 3);
        orient2d(&[a[i], a[j]], &[b[i], b[j]], &[c[i], c[j]]) == Sign::Zero
    })
}

/// Exact in-circle test: Positive when `d` is strictly inside the circle
/// through the counter-clockwise triangle `a, b, c`.
#[inline]
pub fn incircle(a: &P2, b: &P2, c: &P2, d: &P2) -> Sign {
    Sign::of(robust::incircle(c2(a), c2(b), c2(c), c2(d)))
}

/// Exact orientation of the tetrahedron `a, b, c, d`: Positive when its
/// signed volume `det[b-a, c-a, d-a] / 6` is positive (see the crate docs).
#[inline]
pub fn orient3d(a: &P3, b: &P3, c: &P3, d: &P3) -> Sign {
    if let Some(s) = filter::orient3d_filter(a, b, c, d) {
        return s;
    }
    // Coordinates of comparable magnitudes (coplanar grid points, mesh
    // vertices on a plane): the determinant in integers, exactly.
    if let Some(s) = exact::orient3d_determinant(a, b, c, d) {
        return s;
    }
    // Shewchuk's orient3d is det[a-d, b-d, c-d] = -det[b-a, c-a, d-a].
    Sign::of(robust::orient3d(c3(a), c3(b), c3(c), c3(d))).flip()
}

/// Exact in-sphere test: Positive when `e` is strictly inside the sphere
/// through `a, b, c, d`, which must be positively oriented
/// (`orient3d(a, b, c, d)` Positive). Zero when `e` is on the sphere. If the
/// tetrahedron is negatively oriented the sign is reversed.
#[inline]
pub fn insphere(a: &P3, b: &P3, c: &P3, d: &P3, e: &P3) -> Sign {
    if let Some(s) = filter::insphere_filter(a, b, c, d, e) {
        return s;
    }
    // Coordinates of comparable magnitudes (nearly cospherical points in a
    // mesh): the determinant in integers, exactly (its sign is the
    // opposite of the predicate's, see `exact`).
    if let Some(s) = exact::insphere_determinant(a, b, c, d, e) {
        return s.flip();
    }
    // Shewchuk's insphere is positive inside for his positive (our negative)
    // orientation, so the sign flips with the orientation convention.
    Sign::of(robust::insphere(c3(a), c3(b), c3(c), c3(d), c3(e))).flip()
}

/// A point together with the index that keys its symbolic perturbation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Indexed<'a> {
    /// Coordinates.
    pub p: &'a P3,
    /// Perturbation key: distinct points must have distinct indices.
    pub index: u64,
}

impl<'a> Indexed<'a> {
    /// Pair a point with its perturbation index.
    #[inline]
    pub fn new(p: &'a P3, index: u64) -> Self {
        Indexed { p, index }
    }
}

/// In-sphere test under symbolic perturbation: like [`insphere`] but never
/// Zero when `a, b, c, d` is a non-degenerate tetrahedron and the five indices
/// are distinct. The answer depends only on the five (point, index) pairs and
/// the orientation of `a, b, c, d`, so two tetrahedra sharing a face always
/// agree on whether a point is in conflict.
///
/// Cost: one exact [`insphere`]; only on exact cosphericity, up to four
/// [`orient3d`] calls.
pub fn insphere_sos(a: Indexed<'_>, b: Indexed<'_>, c: Indexed<'_>, d: Indexed<'_>, e: Indexed<'_>) -> Sign {
    let s = insphere(a.p, b.p, c.p, d.p, e.p);
    if s != Sign::Zero {
        return s;
    }
    insphere_perturbation([a, b, c, d, e])
}

/// The sign of the symbolic perturbation term for five exactly cospherical
/// (or coplanar) points, see the crate documentation.
fn insphere_perturbation(pts: [Indexed<'_>; 5]) -> Sign {
    let mut order = [0usize, 1, 2, 3, 4];
    order.sort_unstable_by(|&i, &j| pts[j].index.cmp(&pts[i].index));
    for &k in &order {
        let mut rest = [pts[0].p; 4];
        let mut n = 0;
        for (i, q) in pts.iter().enumerate() {
            if i != k {
                rest[n] = q.p;
                n += 1;
            }
        }
        let o = orient3d(rest[0], rest[1], rest[2], rest[3]);
        if o != Sign::Zero {
            // Term (-1)^(k+1) · orient3d(rest).
            return o.flip_if(k % 2 == 0);
        }
    }
    Sign::Zero
}

/// Conflict test of a point `e` with a hull tetrahedron whose finite face is
/// `a, b, c` and whose fourth vertex is the vertex at infinity, oriented so
/// that infinity lies on the Positive side of `a, b, c`
/// (`orient3d(a, b, c, q)` Positive for points `q` beyond the hull).
///
/// Positive (conflict) when `e` is strictly beyond the face; when `e` is
/// exactly in the face's plane, the answer is that of [`insphere_sos`] for the
/// sphere through `a, b, c` and a point beyond the face, which is the
/// limit of the finite case as that point recedes to infinity: Positive
/// inside the circumcircle of `a, b, c`, and on the circle decided by the
/// perturbation with the vertex at infinity least perturbed. Never Zero for a
/// non-degenerate face and distinct indices.
pub fn hull_conflict_sos(a: Indexed<'_>, b: Indexed<'_>, c: Indexed<'_>, e: Indexed<'_>) -> Sign {
    let o = orient3d(a.p, b.p, c.p, e.p);
    if o != Sign::Zero {
        return o;
    }
    // A finite witness point strictly on the infinite side of the plane.
    let s = beyond_point(a.p, b.p, c.p);
    let sp = Indexed { p: &s, index: 0 };
    // Place the witness at the lowest priority: below every real index.
    let pts = [a, b, c, sp, e];
    let r = insphere(a.p, b.p, c.p, &s, e.p);
    if r != Sign::Zero {
        return r;
    }
    // On the circle: perturbation among the four real points (the witness's
    // own term is orient3d(a, b, c, e) = 0, so its rank does not matter).
    let mut order = [0usize, 1, 2, 4];
    order.sort_unstable_by(|&i, &j| pts[j].index.cmp(&pts[i].index));
    for &k in &order {
        let mut rest = [pts[0].p; 4];
        let mut n = 0;
        for (i, q) in pts.iter().enumerate() {
            if i != k {
                rest[n] = q.p;
                n += 1;
            }
        }
        let o = orient3d(rest[0], rest[1], rest[2], rest[3]);
        if o != Sign::Zero {
            return o.flip_if(k % 2 == 0);
        }
    }
    Sign::Zero
}

/// A point strictly on the Positive side of the plane `a, b, c`
/// (`orient3d(a, b, c, s)` Positive), verified exactly.
fn beyond_point(a: &P3, b: &P3, c: &P3) -> P3 {
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    let scale = (u[0].abs() + u[1].abs() + u[2].abs()).max(v[0].abs() + v[1].abs() + v[2].abs());
    let nn = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    let mut s = *a;
    if nn > 0.0 && nn.is_finite() {
        for i in 0..3 {
            s[i] = a[i] + n[i] / nn * scale;
        }
        if orient3d(a, b, c, &s) == Sign::Positive {
            return s;
        }
    }
    // The rounded normal failed (nearly degenerate face): try each axis.
    for axis in 0..3 {
        for dir in [1.0, -1.0] {
            let mut s = *a;
            s[axis] += dir * scale.max(f64::MIN_POSITIVE);
            if orient3d(a, b, c, &s) == Sign::Positive {
                return s;
            }
        }
    }
    s
}

/// Orientation of `a, b, c, d` under symbolic perturbation of the
/// coordinates (Edelsbrunner–Mücke), for point location on degenerate input:
/// never Zero, whatever the four points (even collinear or coincident ones),
/// as long as the four indices are distinct.
///
/// Every point is moved by `(δ, δ², δ³)` with its own infinitesimal `δ`,
/// and the point of larger index has the infinitely larger `δ`
/// (`δ_big ≫ δ_small^k` for every `k`): the point of largest index is moved
/// by `(ε, ε², ε³)` and dominates, the next one only matters when all of its
/// terms vanish, and so on. The perturbed `det[1, x, y, z]` (rows `a..d`) is
/// multilinear in the rows, so each monomial picks one perturbation axis in
/// some rows (distinct axes); its coefficient is the determinant with those
/// rows replaced by unit rows: an `orient2d` of the other three points
/// projected on the two remaining axes (one perturbed point), a coordinate
/// difference (two), or ±1 (three). The monomials are tried in decreasing
/// order of magnitude: by the exponent of the smallest `δ` first.
///
/// Cost: one exact [`orient3d`]; only on exact coplanarity, a few
/// `orient2d` calls and comparisons.
pub fn orient3d_sos(a: Indexed<'_>, b: Indexed<'_>, c: Indexed<'_>, d: Indexed<'_>) -> Sign {
    let o = orient3d(a.p, b.p, c.p, d.p);
    if o != Sign::Zero {
        return o;
    }
    let pts = [a.p, b.p, c.p, d.p];
    let idx = [a.index, b.index, c.index, d.index];
    // by_rank[r]: the argument position of the point with the r-th largest index.
    let mut by_rank = [0usize, 1, 2, 3];
    by_rank.sort_unstable_by(|&i, &j| idx[j].cmp(&idx[i]));
    // e[r]: exponent of δ_r in the monomial, 0 (unperturbed) or the axis
    // 1..=3 (x, y, z). Lexicographic order from the smallest δ (rank 3) is
    // decreasing magnitude; the all-zero monomial was the exact test.
    for e3 in 0..4 {
        for e2 in 0..4 {
            for e1 in 0..4 {
                for e0 in 0..4 {
                    let e = [e0, e1, e2, e3];
                    let mut axis = [0usize; 4];
                    for r in 0..4 {
                        axis[by_rank[r]] = e[r];
                    }
                    let s = orient3d_monomial(&pts, axis);
                    if s != Sign::Zero {
                        return s;
                    }
                }
            }
        }
    }
    Sign::Zero
}

/// The sign of the coefficient of one perturbation monomial of
/// `det[1, x, y, z]` (rows `pts`): `axis[row]` is 0 for an unperturbed row,
/// else the perturbed column 1..=3. Zero when two rows perturb the same axis
/// (no such monomial) or when no row is perturbed (the exact term, decided by
/// the caller).
fn orient3d_monomial(pts: &[&P3; 4], axis: [usize; 4]) -> Sign {
    let mut rows_left = [true; 4];
    let mut cols_left = [true; 4];
    let mut negate = false;
    let mut perturbed = 0;
    for row in 0..4 {
        let col = axis[row];
        if col == 0 {
            continue;
        }
        if !cols_left[col] {
            return Sign::Zero;
        }
        // Laplace expansion along a unit row: (-1)^(row + col) in the
        // current (already reduced) matrix.
        let r = rows_left[..row].iter().filter(|&&x| x).count();
        let c = cols_left[..col].iter().filter(|&&x| x).count();
        negate ^= (r + c) % 2 == 1;
        rows_left[row] = false;
        cols_left[col] = false;
        perturbed += 1;
    }
    let mut rows = [pts[0]; 4];
    let mut nr = 0;
    for row in 0..4 {
        if rows_left[row] {
            rows[nr] = pts[row];
            nr += 1;
        }
    }
    let mut axes = [0usize; 3];
    let mut na = 0;
    for col in 1..4 {
        if cols_left[col] {
            axes[na] = col - 1;
            na += 1;
        }
    }
    let s = match perturbed {
        // det[1, u, v] of three rows: orient2d of the projection.
        1 => orient2d(
            &[rows[0][axes[0]], rows[0][axes[1]]],
            &[rows[1][axes[0]], rows[1][axes[1]]],
            &[rows[2][axes[0]], rows[2][axes[1]]],
        ),
        // det[1, u] of two rows: u1 - u0, whose sign is exact in floating point.
        2 => match rows[1][axes[0]].partial_cmp(&rows[0][axes[0]]) {
            Some(std::cmp::Ordering::Greater) => Sign::Positive,
            Some(std::cmp::Ordering::Less) => Sign::Negative,
            _ => Sign::Zero,
        },
        3 => Sign::Positive,
        _ => return Sign::Zero,
    };
    s.flip_if(negate)
}

/// Why a coordinate cannot enter the exact predicates.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum CoordinateError {
    /// NaN or infinity.
    #[error("coordinate {axis} of point {point} is not finite ({value})")]
    NotFinite {
        /// Index of the offending point.
        point: usize,
        /// 0, 1, 2 for x, y, z.
        axis: usize,
        /// The value.
        value: f64,
    },
    /// Too large or too small for exact evaluation without overflow or underflow.
    #[error("coordinate {axis} of point {point} is {value:e}: magnitudes must be 0 or within [{min:e}, {max:e}]", min = MIN_MAGNITUDE, max = MAX_MAGNITUDE)]
    OutOfRange {
        /// Index of the offending point.
        point: usize,
        /// 0, 1, 2 for x, y, z.
        axis: usize,
        /// The value.
        value: f64,
    },
}

/// Largest coordinate magnitude accepted: the degree-5 in-sphere expansion
/// stays far below `f64::MAX` (`(2·10^40)^5 ≈ 3·10^201`).
pub const MAX_MAGNITUDE: f64 = 1e40;
/// Smallest non-zero coordinate magnitude accepted: products of five
/// differences stay above the subnormal range.
pub const MIN_MAGNITUDE: f64 = 1e-40;

/// Check that every coordinate can enter the exact predicates.
pub fn validate_points(points: &[P3]) -> Result<(), CoordinateError> {
    for (point, p) in points.iter().enumerate() {
        for (axis, &value) in p.iter().enumerate() {
            if !value.is_finite() {
                return Err(CoordinateError::NotFinite { point, axis, value });
            }
            let m = value.abs();
            if m != 0.0 && !(MIN_MAGNITUDE..=MAX_MAGNITUDE).contains(&m) {
                return Err(CoordinateError::OutOfRange { point, axis, value });
            }
        }
    }
    Ok(())
}

impl fmt::Display for Sign {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Sign::Negative => "negative",
            Sign::Zero => "zero",
            Sign::Positive => "positive",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn convention_is_right_handed() {
        let o = [0.0, 0.0, 0.0];
        let x = [1.0, 0.0, 0.0];
        let y = [0.0, 1.0, 0.0];
        let z = [0.0, 0.0, 1.0];
        assert_eq!(orient3d(&o, &x, &y, &z), Sign::Positive);
        assert_eq!(orient3d(&o, &y, &x, &z), Sign::Negative);
        assert_eq!(orient2d(&[0.0, 0.0], &[1.0, 0.0], &[0.0, 1.0]), Sign::Positive);
        let inside = [0.25, 0.25, 0.25];
        let outside = [2.0, 2.0, 2.0];
        assert_eq!(insphere(&o, &x, &y, &z, &inside), Sign::Positive);
        assert_eq!(insphere(&o, &x, &y, &z, &outside), Sign::Negative);
        assert_eq!(
            incircle(&[0.0, 0.0], &[1.0, 0.0], &[0.0, 1.0], &[0.3, 0.3]),
            Sign::Positive
        );
    }
}
