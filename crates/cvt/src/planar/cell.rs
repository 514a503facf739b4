//! Voronoi cells restricted to the domain and their moments (Du–Wang 2003
//! §3.1–3.2, §4.2 in the plane).
//!
//! A generator's Voronoi cell is the intersection of the half-planes bounded by
//! the perpendicular bisectors between it and its Delaunay neighbours (the
//! Voronoi neighbours are exactly the Delaunay neighbours). Starting from the
//! convex domain polygon and clipping by each such half-plane
//! (Sutherland–Hodgman against one line at a time) gives the cell intersected
//! with the domain exactly, for interior and hull generators alike, with no
//! special case for unbounded cells.
//!
//! Mass, mass centre and the energy `∫ ρ |x - z|²` are integrated over a fan of
//! triangles from the cell's first corner with Radon's 7-point rule, exact for
//! polynomials of degree 5 (so the mass centre is exact for ρ of degree ≤ 4).

use glam::DVec2;

use super::{Density, Error};

/// A convex polygon whose every edge remembers whether it lies on the domain
/// boundary (`true`) or on a Voronoi bisector (`false`): `(corner, tag of the
/// edge from this corner to the next)`.
pub(crate) type TaggedPolygon = Vec<(DVec2, bool)>;

/// Clips `poly` to the half-plane `{ x : n·x <= c }`, writing the result into
/// `out`. New edges along the clipping line are tagged `false` (bisector).
pub(crate) fn clip_half_plane(poly: &TaggedPolygon, n: DVec2, c: f64, out: &mut TaggedPolygon) {
    out.clear();
    let len = poly.len();
    for k in 0..len {
        let (a, tag) = poly[k];
        let b = poly[(k + 1) % len].0;
        let da = n.dot(a) - c;
        let db = n.dot(b) - c;
        let a_in = da <= 0.0;
        let b_in = db <= 0.0;
        if a_in {
            out.push((a, tag));
            if !b_in {
                let t = da / (da - db);
                out.push((a.lerp(b, t), false));
            }
        } else if b_in {
            let t = da / (da - db);
            out.push((a.lerp(b, t), tag));
        }
    }
}

/// The Voronoi cell of `z` among `neighbours`, intersected with the convex
/// polygon `domain` (counter-clockwise). `scratch` is reused storage.
pub(crate) fn restricted_cell(
    domain: &[DVec2],
    z: DVec2,
    neighbours: impl Iterator<Item = DVec2>,
    cell: &mut TaggedPolygon,
    scratch: &mut TaggedPolygon,
) {
    cell.clear();
    cell.extend(domain.iter().map(|&p| (p, true)));
    for q in neighbours {
        // Points closer to z than to q: (x - m)·(q - z) <= 0 with m the midpoint.
        let n = q - z;
        let c = n.dot((q + z) * 0.5);
        clip_half_plane(cell, n, c, scratch);
        std::mem::swap(cell, scratch);
        if cell.is_empty() {
            return;
        }
    }
}

/// Integrals over one cell.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Moments {
    /// `∫ ρ`.
    pub mass: f64,
    /// `∫ ρ x`.
    pub first: DVec2,
    /// `∫ ρ |x - z|²` for the generator `z` passed in.
    pub energy: f64,
}

/// Radon's degree-5 rule on the reference triangle: barycentric `(a, a, 1-2a)`
/// orbits with weights summing to one.
const SQRT15: f64 = 3.872_983_346_207_417;
const A1: f64 = (6.0 - SQRT15) / 21.0;
const A2: f64 = (6.0 + SQRT15) / 21.0;
const W0: f64 = 9.0 / 40.0;
const W1: f64 = (155.0 - SQRT15) / 1200.0;
const W2: f64 = (155.0 + SQRT15) / 1200.0;

