//! Quadrature over tetrahedra for the Lloyd mass centres (Du–Wang 2003
//! §4.2: "numerical integration together with linear interpolation for the
//! sizing field values of quadrature points").
//!
//! The density `rho = H^-exponent` is evaluated at the vertices of each
//! sub-tetrahedron (the dual points of the mesh, shared by many cells and
//! computed once per iteration, see [`crate::cell`]) and interpolated
//! linearly; mass, first moment and the second moment `∫ rho |x - z|^2` of
//! that interpolant are integrated in closed form, exactly
//! ([`Integrand::add_linear`]). So they are exact for a constant or linear
//! density. The symmetric 4-point Gauss rule (Keast 1986, rule 2, `H` at the
//! quadrature points) is kept as the test reference.

use cvdt_sizing::{density, SizingField};
use cvdt_tetmesh::TetId;
use glam::DVec3;

#[cfg(test)]
/// Barycentric weight of the near vertex in Keast's 4-point rule:
/// `(5 + 3 sqrt 5) / 20`.
const A: f64 = 0.585_410_196_624_968_5;
#[cfg(test)]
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
    /// The density at `x` (walking the sizing field from the hint).
    #[inline]
    pub fn rho(&mut self, x: DVec3) -> f64 {
        density(self.sizing.eval_hinted(x, &mut self.hint), self.exponent)
    }

    /// Add `sign` times the integrals over the tetrahedron `p` of the
    /// density interpolated linearly from its values `r` at the vertices
    /// (closed form, exact for a linear density: `∫ λ_i λ_j = V (1 + δ_ij)
    /// / 20` and `∫ λ_i λ_j λ_k = V (1 + δ_ij + δ_jk + δ_ik + 2 δ_ij δ_jk)
    /// / 120`). The signed volume is taken as `|vol|`; the orientation is
    /// in `sign`.
    #[inline]
    pub fn add_linear(&self, p: [DVec3; 4], r: [f64; 4], sign: f64, acc: &mut Moments) {
        let vol = ((p[1] - p[0]).cross(p[2] - p[0]).dot(p[3] - p[0]) / 6.0).abs();
        if vol == 0.0 {
            return;
        }
        let w = sign * vol;
        let rs = r[0] + r[1] + r[2] + r[3];
        let xs = p[0] + p[1] + p[2] + p[3];
        let rx = r[0] * p[0] + r[1] * p[1] + r[2] * p[2] + r[3] * p[3];
        let y = p.map(|q| q - self.z);
        let ys = y[0] + y[1] + y[2] + y[3];
        let (mut ry, mut yy, mut ryy) = (0.0, 0.0, 0.0);
        for k in 0..4 {
            ry += r[k] * y[k].dot(ys);
            let l2 = y[k].length_squared();
            yy += l2;
            ryy += r[k] * l2;
        }
        acc.mass += w * rs * 0.25;
        acc.first += (w / 20.0) * (rs * xs + rx);
        acc.energy += (w / 120.0) * (rs * ys.length_squared() + 2.0 * ry + rs * yy + 2.0 * ryy);
        acc.volume += w;
    }

    /// [`Integrand::add_linear`] for a tetrahedron with a vertex at the
    /// generator `z`, the others at `z + y[k]` (`yy[k] = |y[k]|^2`), with
    /// the densities `r` (at `z` first) and the signed volume `w` (the
    /// sign times `|vol|`). The Figure 2 sub-tetrahedra all start at `z`, and
    /// the cell loop has their edge vectors and squared lengths at hand:
    /// measured from `z` the moment terms of the vertex at `z` vanish, and
    /// `∫ rho x = ∫ rho (x - z) + z ∫ rho`.
    #[inline]
    pub fn add_at_z(&self, y: [DVec3; 3], yy: [f64; 3], r: [f64; 4], w: f64, acc: &mut Moments) {
        let rs = r[0] + r[1] + r[2] + r[3];
        let ys = y[0] + y[1] + y[2];
        let ry = r[1] * y[0] + r[2] * y[1] + r[3] * y[2];
        let mass = w * rs * 0.25;
        acc.mass += mass;
        acc.first += (w / 20.0) * (rs * ys + ry) + mass * self.z;
        let yys = yy[0] + yy[1] + yy[2];
        let ryy = r[1] * yy[0] + r[2] * yy[1] + r[3] * yy[2];
        acc.energy += (w / 120.0) * (rs * ys.length_squared() + 2.0 * ry.dot(ys) + rs * yys + 2.0 * ryy);
        acc.volume += w;
    }

    /// Add `sign` times the integrals over the tetrahedron `p` by Keast's
    /// 4-point rule with `H` evaluated at the quadrature points (the
    /// reference for [`Integrand::add_linear`]).
    #[cfg(test)]
    pub fn add_tet(&mut self, p: [DVec3; 4], sign: f64, acc: &mut Moments) {
        let vol = ((p[1] - p[0]).cross(p[2] - p[0]).dot(p[3] - p[0]) / 6.0).abs();
        if vol == 0.0 {
            return;
        }
        let s = p[0] + p[1] + p[2] + p[3];
        let w = sign * vol * 0.25;
        for k in 0..4 {
            let x = B * s + (A - B) * p[k];
            let rho = self.rho(x);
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
        let mut l = Moments::default();
        f.add_linear([DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z], [1.0; 4], 1.0, &mut l);
        assert!((l.mass - 1.0 / 6.0).abs() < 1e-15);
        assert!((l.first.x - 1.0 / 24.0).abs() < 1e-15);
        assert!((l.energy - 3.0 / 60.0).abs() < 1e-15);
    }

    /// Linear density `rho = x` on the unit corner tetrahedron:
    /// `∫ x^a y^b z^c = a! b! c! / (a + b + c + 3)!`.
    #[test]
    fn closed_form_is_exact_for_linear_density() {
        let sizing = SizingField::Constant(1.0);
        let f = Integrand {
            sizing: &sizing,
            exponent: 5.0,
            z: DVec3::ZERO,
            hint: TetId::NONE,
        };
        let mut m = Moments::default();
        f.add_linear(
            [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z],
            [0.0, 1.0, 0.0, 0.0],
            1.0,
            &mut m,
        );
        assert!((m.mass - 1.0 / 24.0).abs() < 1e-15);
        assert!((m.first - DVec3::new(1.0 / 60.0, 1.0 / 120.0, 1.0 / 120.0)).length() < 1e-15);
        // ∫ x (x² + y² + z²) = 1/120 + 2/360.
        assert!(
            (m.energy - (1.0 / 120.0 + 2.0 / 360.0)).abs() < 1e-15,
            "{}",
            m.energy
        );
    }

    /// The sub-tetrahedron form equals the general one, on random
    /// tetrahedra with a vertex at a random generator and random densities.
    #[test]
    fn add_at_z_agrees_with_add_linear() {
        let sizing = SizingField::Constant(1.0);
        let pts = cvdt_test_support::random_points(400, 11, DVec3::splat(-1.0), DVec3::ONE);
        let dens = cvdt_test_support::random_points(400, 12, DVec3::splat(0.5), DVec3::splat(2.0));
        for (c, d) in pts.chunks_exact(4).zip(dens.chunks_exact(2)) {
            let f = Integrand {
                sizing: &sizing,
                exponent: 5.0,
                z: c[0],
                hint: TetId::NONE,
            };
            let r = [d[0].x, d[0].y, d[0].z, d[1].x];
            let sign = if d[1].y > 1.25 { 1.0 } else { -1.0 };
            let (mut a, mut b) = (Moments::default(), Moments::default());
            f.add_linear([c[0], c[1], c[2], c[3]], r, sign, &mut a);
            let y = [c[1] - c[0], c[2] - c[0], c[3] - c[0]];
            let vol = (y[0].cross(y[1]).dot(y[2]) / 6.0).abs();
            f.add_at_z(y, y.map(|q| q.length_squared()), r, sign * vol, &mut b);
            let scale = a.mass.abs().max(1e-3);
            assert!((a.mass - b.mass).abs() <= 1e-13 * scale);
            assert!((a.first - b.first).length() <= 1e-13 * scale);
            assert!((a.energy - b.energy).abs() <= 1e-13 * scale);
            assert_eq!(a.volume, b.volume);
        }
    }

    /// With a constant density both rules are exact: they agree on random
    /// tetrahedra and generators.
    #[test]
    fn closed_form_agrees_with_keast_for_constant_density() {
        let sizing = SizingField::Constant(0.7);
        let pts = cvdt_test_support::random_points(400, 3, DVec3::splat(-1.0), DVec3::ONE);
        for c in pts.chunks_exact(5) {
            let p = [c[0], c[1], c[2], c[3]];
            let mut f = Integrand {
                sizing: &sizing,
                exponent: 5.0,
                z: c[4],
                hint: TetId::NONE,
            };
            let (mut a, mut b) = (Moments::default(), Moments::default());
            f.add_tet(p, -1.0, &mut a);
            let r = f.rho(p[0]);
            f.add_linear(p, [r; 4], -1.0, &mut b);
            let scale = a.mass.abs().max(1.0);
            assert!((a.mass - b.mass).abs() <= 1e-12 * scale);
            assert!((a.first - b.first).length() <= 1e-12 * scale);
            assert!((a.energy - b.energy).abs() <= 1e-12 * scale);
        }
    }
}
