//! Gradation limiting of any sizing field: `H_g = min(H, E)`, where `E` is
//! the largest function below `H` whose growth is at most `g` per unit
//! length, `E(x) = min_y (H(y) + g |x - y|)`.
//!
//! A size that grows faster than about 0.3-0.5 per unit length cannot be
//! met by well-shaped tetrahedra: between a fine surface and a coarse
//! interior the elements stretch. Limiting the growth lowers `H` only where
//! it rises too fast (a cone of slope `g` around every fine place), so the
//! mesh gets finer exactly there.
//!
//! `E` is computed once, on a regular grid over the domain's bounding box
//! (spacing `max(h_min / 2, extent / 126)`, `h_min` the smallest size
//! at the samples and on a 33³ probe lattice): the grid nodes start at `H`, the corners of the cells holding the
//! `samples` (the surface points, where the fine sizes usually are) at the
//! exact cones `H(s) + g |node - s|`, and sweeps over the 26-neighbour
//! stencil (steps of length 1, √2 and √3 cells, so the bound holds along
//! every step) lower each node to `min(E(node), E(nb) + g |node - nb|)`
//! until nothing changes. Between nodes `E` is interpolated trilinearly, and
//! the field is `min(H(x), E(x))`: never above `H`, equal to it where `H`
//! already grows slowly enough. Growth along a grid path is at most `g`;
//! the chamfer paths overestimate Euclidean distances by at most about 6%,
//! and trilinear interpolation can steepen diagonal slopes, so the measured
//! bound is about `1.13 g` (tested on paper case 3). Within a grid cell of
//! the places where `H` is smallest, `H` varies on a scale finer than the
//! grid and keeps its own slope there (`min` with `H` keeps `H_g <= H`).

use crate::{SizingError, SizingField};
use cvdt_tetmesh::TetId;
use glam::DVec3;

/// Nodes per axis at most (the grid holds at most this cubed values).
const MAX_NODES_PER_AXIS: usize = 129;

/// A sizing field with its growth limited to `g` per unit length.
#[derive(Clone)]
pub struct Graded {
    base: SizingField,
    g: f64,
    lo: DVec3,
    cell: f64,
    dims: [usize; 3],
    /// `E` at the nodes, x fastest.
    values: Vec<f64>,
}

impl std::fmt::Debug for Graded {
    /// The bound, the grid and the base field, not the grid's values.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Graded")
            .field("g", &self.g)
            .field("lo", &self.lo)
            .field("cell", &self.cell)
            .field("dims", &self.dims)
            .field("base", &self.base)
            .finish_non_exhaustive()
    }
}