/// The 7 quadrature points of triangle `abc` with their weights (summing to 1).
fn radon_points(a: DVec2, b: DVec2, c: DVec2) -> [(DVec2, f64); 7] {
    let bary = |u: f64, v: f64, w: f64| a * u + b * v + c * w;
    let b1 = 1.0 - 2.0 * A1;
    let b2 = 1.0 - 2.0 * A2;
    [
        (bary(1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0), W0),
        (bary(A1, A1, b1), W1),
        (bary(A1, b1, A1), W1),
        (bary(b1, A1, A1), W1),
        (bary(A2, A2, b2), W2),
        (bary(A2, b2, A2), W2),
        (bary(b2, A2, A2), W2),
    ]
}

/// Mass, first moment and energy about `z` of the convex polygon `poly` under
/// `density`. Errors if the density is not finite and positive at a
/// quadrature point.
pub(crate) fn moments<D: Density + ?Sized>(
    poly: &[(DVec2, bool)],
    z: DVec2,
    density: &D,
) -> Result<Moments, Error> {
    let mut m = Moments::default();
    if poly.len() < 3 {
        return Ok(m);
    }
    let p0 = poly[0].0;
    for k in 1..poly.len() - 1 {
        let (p1, p2) = (poly[k].0, poly[k + 1].0);
        let area = 0.5 * (p1 - p0).perp_dot(p2 - p0);
        if area <= 0.0 {
            continue;
        }
        for (x, w) in radon_points(p0, p1, p2) {
            let r = density.rho(x);
            if !(r.is_finite() && r > 0.0) {
                return Err(Error::BadDensity { x: x.x, y: x.y });
            }
            let wr = w * area * r;
            m.mass += wr;
            m.first += wr * x;
            m.energy += wr * x.distance_squared(z);
        }
    }
    Ok(m)
}

/// Whether the cell has a domain-boundary edge longer than `min_len`: the
/// unrestricted Voronoi region extends outside the domain (§3.4, approach 2).
pub(crate) fn reaches_boundary(poly: &[(DVec2, bool)], min_len: f64) -> bool {
    let n = poly.len();
    (0..n).any(|k| poly[k].1 && poly[k].0.distance(poly[(k + 1) % n].0) > min_len)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> Vec<DVec2> {
        vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
        ]
    }

    #[test]
    fn half_plane_clip_keeps_tags() {
        let mut cell = Vec::new();
        let mut scratch = Vec::new();
        // Generator (0.25, 0.5) against a neighbour at (0.75, 0.5): the left half.
        restricted_cell(
            &square(),
            DVec2::new(0.25, 0.5),
            [DVec2::new(0.75, 0.5)].into_iter(),
            &mut cell,
            &mut scratch,
        );
        assert_eq!(cell.len(), 4);
        assert_eq!(cell.iter().filter(|c| !c.1).count(), 1);
        let m = moments(&cell, DVec2::new(0.25, 0.5), &|_: DVec2| 1.0).unwrap();
        assert!((m.mass - 0.5).abs() < 1e-14);
        assert!((m.first / m.mass - DVec2::new(0.25, 0.5)).length() < 1e-14);
        // ∫ over [0, .5]×[0, 1] of (x - .25)² + (y - .5)² = (1/48 + 1/12) / 2.
        assert!((m.energy - (0.5 / 48.0 + 0.5 / 12.0)).abs() < 1e-14);
        assert!(reaches_boundary(&cell, 1e-9));
    }

    #[test]
    fn quadrature_is_exact_for_degree_four_density() {
        let poly: Vec<(DVec2, bool)> = square().into_iter().map(|p| (p, true)).collect();
        let m = moments(&poly, DVec2::ZERO, &|p: DVec2| 1.0 + p.x.powi(4)).unwrap();
        // ∫ (1 + x⁴) = 6/5; ∫ x (1 + x⁴) = 1/2 + 1/6.
        assert!((m.mass - 1.2).abs() < 1e-14);
        assert!((m.first.x - (0.5 + 1.0 / 6.0)).abs() < 1e-14);
        assert!(matches!(
            moments(&poly, DVec2::ZERO, &|_: DVec2| -1.0),
            Err(Error::BadDensity { .. })
        ));
    }
}
