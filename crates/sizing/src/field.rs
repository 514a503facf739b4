//! Analytic sizing fields: a small expression tree, described in RON through
//! serde, that gives `H(p)` and its gradient in closed form.
//!
//! The building block is the distance ramp of Du–Wang 2003 §2.1 / §6 (sizes
//! graded away from a feature): `H = min(h_max, h_min + slope * min(d, d_max))`
//! with `d` the Euclidean distance from `p` to a [`Primitive`]. Minimum,
//! maximum, scaling and affine maps combine ramps; the three examples of the
//! paper are written exactly this way (see the crate documentation).
//!
//! Gradients are exact where the field is differentiable; on a kink (the
//! primitive itself, a `min` switch, the `h_max` cap) the gradient of one of
//! the active pieces is returned (a one-sided derivative).

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::SizingError;

/// A geometric primitive the distance `d` of a [`Field::Ramp`] is measured to.
/// Points are `(x, y, z)` tuples in RON.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Primitive {
    /// A point: `d = |p - at|`.
    Point([f64; 3]),
    /// An infinite line through `point` along `direction` (any length, not zero).
    Line {
        /// A point on the line.
        point: [f64; 3],
        /// Its direction.
        direction: [f64; 3],
    },
    /// The closed segment `[a, b]`.
    Segment {
        /// First end.
        a: [f64; 3],
        /// Second end.
        b: [f64; 3],
    },
    /// A plane through `point` with `normal`: unsigned `d = |n̂·(p - point)|`.
    Plane {
        /// A point on the plane.
        point: [f64; 3],
        /// Its normal (any length, not zero).
        normal: [f64; 3],
    },
    /// The closed half-space `n̂·(p - point) <= 0` (behind the normal):
    /// `d = max(0, n̂·(p - point))`, zero inside.
    HalfSpace {
        /// A point on the bounding plane.
        point: [f64; 3],
        /// Outward normal (any length, not zero).
        normal: [f64; 3],
    },
    /// The surface of a sphere: `d = | |p - centre| - radius |`.
    Sphere {
        /// Centre.
        centre: [f64; 3],
        /// Radius (>= 0).
        radius: f64,
    },
    /// The surface of the axis-aligned box `[min, max]`: distance to the box
    /// outside, distance to the nearest face inside.
    Box {
        /// Lower corner.
        min: [f64; 3],
        /// Upper corner.
        max: [f64; 3],
    },
    /// The union of several primitives: the smallest distance.
    Union(Vec<Primitive>),
}

fn v(a: [f64; 3]) -> DVec3 {
    DVec3::from_array(a)
}

/// `(p - q) / |p - q|`, zero when `p == q`.
fn unit_from(p: DVec3, q: DVec3) -> (f64, DVec3) {
    let r = p - q;
    let d = r.length();
    if d > 0.0 {
        (d, r / d)
    } else {
        (0.0, DVec3::ZERO)
    }
}

/// The point of the line through `point` along `direction` closest to `p`.
#[inline]
fn line_closest(p: DVec3, point: &[f64; 3], direction: &[f64; 3]) -> DVec3 {
    let o = v(*point);
    let u = v(*direction).normalize();
    o + (p - o).dot(u) * u
}

/// The point of the segment `ab` closest to `p` (`a` when it is a point).
#[inline]
fn segment_closest(p: DVec3, a: &[f64; 3], b: &[f64; 3]) -> DVec3 {
    closest_on_segment(p, v(*a), v(*b)).0
}

/// The point of the segment `ab` closest to `p` and its parameter `t` in
/// [0, 1] (`a`, 0 when the segment is a point).
#[inline]
pub(crate) fn closest_on_segment(p: DVec3, a: DVec3, b: DVec3) -> (DVec3, f64) {
    let ab = b - a;
    let len2 = ab.length_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + t * ab, t)
}

/// The first part of [`unit_from`]: `|p - q|`, zero where that is not
/// positive (a NaN too).
fn distance_to(p: DVec3, q: DVec3) -> f64 {
    let d = (p - q).length();
    if d > 0.0 {
        d
    } else {
        0.0
    }
}

