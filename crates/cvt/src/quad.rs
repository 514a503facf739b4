//! Quadrature over tetrahedra for the Lloyd mass centres (Du–Wang 2003
//! §4.2: "numerical integration together with linear interpolation for the
//! sizing field values of quadrature points").
//!
//! The rule is the symmetric 4-point Gauss rule on the tetrahedron (Keast
//! 1986, rule 2; exact for polynomials of degree 2), with `H` evaluated at
//! the four quadrature points and `rho = H^-exponent`. With a constant
//! density, mass, first moment and the second moment `∫ rho |x - z|^2` are
//! therefore exact.

use cvdt_sizing::{density, SizingField};
use cvdt_tetmesh::TetId;
use glam::DVec3;

/// Barycentric weight of the near vertex in Keast's 4-point rule:
/// `(5 + 3 sqrt 5) / 20`.
const A: f64 = 0.585_410_196_624_968_5;
/// The other three barycentric weights: `(5 - sqrt 5) / 20`.
const B: f64 = 0.138_196_601_125_010_5;

/// Integrals of the density over a set: mass `∫ rho`, first moment
/// `∫ rho x` and the energy `∫ rho |x - z|^2` about the generator `z`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Moments {
    /// `∫ rho`.
    pub mass: f64,
    /// `∫ rho x`.
    pub first: DVec3,
    /// `∫ rho |x - z|^2` about the cell's generator.
    pub energy: f64,
    /// Plain volume `∫ 1` (for partition checks).
    pub volume: f64,
}

impl Moments {
    /// Add `w` times `other`.
    #[inline]
    pub fn add_scaled(&mut self, other: &Moments, w: f64) {
        self.mass += w * other.mass;
        self.first += w * other.first;
        self.energy += w * other.energy;
        self.volume += w * other.volume;
    }

    /// The mass centre `∫ rho x / ∫ rho`, or `None` for a (numerically) empty set.
    pub fn centroid(&self) -> Option<DVec3> {
        (self.mass > 0.0 && self.mass.is_finite()).then(|| self.first / self.mass)
    }
}

/// What the integrand needs: the sizing field, the density exponent and the
/// generator the energy is measured from.
pub(crate) struct Integrand<'a> {
    pub sizing: &'a SizingField,
    pub exponent: f64,
    pub z: DVec3,
    /// Walk hint of the sizing field; reset per cell so results do not
    /// depend on the order cells are computed in.
    pub hint: TetId,
}

impl Integrand<'_> {
    /// Add `sign` times the integrals over the tetrahedron `p` (its signed
    /// volume is taken as `|vol|`; the orientation is in `sign`).
    #[inline]
    pub fn add_tet(&mut self, p: [DVec3; 4], sign: f64, acc: &mut Moments) {
        let vol = ((p[1] - p[0]).cross(p[2] - p[0]).dot(p[3] - p[0]) / 6.0).abs();
        if vol == 0.0 {
            return;
        }
        let s = p[0] + p[1] + p[2] + p[3];
        let w = sign * vol * 0.25;
        for k in 0..4 {
            let x = B * s + (A - B) * p[k];
            let h = self.sizing.eval_hinted(x, &mut self.hint);
            let rho = density(h, self.exponent);
            acc.mass += w * rho;
            acc.first += (w * rho) * x;
            acc.energy += w * rho * (x - self.z).length_squared();
        }
        acc.volume += sign * vol;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_sum_to_one() {
        assert!((A + 3.0 * B - 1.0).abs() < 1e-15);
    }

    #[test]
    fn exact_second_moment_of_unit_tet() {
        // ∫ over the unit corner tet of x^2 = 1/60; volume 1/6; ∫x = 1/24.
        let sizing = SizingField::Constant(1.0);
        let mut f = Integrand {
            sizing: &sizing,
            exponent: 5.0,
            z: DVec3::ZERO,
            hint: TetId::NONE,
        };
        let mut m = Moments::default();
        f.add_tet([DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z], 1.0, &mut m);
        assert!((m.mass - 1.0 / 6.0).abs() < 1e-15);
        assert!((m.first.x - 1.0 / 24.0).abs() < 1e-15);
        assert!((m.energy - 3.0 / 60.0).abs() < 1e-15);
    }
}