impl Graded {
    /// Limit the growth of `base` to `g` per unit length over the box
    /// `[lo, hi]` (outside it the grid's nearest value is used), with the
    /// sizes at `samples` entering exactly. `g` must be finite and > 0.
    ///
    /// Cost: one evaluation of `base` per grid node, per sample and per
    /// node of a 33³ probe lattice, then a few sweeps of 26 updates per
    /// node (at most 129³ nodes, about 17 MB). Grid nodes where `base` is
    /// not a positive number (outside the domain, e.g. a linear field that
    /// is positive only over it) start infinite and take their value from
    /// their neighbours.
    pub fn new(
        base: SizingField,
        g: f64,
        lo: DVec3,
        hi: DVec3,
        samples: &[DVec3],
    ) -> Result<Graded, SizingError> {
        if !(g.is_finite() && g > 0.0) {
            return Err(SizingError::BadGradation(g));
        }
        if !(lo.is_finite() && hi.is_finite() && hi.cmpge(lo).all()) {
            return Err(SizingError::InvalidField(format!(
                "gradation box {lo} .. {hi} is not a finite box"
            )));
        }
        let sample_h: Vec<f64> = samples.iter().map(|&s| base.eval(s)).collect();
        if let Some(i) = sample_h.iter().position(|h| !(h.is_finite() && *h > 0.0)) {
            return Err(SizingError::BadValue {
                vertex: i as u32,
                value: sample_h[i],
            });
        }
        let extent = (hi - lo).max_element();
        // The smallest size: at the samples and on a coarse probe lattice
        // (a minimum away from the samples, such as a ramp from an interior
        // point, sets the grid spacing too).
        let probe = 32;
        let mut h_min = sample_h.iter().copied().fold(f64::INFINITY, f64::min);
        for k in 0..=probe {
            for j in 0..=probe {
                for i in 0..=probe {
                    let t = DVec3::new(i as f64, j as f64, k as f64) / probe as f64;
                    let h = base.eval(lo + t * (hi - lo));
                    if h.is_finite() && h > 0.0 {
                        h_min = h_min.min(h);
                    }
                }
            }
        }
        let cell = (0.5 * h_min)
            .max(extent / (MAX_NODES_PER_AXIS - 3) as f64)
            .max(f64::MIN_POSITIVE);
        // One cell of margin around the box.
        let lo = lo - DVec3::splat(cell);
        let span = (hi + DVec3::splat(cell)) - lo;
        let dims = [0, 1, 2].map(|k| ((span[k] / cell).ceil() as usize + 1).clamp(2, MAX_NODES_PER_AXIS));
        let node = |i: usize, j: usize, k: usize| lo + DVec3::new(i as f64, j as f64, k as f64) * cell;
        let idx = |i: usize, j: usize, k: usize| i + dims[0] * (j + dims[1] * k);
        let mut values = vec![0.0; dims[0] * dims[1] * dims[2]];
        for k in 0..dims[2] {
            for j in 0..dims[1] {
                for i in 0..dims[0] {
                    values[idx(i, j, k)] = base.eval(node(i, j, k));
                }
            }
        }
        for h in values.iter_mut() {
            if !(h.is_finite() && *h > 0.0) {
                *h = f64::INFINITY;
            }
        }
        // Exact cones from the samples at the corners of their cells.
        for (&s, &h) in samples.iter().zip(&sample_h) {
            let c = ((s - lo) / cell).floor();
            for dk in 0..2 {
                for dj in 0..2 {
                    for di in 0..2 {
                        let (i, j, k) = (c.x as i64 + di, c.y as i64 + dj, c.z as i64 + dk);
                        if i < 0 || j < 0 || k < 0 {
                            continue;
                        }
                        let (i, j, k) = (i as usize, j as usize, k as usize);
                        if i >= dims[0] || j >= dims[1] || k >= dims[2] {
                            continue;
                        }
                        let e = &mut values[idx(i, j, k)];
                        *e = e.min(h + g * (node(i, j, k) - s).length());
                    }
                }
            }
        }
        sweep(&mut values, dims, g * cell);
        Ok(Graded {
            base,
            g,
            lo,
            cell,
            dims,
            values,
        })
    }

    /// The growth bound `g`.
    pub fn gradation(&self) -> f64 {
        self.g
    }

    /// The field being limited.
    pub fn base(&self) -> &SizingField {
        &self.base
    }

    /// `E(p)` by trilinear interpolation (clamped to the grid), with its
    /// gradient.
    fn envelope(&self, p: DVec3) -> (f64, DVec3) {
        let d = self.dims;
        let t = (p - self.lo) / self.cell;
        let mut base = [0usize; 3];
        let mut f = [0.0f64; 3];
        let mut inside = [true; 3];
        for k in 0..3 {
            let x = t[k].clamp(0.0, (d[k] - 1) as f64);
            inside[k] = x == t[k];
            let b = (x.floor() as usize).min(d[k] - 2);
            base[k] = b;
            f[k] = x - b as f64;
        }
        let at = |i: usize, j: usize, k: usize| {
            self.values[base[0] + i + d[0] * (base[1] + j + d[1] * (base[2] + k))]
        };
        let c: [[[f64; 2]; 2]; 2] =
            std::array::from_fn(|k| std::array::from_fn(|j| std::array::from_fn(|i| at(i, j, k))));
        let lerp = |a: f64, b: f64, s: f64| a + s * (b - a);
        let [fx, fy, fz] = f;
        let x00 = lerp(c[0][0][0], c[0][0][1], fx);
        let x10 = lerp(c[0][1][0], c[0][1][1], fx);
        let x01 = lerp(c[1][0][0], c[1][0][1], fx);
        let x11 = lerp(c[1][1][0], c[1][1][1], fx);
        let y0 = lerp(x00, x10, fy);
        let y1 = lerp(x01, x11, fy);
        let value = lerp(y0, y1, fz);
        let dx = lerp(
            lerp(c[0][0][1] - c[0][0][0], c[0][1][1] - c[0][1][0], fy),
            lerp(c[1][0][1] - c[1][0][0], c[1][1][1] - c[1][1][0], fy),
            fz,
        );
        let dy = lerp(x10 - x00, x11 - x01, fz);
        let dz = y1 - y0;
        // Clamped along an axis, the value is constant along it.
        let zero = |inside: bool, g: f64| if inside { g } else { 0.0 };
        let grad = DVec3::new(zero(inside[0], dx), zero(inside[1], dy), zero(inside[2], dz));
        (value, grad / self.cell)
    }