impl Primitive {
    /// Distance from `p`: the value of [`Primitive::distance_and_gradient`]
    /// (the same arithmetic, bit for bit), without the gradient's
    /// normalisations. Sizing evaluation calls this at every dual point of
    /// every Lloyd iteration.
    pub fn distance(&self, p: DVec3) -> f64 {
        match self {
            Primitive::Point(c) => (p - v(*c)).length(),
            // The same closest points as the gradient path, without its
            // division by the distance.
            Primitive::Line { point, direction } => distance_to(p, line_closest(p, point, direction)),
            Primitive::Segment { a, b } => distance_to(p, segment_closest(p, a, b)),
            Primitive::Box { .. } => self.distance_and_gradient(p).0,
            Primitive::Plane { point, normal } => {
                let n = v(*normal).normalize();
                n.dot(p - v(*point)).abs()
            }
            Primitive::HalfSpace { point, normal } => {
                let n = v(*normal).normalize();
                n.dot(p - v(*point)).max(0.0)
            }
            Primitive::Sphere { centre, radius } => ((p - v(*centre)).length() - radius).abs(),
            Primitive::Union(parts) => {
                // Spheres (the inclusions of the paper's examples) inline:
                // the same operations in the same order as the recursive
                // call, without its dispatch. The minimum by `<` (one
                // `minsd`, where `f64::min`'s NaN handling lengthens the
                // loop's dependency chain) skips a NaN part as `min` does;
                // the parts are never negative, so it is `min`'s value.
                let mut best = f64::INFINITY;
                for q in parts {
                    let d = match q {
                        Primitive::Sphere { centre, radius } => ((p - v(*centre)).length() - radius).abs(),
                        _ => q.distance(p),
                    };
                    best = if d < best { d } else { best };
                }
                best
            }
        }
    }

    /// Distance from `p` and its gradient (unit length where defined, zero
    /// on the primitive and on medial points where no choice is better).
    pub fn distance_and_gradient(&self, p: DVec3) -> (f64, DVec3) {
        match self {
            Primitive::Point(c) => unit_from(p, v(*c)),
            Primitive::Line { point, direction } => unit_from(p, line_closest(p, point, direction)),
            Primitive::Segment { a, b } => unit_from(p, segment_closest(p, a, b)),
            Primitive::Plane { point, normal } => {
                let n = v(*normal).normalize();
                let s = n.dot(p - v(*point));
                (s.abs(), if s >= 0.0 { n } else { -n })
            }
            Primitive::HalfSpace { point, normal } => {
                let n = v(*normal).normalize();
                let s = n.dot(p - v(*point));
                if s > 0.0 {
                    (s, n)
                } else {
                    (0.0, DVec3::ZERO)
                }
            }
            Primitive::Sphere { centre, radius } => {
                let (r, u) = unit_from(p, v(*centre));
                let s = r - radius;
                (s.abs(), if s >= 0.0 { u } else { -u })
            }
            Primitive::Box { min, max } => {
                let (lo, hi) = (v(*min), v(*max));
                let q = p.clamp(lo, hi);
                if q != p {
                    return unit_from(p, q);
                }
                // Inside (or on): nearest face.
                let mut best = (f64::INFINITY, DVec3::ZERO);
                for k in 0..3 {
                    let e = DVec3::AXES[k];
                    let dl = p[k] - lo[k];
                    if dl < best.0 {
                        best = (dl, e);
                    }
                    let dh = hi[k] - p[k];
                    if dh < best.0 {
                        best = (dh, -e);
                    }
                }
                best
            }
            Primitive::Union(parts) => {
                let mut best = (f64::INFINITY, DVec3::ZERO);
                for part in parts {
                    let dg = part.distance_and_gradient(p);
                    if dg.0 < best.0 {
                        best = dg;
                    }
                }
                best
            }
        }
    }

