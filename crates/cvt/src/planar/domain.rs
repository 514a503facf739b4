//! The planar meshing domain: a strictly convex polygon (Du–Wang 2003 §3.3, the
//! square of Figure 1 and any convex polygon), with the boundary operations the
//! Lloyd iteration needs: containment, distance and nearest-point projection
//! onto the boundary (§3.4, approach 2), and evenly spaced boundary samples for
//! the fixed-boundary approach (§3.4, approach 1).
//!
//! Convexity and containment are combinatorial decisions and go through the
//! exact `orient2d` of `cvdt-predicates`; distances and projections are
//! floating-point constructions.

use cvdt_predicates::{orient2d, Sign};
use glam::DVec2;

use super::Error;

/// A strictly convex polygon, stored counter-clockwise.
///
/// **Invariant:** at least three vertices, all finite, every consecutive
/// triple turns strictly counter-clockwise (so no repeated or collinear
/// vertices), and the polygon winds once.
#[derive(Clone, Debug, PartialEq)]
pub struct Domain {
    verts: Vec<DVec2>,
    area: f64,
}

fn p2(p: DVec2) -> [f64; 2] {
    [p.x, p.y]
}

impl Domain {
    /// Builds a domain from the polygon's corners, in either orientation.
    ///
    /// Errors with [`Error::BadDomain`] if there are fewer than three corners,
    /// a coordinate is not finite, or the polygon is not strictly convex.
    pub fn new(mut vertices: Vec<DVec2>) -> Result<Self, Error> {
        let n = vertices.len();
        if n < 3 {
            return Err(Error::BadDomain("fewer than three corners"));
        }
        if vertices.iter().any(|p| !p.is_finite()) {
            return Err(Error::BadDomain("a corner coordinate is not finite"));
        }
        let signed: f64 = (0..n)
            .map(|i| vertices[i].perp_dot(vertices[(i + 1) % n]))
            .sum::<f64>()
            * 0.5;
        if signed < 0.0 {
            vertices.reverse();
        }
        for i in 0..n {
            let (a, b, c) = (vertices[i], vertices[(i + 1) % n], vertices[(i + 2) % n]);
            if orient2d(&p2(a), &p2(b), &p2(c)) != Sign::Positive {
                return Err(Error::BadDomain(
                    "polygon is not strictly convex (collinear, repeated or reflex corner)",
                ));
            }
        }
        // Strict left turns everywhere plus a total turning of one revolution:
        // the exterior angles of a simple convex polygon sum to 2π.
        let turning: f64 = (0..n)
            .map(|i| {
                let e0 = vertices[(i + 1) % n] - vertices[i];
                let e1 = vertices[(i + 2) % n] - vertices[(i + 1) % n];
                e0.perp_dot(e1).atan2(e0.dot(e1))
            })
            .sum();
        if (turning - std::f64::consts::TAU).abs() > 1e-6 {
            return Err(Error::BadDomain("polygon winds more than once"));
        }
        Ok(Domain {
            verts: vertices,
            area: signed.abs(),
        })
    }