    /// `H_g(p) = min(H(p), E(p))`.
    pub fn eval_hinted(&self, p: DVec3, hint: &mut TetId) -> f64 {
        self.base.eval_hinted(p, hint).min(self.envelope(p).0)
    }

    /// `H_g(p)` and its gradient (of whichever of `H` and `E` is smaller).
    pub fn eval_with_gradient(&self, p: DVec3, hint: &mut TetId) -> (f64, DVec3) {
        let (h, dh) = self.base.eval_with_gradient(p, hint);
        let (e, de) = self.envelope(p);
        if h <= e {
            (h, dh)
        } else {
            (e, de)
        }
    }
}

/// Lower every node to `min(E(node), E(nb) + step · |offset|)` over its 26
/// neighbours (`step` = g times the cell size), sweeping forwards and
/// backwards until a pair of sweeps changes nothing. Each forward sweep
/// settles every chain that runs in increasing index order, each backward
/// one the decreasing chains; a chain that changes direction settles in
/// later sweeps, so the number of sweeps is small and bounded by the
/// grid's size.
fn sweep(values: &mut [f64], dims: [usize; 3], step: f64) {
    let [nx, ny, nz] = dims;
    let mut offsets = Vec::with_capacity(26);
    for dk in -1i64..=1 {
        for dj in -1i64..=1 {
            for di in -1i64..=1 {
                if (di, dj, dk) != (0, 0, 0) {
                    let len = ((di * di + dj * dj + dk * dk) as f64).sqrt();
                    offsets.push((di, dj, dk, step * len));
                }
            }
        }
    }
    let relax = |values: &mut [f64], i: usize, j: usize, k: usize| -> bool {
        let here = i + nx * (j + ny * k);
        let mut best = values[here];
        for &(di, dj, dk, w) in &offsets {
            let (a, b, c) = (i as i64 + di, j as i64 + dj, k as i64 + dk);
            if a < 0 || b < 0 || c < 0 || a >= nx as i64 || b >= ny as i64 || c >= nz as i64 {
                continue;
            }
            let v = values[a as usize + nx * (b as usize + ny * c as usize)] + w;
            if v < best {
                best = v;
            }
        }
        if best < values[here] {
            values[here] = best;
            true
        } else {
            false
        }
    };
    loop {
        let mut changed = false;
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    changed |= relax(values, i, j, k);
                }
            }
        }
        for k in (0..nz).rev() {
            for j in (0..ny).rev() {
                for i in (0..nx).rev() {
                    changed |= relax(values, i, j, k);
                }
            }
        }
        if !changed {
            break;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{examples, Field};

    fn xorshift(seed: u64) -> impl FnMut() -> f64 {
        let mut s = seed;
        move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    fn sphere_centres() -> [DVec3; 9] {
        let mut c = [DVec3::splat(0.5); 9];
        for (n, x) in c.iter_mut().skip(1).enumerate() {
            *x = DVec3::new(
                [0.25, 0.75][n & 1],
                [0.25, 0.75][(n >> 1) & 1],
                [0.25, 0.75][n >> 2],
            );
        }
        c
    }

    /// Points on the nine spheres of paper case 3 (the fine sizes).
    fn sphere_samples() -> Vec<DVec3> {
        let centres = [0.25, 0.75]
            .iter()
            .flat_map(|&a| [0.25, 0.75].map(move |b| (a, b)))
            .flat_map(|(a, b)| [0.25, 0.75].map(move |c| DVec3::new(a, b, c)))
            .chain([DVec3::splat(0.5)]);
        let mut r = xorshift(7);
        centres
            .flat_map(|c| {
                (0..300)
                    .map(|_| {
                        let d = DVec3::new(r() - 0.5, r() - 0.5, r() - 0.5).normalize();
                        c + 0.08 * d
                    })
                    .collect::<Vec<_>>()
            })
            .collect()
    }

    fn paper3_graded(g: f64) -> (SizingField, Graded) {
        let base = SizingField::from(Field::from_ron(examples::PAPER3_INCLUSIONS).unwrap());
        let graded = Graded::new(base.clone(), g, DVec3::ZERO, DVec3::ONE, &sphere_samples()).unwrap();
        (base, graded)
    }

    #[test]
    fn never_above_the_field_and_equal_where_it_grows_slowly() {
        let (base, graded) = paper3_graded(0.3);
        let mut r = xorshift(3);
        let mut hint = TetId::NONE;
        for _ in 0..2000 {
            let p = DVec3::new(r(), r(), r());
            assert!(graded.eval_hinted(p, &mut hint) <= base.eval(p));
        }
        // A field growing at 0.2 is left alone by a bound of 0.3.
        let slow = SizingField::from(Field::Linear {
            at: [0.0; 3],
            value: 0.05,
            gradient: [0.2, 0.0, 0.0],
        });
        let same = Graded::new(slow.clone(), 0.3, DVec3::ZERO, DVec3::ONE, &[DVec3::ZERO]).unwrap();
        for _ in 0..500 {
            let p = DVec3::new(r(), r(), r());
            let (a, b) = (same.eval_hinted(p, &mut hint), slow.eval(p));
            assert!((a - b).abs() <= 1e-12, "{p}: {a} vs {b}");
        }
    }

    #[test]
    fn growth_is_limited_to_about_g() {
        for g in [0.2, 0.4] {
            let (base, graded) = paper3_graded(g);
            let mut r = xorshift(11);
            let mut hint = TetId::NONE;
            let (mut worst_graded, mut worst_base) = (0.0f64, 0.0f64);
            for _ in 0..20000 {
                let p = DVec3::new(r(), r(), r());
                let dir = DVec3::new(r() - 0.5, r() - 0.5, r() - 0.5).normalize();
                let q = p + (0.005 + 0.05 * r()) * dir;
                let d = (q - p).length();
                let slope = (graded.eval_hinted(q, &mut hint) - graded.eval_hinted(p, &mut hint)).abs() / d;
                // Within two grid cells (0.02) of a sphere the field's own
                // minimum is finer than the grid and keeps its slope.
                let dist = |x: DVec3| {
                    sphere_centres()
                        .into_iter()
                        .map(|c| ((x - c).length() - 0.08).abs())
                        .fold(f64::INFINITY, f64::min)
                };
                if dist(p).min(dist(q)) > 0.02 {
                    worst_graded = worst_graded.max(slope);
                }
                worst_base = worst_base.max((base.eval(q) - base.eval(p)).abs() / d);
            }
            assert!(worst_base > 0.8, "the test field grows at 0.9: {worst_base}");
            eprintln!("g = {g}: largest slope {worst_graded:.3} (field: {worst_base:.3})");
            assert!(worst_graded <= 1.15 * g, "g = {g}: measured slope {worst_graded}");
        }
    }

    #[test]
    fn inside_an_inclusion_the_size_follows_the_cone_from_its_surface() {
        // Paper 3's field rises to 0.092 at a sphere's centre; limited to 0.3
        // it is at most 0.02 + 0.3 · 0.08 = 0.044 there.
        let (base, graded) = paper3_graded(0.3);
        let c = DVec3::splat(0.5);
        let mut hint = TetId::NONE;
        assert!(base.eval(c) > 0.09);
        let h = graded.eval_hinted(c, &mut hint);
        assert!((0.03..=0.044 * 1.06).contains(&h), "{h}");
    }

    /// A field positive over the domain but not over its whole bounding
    /// box (a linear ramp, negative at one corner) is graded, not refused.
    #[test]
    fn a_field_negative_outside_the_domain_is_graded() {
        let base = SizingField::from(Field::Linear {
            at: [0.0; 3],
            value: 0.14,
            gradient: [0.05, 0.05, 0.05],
        });
        let samples: Vec<DVec3> = (0..50)
            .map(|k| DVec3::new(0.5 + 0.01 * k as f64, 0.2, 0.3))
            .collect();
        let graded = Graded::new(base.clone(), 0.3, DVec3::splat(-1.5), DVec3::splat(1.5), &samples).unwrap();
        let mut hint = TetId::NONE;
        for &p in &samples {
            let (g, b) = (graded.eval_hinted(p, &mut hint), base.eval(p));
            assert!(g > 0.0 && g <= b, "{p}: {g} vs {b}");
        }
    }

    #[test]
    fn bad_bounds_are_refused() {
        let base = SizingField::Constant(0.1);
        for g in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                Graded::new(base.clone(), g, DVec3::ZERO, DVec3::ONE, &[]),
                Err(SizingError::BadGradation(_))
            ));
        }
        assert!(Graded::new(base, 0.3, DVec3::ONE, DVec3::ZERO, &[]).is_err());
    }
}