    fn validate(&self) -> Result<(), SizingError> {
        let finite = |a: &[f64; 3]| a.iter().all(|x| x.is_finite());
        let nonzero = |a: &[f64; 3]| finite(a) && v(*a).length_squared() > 0.0;
        let ok = match self {
            Primitive::Point(c) => finite(c),
            Primitive::Line { point, direction } => finite(point) && nonzero(direction),
            Primitive::Segment { a, b } => finite(a) && finite(b),
            Primitive::Plane { point, normal } | Primitive::HalfSpace { point, normal } => {
                finite(point) && nonzero(normal)
            }
            Primitive::Sphere { centre, radius } => finite(centre) && radius.is_finite() && *radius >= 0.0,
            Primitive::Box { min, max } => finite(min) && finite(max) && (0..3).all(|k| min[k] <= max[k]),
            Primitive::Union(parts) => {
                if parts.is_empty() {
                    return Err(SizingError::InvalidField("empty Union".into()));
                }
                for part in parts {
                    part.validate()?;
                }
                true
            }
        };
        if ok {
            Ok(())
        } else {
            Err(SizingError::InvalidField(format!(
                "bad primitive (non-finite or zero-length vector, negative radius, inverted box): {self:?}"
            )))
        }
    }
}

fn infinity() -> f64 {
    f64::INFINITY
}

fn is_infinite(x: &f64) -> bool {
    *x == f64::INFINITY
}

/// An analytic sizing field: an expression tree evaluated at a point.
///
/// ```
/// use cvdt_sizing::Field;
/// let f: Field = ron::from_str(
///     "Min([Constant(0.5), Ramp(from: Point((0, 0, 0)), h_min: 0.1, slope: 0.2)])",
/// ).unwrap();
/// assert_eq!(f.eval(glam::DVec3::new(1.0, 0.0, 0.0)), 0.1 + 0.2 * 1.0);
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Field {
    /// `H = h` everywhere.
    Constant(f64),
    /// `H = min(h_max, h_min + slope * min(d, d_max))`, `d` the distance from
    /// `p` to `from`: `h_min` on the primitive, growing linearly, capped by
    /// `h_max` and/or by stopping the growth at distance `d_max` (both
    /// default to infinity and may be omitted). A geometric growth of ratio
    /// `q` between neighbouring element sizes (`h, qh, q²h, ...` laid end to
    /// end) is the linear ramp `slope = q - 1`.
    Ramp {
        /// The primitive the distance is measured to.
        from: Primitive,
        /// Size on the primitive (> 0).
        h_min: f64,
        /// Growth of H per unit distance (>= 0).
        slope: f64,
        /// Cap on H (default infinity).
        #[serde(default = "infinity", skip_serializing_if = "is_infinite")]
        h_max: f64,
        /// Distance beyond which H stops growing (default infinity).
        #[serde(default = "infinity", skip_serializing_if = "is_infinite")]
        d_max: f64,
    },
    /// `H = value + gradient · (p - at)`; keep it positive over the domain.
    Linear {
        /// Reference point.
        at: [f64; 3],
        /// Value at `at`.
        value: f64,
        /// Constant gradient.
        gradient: [f64; 3],
    },
    /// The smallest of several fields (non-empty).
    Min(Vec<Field>),
    /// The largest of several fields (non-empty).
    Max(Vec<Field>),
    /// `H = factor * field` (factor > 0).
    Scale(f64, Box<Field>),
    /// `H = scale * field + offset`.
    Affine {
        /// Multiplier (> 0).
        scale: f64,
        /// Added after scaling.
        offset: f64,
        /// The inner field.
        field: Box<Field>,
    },
}

impl Field {
    /// Parse a field from RON text and [`validate`](Field::validate) it.
    pub fn from_ron(text: &str) -> Result<Field, SizingError> {
        let f: Field = ron::from_str(text).map_err(|e| SizingError::Ron(e.to_string()))?;
        f.validate()?;
        Ok(f)
    }