    /// The unit square `[0, 1]²`.
    pub fn unit_square() -> Self {
        Domain::new(vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
        ])
        .expect("the unit square is convex")
    }

    /// The corners, counter-clockwise.
    pub fn vertices(&self) -> &[DVec2] {
        &self.verts
    }

    /// The enclosed area.
    pub fn area(&self) -> f64 {
        self.area
    }

    /// The axis-aligned bounding box `(min, max)`.
    pub fn bounding_box(&self) -> (DVec2, DVec2) {
        let mut lo = self.verts[0];
        let mut hi = self.verts[0];
        for &p in &self.verts {
            lo = lo.min(p);
            hi = hi.max(p);
        }
        (lo, hi)
    }

    /// Edge `i`, from corner `i` to corner `i + 1`.
    pub fn edge(&self, i: usize) -> (DVec2, DVec2) {
        (self.verts[i], self.verts[(i + 1) % self.verts.len()])
    }

    /// Whether `p` lies in the closed polygon (exact).
    pub fn contains(&self, p: DVec2) -> bool {
        (0..self.verts.len()).all(|i| {
            let (a, b) = self.edge(i);
            orient2d(&p2(a), &p2(b), &p2(p)) != Sign::Negative
        })
    }

    /// Whether `p` lies in the closed polygon or within `1e-12` of the
    /// bounding-box diagonal outside it: the round-off of points constructed on
    /// the boundary (projections, [`Domain::boundary_points`]).
    pub fn admits(&self, p: DVec2) -> bool {
        let (lo, hi) = self.bounding_box();
        p.is_finite() && (self.contains(p) || self.distance_to_boundary(p) <= 1e-12 * lo.distance(hi))
    }

    /// Nearest point to `p` on edge `i`, and its distance.
    fn nearest_on_edge(&self, i: usize, p: DVec2) -> (DVec2, f64) {
        let (a, b) = self.edge(i);
        let ab = b - a;
        let t = ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
        let q = a + t * ab;
        (q, q.distance(p))
    }

    /// Whether `a`, `b` and `c` all lie within `tol` of one edge (so a
    /// triangle on them is a sliver along the boundary, not part of the domain).
    pub fn along_one_edge(&self, [a, b, c]: [DVec2; 3], tol: f64) -> bool {
        (0..self.verts.len()).any(|i| [a, b, c].iter().all(|&p| self.nearest_on_edge(i, p).1 <= tol))
    }

    /// Distance from `p` to the boundary polygon.
    pub fn distance_to_boundary(&self, p: DVec2) -> f64 {
        (0..self.verts.len())
            .map(|i| self.nearest_on_edge(i, p).1)
            .fold(f64::INFINITY, f64::min)
    }

    /// The nearest point of the boundary to `p` (the first edge wins ties).
    ///
    /// For a fixed cell the quadrature energy is `M |z - c|² + const` with `c`
    /// the mass centre, so this projection is the exact minimiser of the cell's
    /// energy over generators constrained to the boundary (§3.2, step 2).
    pub fn project_to_boundary(&self, p: DVec2) -> DVec2 {
        let mut best = (p, f64::INFINITY);
        for i in 0..self.verts.len() {
            let cand = self.nearest_on_edge(i, p);
            if cand.1 < best.1 {
                best = cand;
            }
        }
        best.0
    }

    /// Points on the boundary: every corner, and on each edge the fewest evenly
    /// spaced interior points that keep the spacing at most `spacing`. Corners
    /// come first (in corner order), then the edge points edge by edge.
    ///
    /// Use them as the prescribed fixed generators of
    /// [`BoundaryMode::Fixed`](super::BoundaryMode::Fixed) (§3.4, approach 1).
    pub fn boundary_points(&self, spacing: f64) -> Vec<DVec2> {
        let mut out = self.verts.clone();
        if !(spacing.is_finite() && spacing > 0.0) {
            return out;
        }
        for i in 0..self.verts.len() {
            let (a, b) = self.edge(i);
            let segments = (a.distance(b) / spacing).ceil().max(1.0) as usize;
            for k in 1..segments {
                out.push(a.lerp(b, k as f64 / segments as f64));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_non_convex_and_normalises_orientation() {
        let cw = Domain::new(vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(0.0, 1.0),
            DVec2::new(1.0, 0.0),
        ])
        .unwrap();
        let v = cw.vertices();
        assert_eq!(orient2d(&p2(v[0]), &p2(v[1]), &p2(v[2])), Sign::Positive);
        assert!((cw.area() - 0.5).abs() < 1e-15);
        let collinear = Domain::new(vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(0.5, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(0.0, 1.0),
        ]);
        assert!(matches!(collinear, Err(Error::BadDomain(_))));
        let reflex = Domain::new(vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(0.3, 0.3),
            DVec2::new(0.0, 1.0),
        ]);
        assert!(matches!(reflex, Err(Error::BadDomain(_))));
    }

    #[test]
    fn projection_and_samples() {
        let d = Domain::unit_square();
        assert_eq!(d.project_to_boundary(DVec2::new(0.3, 0.1)), DVec2::new(0.3, 0.0));
        assert!((d.distance_to_boundary(DVec2::new(0.5, 0.4)) - 0.4).abs() < 1e-15);
        assert!(d.contains(DVec2::new(1.0, 0.5)));
        assert!(!d.contains(DVec2::new(1.0 + 1e-16 * 4.0, 0.5)));
        assert_eq!(d.boundary_points(0.25).len(), 16);
    }
}