    /// The field as (pretty) RON text; [`Field::from_ron`] reads it back.
    pub fn to_ron(&self) -> String {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::default())
            .expect("a Field always serializes")
    }

    /// Check the parameters: finite numbers, positive sizes and factors,
    /// non-negative slopes, non-empty lists, non-degenerate primitives.
    /// [`Field::Linear`] and negative `offset`s are accepted as given: their
    /// positivity over the domain is the caller's business.
    pub fn validate(&self) -> Result<(), SizingError> {
        let bad = |what: &str| Err(SizingError::InvalidField(format!("{what} in {self:?}")));
        match self {
            Field::Constant(h) => {
                if !(h.is_finite() && *h > 0.0) {
                    return bad("Constant must be finite and > 0");
                }
            }
            Field::Ramp {
                from,
                h_min,
                slope,
                h_max,
                d_max,
            } => {
                from.validate()?;
                if !(h_min.is_finite() && *h_min > 0.0) {
                    return bad("Ramp h_min must be finite and > 0");
                }
                if !(slope.is_finite() && *slope >= 0.0) {
                    return bad("Ramp slope must be finite and >= 0");
                }
                if h_max.is_nan() || *h_max <= 0.0 || d_max.is_nan() || *d_max < 0.0 {
                    return bad("Ramp h_max must be > 0 and d_max >= 0");
                }
            }
            Field::Linear { at, value, gradient } => {
                if !(at.iter().chain(gradient).all(|x| x.is_finite()) && value.is_finite()) {
                    return bad("Linear must be finite");
                }
            }
            Field::Min(fs) | Field::Max(fs) => {
                if fs.is_empty() {
                    return bad("Min/Max of nothing");
                }
                for f in fs {
                    f.validate()?;
                }
            }
            Field::Scale(k, f) => {
                if !(k.is_finite() && *k > 0.0) {
                    return bad("Scale factor must be finite and > 0");
                }
                f.validate()?;
            }
            Field::Affine { scale, offset, field } => {
                if !(scale.is_finite() && *scale > 0.0 && offset.is_finite()) {
                    return bad("Affine scale must be finite and > 0, offset finite");
                }
                field.validate()?;
            }
        }
        Ok(())
    }

    /// `H(p)`.
    pub fn eval(&self, p: DVec3) -> f64 {
        match self {
            Field::Constant(h) => *h,
            Field::Ramp {
                from,
                h_min,
                slope,
                h_max,
                d_max,
            } => {
                let d = from.distance(p);
                h_max.min(h_min + slope * d.min(*d_max))
            }
            Field::Linear { at, value, gradient } => value + v(*gradient).dot(p - v(*at)),
            Field::Min(fs) => fs.iter().map(|f| f.eval(p)).fold(f64::INFINITY, f64::min),
            Field::Max(fs) => fs.iter().map(|f| f.eval(p)).fold(f64::NEG_INFINITY, f64::max),
            Field::Scale(k, f) => k * f.eval(p),
            Field::Affine { scale, offset, field } => scale * field.eval(p) + offset,
        }
    }

    /// `H(p)` and its gradient (a one-sided one on kinks).
    pub fn eval_with_gradient(&self, p: DVec3) -> (f64, DVec3) {
        match self {
            Field::Constant(h) => (*h, DVec3::ZERO),
            Field::Ramp {
                from,
                h_min,
                slope,
                h_max,
                d_max,
            } => {
                let (d, g) = from.distance_and_gradient(p);
                let h = h_min + slope * d.min(*d_max);
                if h >= *h_max {
                    (*h_max, DVec3::ZERO)
                } else if d >= *d_max {
                    (h, DVec3::ZERO)
                } else {
                    (h, *slope * g)
                }
            }
            Field::Linear { gradient, .. } => (self.eval(p), v(*gradient)),
            Field::Min(fs) => {
                let mut best = (f64::INFINITY, DVec3::ZERO);
                for f in fs {
                    let hg = f.eval_with_gradient(p);
                    if hg.0 < best.0 {
                        best = hg;
                    }
                }
                best
            }
            Field::Max(fs) => {
                let mut best = (f64::NEG_INFINITY, DVec3::ZERO);
                for f in fs {
                    let hg = f.eval_with_gradient(p);
                    if hg.0 > best.0 {
                        best = hg;
                    }
                }
                best
            }
            Field::Scale(k, f) => {
                let (h, g) = f.eval_with_gradient(p);
                (k * h, *k * g)
            }
            Field::Affine { scale, offset, field } => {
                let (h, g) = field.eval_with_gradient(p);
                (scale * h + offset, *scale * g)
            }
        }
    }

    /// The gradient of `H` at `p`.
    pub fn gradient(&self, p: DVec3) -> DVec3 {
        self.eval_with_gradient(p).1
    }

    /// An upper bound of the field's Lipschitz constant: `|H(x) - H(y)| <=
    /// L |x - y|` for all `x`, `y`, computed from the expression alone.
    /// Every [`Primitive`] distance is 1-Lipschitz (a minimum of distances
    /// for [`Primitive::Union`] and inside a [`Primitive::Box`]), so a
    /// [`Field::Ramp`] is `slope`-Lipschitz, and constant when `d_max` is 0
    /// or `h_max <= h_min`; [`Field::Linear`] is `|gradient|`-Lipschitz; a
    /// minimum or maximum is bounded by its steepest part, and scaling
    /// multiplies the bound. A gradation limit `g >= L` leaves the field
    /// as it is (`cvdt_pipeline` then does not wrap it in a [`crate::Graded`]).
    pub fn lipschitz_bound(&self) -> f64 {
        match self {
            Field::Constant(_) => 0.0,
            Field::Ramp {
                h_min,
                slope,
                h_max,
                d_max,
                ..
            } => {
                if *d_max == 0.0 || h_max <= h_min {
                    0.0
                } else {
                    *slope
                }
            }
            Field::Linear { gradient, .. } => v(*gradient).length(),
            Field::Min(fs) | Field::Max(fs) => fs.iter().map(Field::lipschitz_bound).fold(0.0, f64::max),
            Field::Scale(k, f) => k * f.lipschitz_bound(),
            Field::Affine { scale, field, .. } => scale * field.lipschitz_bound(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fixed-seed xorshift generator for test points.
    struct Rng(u64);
    impl Rng {
        fn f(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
        fn point(&mut self, lo: f64, hi: f64) -> DVec3 {
            DVec3::new(self.f(), self.f(), self.f()) * (hi - lo) + DVec3::splat(lo)
        }
    }

    /// A union's distance, with its spheres inlined, is bit for bit the
    /// minimum of its parts' own distances.
    #[test]
    fn union_distance_is_the_minimum_of_the_parts() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let mut parts: Vec<Primitive> = (0..9)
            .map(|k| Primitive::Sphere {
                centre: rng.point(0.0, 1.0).to_array(),
                radius: 0.02 * k as f64,
            })
            .collect();
        parts.insert(4, Primitive::Point([0.3, 0.6, 0.1]));
        parts.push(Primitive::Segment {
            a: [0.1, 0.1, 0.9],
            b: [0.9, 0.2, 0.8],
        });
        let union = Primitive::Union(parts.clone());
        for _ in 0..2000 {
            let p = rng.point(-0.5, 1.5);
            let parts_min = parts.iter().map(|q| q.distance(p)).fold(f64::INFINITY, f64::min);
            assert_eq!(union.distance(p).to_bits(), parts_min.to_bits(), "{p}");
        }
        // On a centre and on a sphere: zero, as the parts give.
        let Primitive::Sphere { centre, radius } = parts[0] else {
            unreachable!()
        };
        for p in [v(centre), v(centre) + DVec3::new(radius, 0.0, 0.0)] {
            let parts_min = parts.iter().map(|q| q.distance(p)).fold(f64::INFINITY, f64::min);
            assert_eq!(union.distance(p).to_bits(), parts_min.to_bits());
        }
    }

    fn ramp(from: Primitive, h_min: f64, slope: f64, h_max: f64) -> Field {
        Field::Ramp {
            from,
            h_min,
            slope,
            h_max,
            d_max: f64::INFINITY,
        }
    }

    /// The distance-only path gives the very value of the gradient path.
    #[test]
    fn distance_equals_the_distance_of_distance_and_gradient() {
        let mut r = Rng(0x9e37_79b9_7f4a_7c15);
        let mut all: Vec<Primitive> = primitives().into_iter().map(|(q, _)| q).collect();
        all.push(Primitive::Union(all.clone()));
        for q in &all {
            for _ in 0..500 {
                let p = r.point(-2.0, 2.0);
                assert_eq!(
                    q.distance(p).to_bits(),
                    q.distance_and_gradient(p).0.to_bits(),
                    "{q:?} at {p}"
                );
            }
        }
    }

    fn primitives() -> Vec<(Primitive, Vec<DVec3>)> {
        // Each primitive with points lying on it.
        vec![
            (Primitive::Point([0.1, 0.2, 0.3]), vec![DVec3::new(0.1, 0.2, 0.3)]),
            (
                Primitive::Line {
                    point: [0.0, 0.0, 0.0],
                    direction: [1.0, 1.0, 0.0],
                },
                vec![DVec3::new(2.0, 2.0, 0.0), DVec3::new(-1.0, -1.0, 0.0)],
            ),
            (
                Primitive::Segment {
                    a: [0.0, 0.0, 0.0],
                    b: [0.0, 0.0, 1.0],
                },
                vec![DVec3::new(0.0, 0.0, 0.25), DVec3::new(0.0, 0.0, 1.0)],
            ),
            (
                Primitive::Plane {
                    point: [0.0, 0.0, 0.5],
                    normal: [0.0, 0.0, 2.0],
                },
                vec![DVec3::new(3.0, -1.0, 0.5)],
            ),
            (
                Primitive::HalfSpace {
                    point: [0.5, 0.0, 0.0],
                    normal: [1.0, 0.0, 0.0],
                },
                vec![DVec3::new(0.5, 7.0, 1.0), DVec3::new(-3.0, 0.0, 0.0)],
            ),
            (
                Primitive::Sphere {
                    centre: [0.5, 0.5, 0.5],
                    radius: 0.25,
                },
                vec![DVec3::new(0.75, 0.5, 0.5), DVec3::new(0.5, 0.25, 0.5)],
            ),
            (
                Primitive::Box {
                    min: [0.0, 0.0, 0.0],
                    max: [1.0, 2.0, 3.0],
                },
                vec![DVec3::new(1.0, 0.5, 0.5), DVec3::new(0.3, 2.0, 3.0)],
            ),
            (
                Primitive::Union(vec![
                    Primitive::Point([5.0, 5.0, 5.0]),
                    Primitive::Sphere {
                        centre: [0.0, 0.0, 0.0],
                        radius: 1.0,
                    },
                ]),
                vec![DVec3::new(5.0, 5.0, 5.0), DVec3::new(0.0, 1.0, 0.0)],
            ),
        ]
    }

    #[test]
    fn ramps_hit_h_min_on_the_primitive_and_h_max_far_away() {
        for (prim, on) in primitives() {
            prim.validate().unwrap();
            let f = ramp(prim.clone(), 0.02, 0.5, 0.3);
            f.validate().unwrap();
            for p in on {
                // Zero up to rounding (the diagonal line's unit direction).
                assert!(prim.distance(p) < 1e-15, "{prim:?} at {p}");
                assert!((f.eval(p) - 0.02).abs() < 1e-15, "{prim:?} at {p}");
            }
            let far = DVec3::new(40.0, -30.0, 50.0);
            assert_eq!(f.eval(far), 0.3, "{prim:?}");
            assert_eq!(f.gradient(far), DVec3::ZERO);
        }
    }

    #[test]
    fn distances_are_one_lipschitz_and_match_closed_forms() {
        let mut rng = Rng(7);
        let s = Primitive::Sphere {
            centre: [0.0; 3],
            radius: 1.0,
        };
        let b = Primitive::Box {
            min: [0.0; 3],
            max: [1.0; 3],
        };
        for _ in 0..500 {
            let p = rng.point(-2.0, 2.0);
            assert!((s.distance(p) - (p.length() - 1.0).abs()).abs() < 1e-15);
            // Box surface distance, written independently.
            let q = p.clamp(DVec3::ZERO, DVec3::ONE);
            let want = if q != p {
                (p - q).length()
            } else {
                p.min_element().min((DVec3::ONE - p).min_element())
            };
            assert!((b.distance(p) - want).abs() < 1e-15);
            for (prim, _) in primitives() {
                let r = rng.point(-0.01, 0.01);
                let (d0, d1) = (prim.distance(p), prim.distance(p + r));
                assert!((d0 - d1).abs() <= r.length() * (1.0 + 1e-12), "{prim:?}");
            }
        }
    }

    /// The bound holds on random pairs of points for each kind of node
    /// (ramps on every primitive, capped and stopped ramps, linear fields,
    /// min, max, scale, affine), is reached by a ramp along its slope, and
    /// is zero where the field is constant.
    #[test]
    fn lipschitz_bound_bounds_the_growth() {
        let mut rng = Rng(11);
        let mut fields: Vec<Field> = primitives()
            .into_iter()
            .map(|(q, _)| ramp(q, 0.02, 0.3, 0.4))
            .collect();
        fields.push(Field::Linear {
            at: [0.0; 3],
            value: 1.0,
            gradient: [0.1, -0.2, 0.05],
        });
        fields.push(Field::Ramp {
            from: Primitive::Point([0.0; 3]),
            h_min: 0.05,
            slope: 0.7,
            h_max: f64::INFINITY,
            d_max: 0.5,
        });
        let (a, b) = (fields[0].clone(), fields[1].clone());
        fields.push(Field::Min(vec![
            a.clone(),
            Field::Scale(2.0, Box::new(b.clone())),
        ]));
        fields.push(Field::Max(vec![a.clone(), Field::Constant(0.1)]));
        fields.push(Field::Affine {
            scale: 3.0,
            offset: -0.01,
            field: Box::new(b),
        });
        for f in &fields {
            let l = f.lipschitz_bound();
            let mut steepest: f64 = 0.0;
            for _ in 0..2000 {
                let p = rng.point(-2.0, 2.0);
                let q = p + rng.point(-0.05, 0.05);
                let slope = (f.eval(p) - f.eval(q)).abs() / (p - q).length();
                assert!(slope <= l * (1.0 + 1e-9) + 1e-12, "{f:?}: {slope} > {l}");
                steepest = steepest.max(slope);
            }
            // A bound, not a loose one: the sampled slopes come near it.
            assert!(steepest > 0.5 * l, "{f:?}: {steepest} for {l}");
        }
        assert_eq!(fields[0].lipschitz_bound(), 0.3);
        assert_eq!(fields[fields.len() - 3].lipschitz_bound(), 0.6);
        assert_eq!(fields[fields.len() - 1].lipschitz_bound(), 3.0 * 0.3);
        let stopped = Field::Ramp {
            from: Primitive::Point([0.0; 3]),
            h_min: 0.05,
            slope: 0.7,
            h_max: f64::INFINITY,
            d_max: 0.0,
        };
        let capped = ramp(Primitive::Point([0.0; 3]), 0.2, 0.7, 0.1);
        for f in [Field::Constant(0.3), stopped, capped] {
            assert_eq!(f.lipschitz_bound(), 0.0, "{f:?}");
        }
        // The paper's three fields: their slopes 0.19, 0.3 * 0.082, 0.9.
        let paper = |ron: &str| Field::from_ron(ron).unwrap().lipschitz_bound();
        assert_eq!(paper(crate::examples::PAPER1_CUBE), 0.19);
        assert!((paper(crate::examples::PAPER2_CYLINDERS) - 0.0246).abs() < 1e-15);
        assert_eq!(paper(crate::examples::PAPER3_INCLUSIONS), 0.9);
    }

    fn check_gradient(f: &Field, p: DVec3) {
        let (h, g) = f.eval_with_gradient(p);
        assert_eq!(h, f.eval(p));
        let e = 1e-6;
        for k in 0..3 {
            let d = DVec3::AXES[k] * e;
            let fd = (f.eval(p + d) - f.eval(p - d)) / (2.0 * e);
            assert!(
                (fd - g[k]).abs() < 1e-6,
                "{f:?} at {p}: d/dx{k} = {fd} vs {}",
                g[k]
            );
        }
    }

    /// True when the field has a kink within `r` of `p` along an axis, so a
    /// central difference there is meaningless.
    fn near_kink(f: &Field, p: DVec3, r: f64) -> bool {
        let g = f.gradient(p);
        (0..3).any(|k| {
            let d = DVec3::AXES[k] * r;
            (f.gradient(p + d) - g).length() > 1e-9 || (f.gradient(p - d) - g).length() > 1e-9
        })
    }

    #[test]
    fn gradients_match_finite_differences() {
        let mut rng = Rng(99);
        let mut fields: Vec<Field> = primitives()
            .into_iter()
            .map(|(p, _)| ramp(p, 0.05, 0.7, 0.6))
            .collect();
        fields.push(Field::Linear {
            at: [1.0, 0.0, 0.0],
            value: 2.0,
            gradient: [0.1, -0.2, 0.3],
        });
        fields.push(Field::Affine {
            scale: 2.0,
            offset: 0.1,
            field: Box::new(Field::Max(vec![fields[0].clone(), fields[5].clone()])),
        });
        fields.push(Field::Scale(3.0, Box::new(Field::Min(fields[1..4].to_vec()))));
        fields.push(Field::Ramp {
            from: Primitive::Point([0.0; 3]),
            h_min: 0.1,
            slope: 0.3,
            h_max: f64::INFINITY,
            d_max: 1.0,
        });
        let mut checked = 0;
        for f in &fields {
            f.validate().unwrap();
            for _ in 0..200 {
                let p = rng.point(-1.5, 1.5);
                if near_kink(f, p, 1e-5) {
                    continue;
                }
                check_gradient(f, p);
                checked += 1;
            }
        }
        assert!(checked > 1500, "only {checked} smooth samples");
    }

    #[test]
    fn ron_round_trips_and_defaults_apply() {
        let f = Field::from_ron("Ramp(from: Plane(point: (0, 0, 0), normal: (0, 0, 1)), h_min: 1, slope: 2)")
            .unwrap();
        assert_eq!(f.eval(DVec3::new(5.0, 5.0, -3.0)), 7.0);
        match &f {
            Field::Ramp { h_max, d_max, .. } => {
                assert_eq!((*h_max, *d_max), (f64::INFINITY, f64::INFINITY));
            }
            _ => unreachable!(),
        }
        let g = Field::Affine {
            scale: 2.0,
            offset: -0.5,
            field: Box::new(Field::Min(vec![
                Field::Constant(3.0),
                ramp(
                    Primitive::Box {
                        min: [0.0; 3],
                        max: [1.0; 3],
                    },
                    0.1,
                    0.2,
                    1.0,
                ),
            ])),
        };
        assert_eq!(Field::from_ron(&g.to_ron()).unwrap(), g);
        assert_eq!(Field::from_ron(&f.to_ron()).unwrap(), f);
    }

    #[test]
    fn invalid_fields_are_errors() {
        for text in [
            "Constant(0)",
            "Constant(-1)",
            "Min([])",
            "Scale(0, Constant(1))",
            "Ramp(from: Point((0, 0, 0)), h_min: 0, slope: 1)",
            "Ramp(from: Point((0, 0, 0)), h_min: 1, slope: -1)",
            "Ramp(from: Line(point: (0, 0, 0), direction: (0, 0, 0)), h_min: 1, slope: 1)",
            "Ramp(from: Sphere(centre: (0, 0, 0), radius: -1), h_min: 1, slope: 1)",
            "Ramp(from: Box(min: (1, 0, 0), max: (0, 1, 1)), h_min: 1, slope: 1)",
            "Ramp(from: Union([]), h_min: 1, slope: 1)",
        ] {
            assert!(
                matches!(Field::from_ron(text), Err(SizingError::InvalidField(_))),
                "{text}"
            );
        }
        assert!(matches!(
            Field::from_ron("Ramp(h_min: 1)"),
            Err(SizingError::Ron(_))
        ));
    }
}
