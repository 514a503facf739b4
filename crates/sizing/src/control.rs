//! The control space of Du–Wang 2003 §2.1: sizes `H_B` given at the vertices
//! of the boundary tetrahedralization, interpolated linearly (barycentric
//! coordinates) inside each tetrahedron.
//!
//! Point location is `cvdt_delaunay3d::locate` (a stochastic visibility walk
//! with exact `orient3d`, Devillers–Pion–Teillaud 2002) started from the
//! caller's hint or, without one, from a coarse grid of start tetrahedra
//! (jump-and-walk, Mücke–Saias–Zhu 1996). Outside the convex hull the value
//! is clamped to the nearest hull face: starting from the hull face that
//! sees the point, a descent over neighbouring hull faces (those sharing a
//! vertex) moves to a closer face until none is closer, which on a convex
//! hull is the global nearest point; `H` is the triangle's linear
//! interpolant there.

use cvdt_delaunay3d::{locate, Location};
use cvdt_tetmesh::{TetFace, TetId, TetMesh, VertId, FACE_VERTS};
use glam::DVec3;

use crate::interp::closest_point_on_triangle;
use crate::SizingError;

/// Linear interpolation of per-vertex sizes over a tetrahedral mesh closed
/// by the vertex at infinity (every live tetrahedron has four neighbours).
///
/// Evaluation takes `&self` and a caller-owned hint, so one control space
/// serves any number of threads.
#[derive(Clone, Debug)]
pub struct ControlSpace {
    mesh: TetMesh,
    values: Vec<f64>,
    grid: StartGrid,
}

/// Start tetrahedra on a coarse uniform grid over the mesh's bounding box.
#[derive(Clone, Debug)]
struct StartGrid {
    lo: DVec3,
    /// Cells per unit length along each axis.
    scale: DVec3,
    n: [usize; 3],
    tets: Vec<TetId>,
    fallback: TetId,
}

impl StartGrid {
    fn build(mesh: &TetMesh) -> StartGrid {
        let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        let mut count = 0usize;
        let mut fallback = TetId::NONE;
        for t in mesh.finite_tets() {
            if fallback == TetId::NONE {
                fallback = t;
            }
            count += 1;
            for v in mesh.tet(t) {
                let p = mesh.point(v);
                lo = lo.min(p);
                hi = hi.max(p);
            }
        }
        let side = ((count as f64 / 4.0).cbrt().round() as usize).clamp(1, 64);
        let ext = (hi - lo).max(DVec3::splat(f64::MIN_POSITIVE));
        let scale = DVec3::splat(side as f64) / ext;
        let mut grid = StartGrid {
            lo,
            scale,
            n: [side; 3],
            tets: vec![TetId::NONE; side * side * side],
            fallback,
        };
        for t in mesh.finite_tets() {
            let c = mesh.tet(t).iter().map(|&v| mesh.point(v)).sum::<DVec3>() / 4.0;
            let k = grid.cell(c);
            if grid.tets[k] == TetId::NONE {
                grid.tets[k] = t;
            }
        }
        grid
    }

    fn cell(&self, p: DVec3) -> usize {
        let r = (p - self.lo) * self.scale;
        let c = |k: usize| (r[k].max(0.0) as usize).min(self.n[k] - 1);
        c(0) + self.n[0] * (c(1) + self.n[1] * c(2))
    }

    fn start(&self, p: DVec3) -> TetId {
        match self.tets[self.cell(p)] {
            TetId::NONE => self.fallback,
            t => t,
        }
    }
}

impl ControlSpace {
    /// A control space over `mesh` with one size per point.
    ///
    /// Errors: `values.len() != mesh.num_points()`; a vertex of a live
    /// tetrahedron whose size is not finite and positive; no finite
    /// tetrahedron; a live tetrahedron with a missing neighbour (the mesh
    /// must be closed by the vertex at infinity, as delaunay3d builds it).
    pub fn new(mesh: TetMesh, values: Vec<f64>) -> Result<ControlSpace, SizingError> {
        if values.len() != mesh.num_points() {
            return Err(SizingError::ValueCount {
                expected: mesh.num_points(),
                got: values.len(),
            });
        }
        if mesh.finite_tets().next().is_none() {
            return Err(SizingError::NoTetrahedra);
        }
        for t in mesh.live_tets() {
            if (0..4).any(|i| mesh.adj(t, i) == TetFace::NONE) {
                return Err(SizingError::NotClosed { tet: t.0 });
            }
            for v in mesh.tet(t) {
                if v.is_infinite() {
                    continue;
                }
                let h = values[v.idx()];
                if !(h.is_finite() && h > 0.0) {
                    return Err(SizingError::BadValue {
                        vertex: v.0,
                        value: h,
                    });
                }
            }
        }
        let grid = StartGrid::build(&mesh);
        Ok(ControlSpace { mesh, values, grid })
    }

    /// A control space whose vertex sizes are sampled from `h` (e.g. an
    /// analytic [`Field`](crate::Field)).
    pub fn sample(mesh: TetMesh, h: impl Fn(DVec3) -> f64) -> Result<ControlSpace, SizingError> {
        let values = mesh.points().iter().map(|&p| h(p)).collect();
        ControlSpace::new(mesh, values)
    }

    /// The interpolation mesh.
    pub fn mesh(&self) -> &TetMesh {
        &self.mesh
    }

    /// The per-vertex sizes.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Give back the mesh and the sizes.
    pub fn into_parts(self) -> (TetMesh, Vec<f64>) {
        (self.mesh, self.values)
    }

    /// `H(p)`, locating from the start grid.
    pub fn eval(&self, p: DVec3) -> f64 {
        let mut hint = TetId::NONE;
        self.eval_hinted(p, &mut hint)
    }

    /// `H(p)`, locating from `hint` (any id; [`TetId::NONE`] or a stale id
    /// falls back to the start grid) and leaving there the tetrahedron found,
    /// so that the next nearby query walks a few steps only.
    pub fn eval_hinted(&self, p: DVec3, hint: &mut TetId) -> f64 {
        self.eval_impl(p, hint, false).0
    }

    /// `H(p)` and its gradient: constant in each tetrahedron; outside, the
    /// gradient of the clamped value (along the nearest hull face or edge,
    /// zero at a hull vertex).
    pub fn eval_with_gradient(&self, p: DVec3, hint: &mut TetId) -> (f64, DVec3) {
        self.eval_impl(p, hint, true)
    }

    fn eval_impl(&self, p: DVec3, hint: &mut TetId, want_grad: bool) -> (f64, DVec3) {
        if !p.is_finite() {
            return (f64::NAN, DVec3::NAN);
        }
        let m = &self.mesh;
        let start = if hint.idx() < m.num_tet_slots() && m.is_live(*hint) {
            *hint
        } else {
            self.grid.start(p)
        };
        match locate(m, p, start) {
            Location::Inside(t) => {
                *hint = t;
                self.in_tet(t, p, want_grad)
            }
            Location::Outside(h) => {
                let (t, hg) = self.clamp_outside(h, p);
                *hint = t;
                hg
            }
        }
    }

    fn corners(&self, t: TetId) -> ([DVec3; 4], [f64; 4]) {
        let v = self.mesh.tet(t);
        (v.map(|w| self.mesh.point(w)), v.map(|w| self.values[w.idx()]))
    }

    /// Barycentric interpolation in finite tetrahedron `t`.
    fn in_tet(&self, t: TetId, p: DVec3, want_grad: bool) -> (f64, DVec3) {
        let ([a, b, c, d], h) = self.corners(t);
        let (ab, ac, ad, ap) = (b - a, c - a, d - a, p - a);
        let nb = ac.cross(ad);
        let nc = ad.cross(ab);
        let nd = ab.cross(ac);
        let vol6 = ab.dot(nb);
        let (lo, hi) = (
            h[0].min(h[1]).min(h[2]).min(h[3]),
            h[0].max(h[1]).max(h[2]).max(h[3]),
        );
        let scale = ab.length().max(ac.length()).max(ad.length());
        if vol6.is_nan() || vol6 <= 1e-12 * scale * scale * scale {
            // Nearly flat in floating point: interpolate on the nearest face.
            let mut best = (f64::INFINITY, 0.0, DVec3::ZERO);
            let pts = [a, b, c, d];
            for f in FACE_VERTS {
                let tri = f.map(|k| pts[k]);
                let (q, w) = closest_point_on_triangle(p, tri);
                let dist = (q - p).length_squared();
                if dist < best.0 {
                    let x = w[0] * h[f[0]] + w[1] * h[f[1]] + w[2] * h[f[2]];
                    let g = if want_grad {
                        triangle_gradient(tri, f.map(|k| h[k]))
                    } else {
                        DVec3::ZERO
                    };
                    best = (dist, x, g);
                }
            }
            return (best.1.clamp(lo, hi), best.2);
        }
        let lb = ap.dot(nb) / vol6;
        let lc = ap.dot(nc) / vol6;
        let ld = ap.dot(nd) / vol6;
        let la = 1.0 - lb - lc - ld;
        let x = la * h[0] + lb * h[1] + lc * h[2] + ld * h[3];
        let g = if want_grad {
            ((h[1] - h[0]) * nb + (h[2] - h[0]) * nc + (h[3] - h[0]) * nd) / vol6
        } else {
            DVec3::ZERO
        };
        (x.clamp(lo, hi), g)
    }

    /// The finite face of hull tetrahedron `h` and its sizes.
    fn hull_face(&self, h: TetId) -> ([DVec3; 3], [f64; 3]) {
        let v = self.mesh.tet(h);
        let k = v.iter().position(|w| w.is_infinite()).unwrap_or(3);
        let f = FACE_VERTS[k].map(|i| v[i]);
        (f.map(|w| self.mesh.point(w)), f.map(|w| self.values[w.idx()]))
    }

    /// Clamp to the nearest hull face, starting at hull tetrahedron `h`;
    /// returns the hull tetrahedron reached and `(H, gradient)`.
    fn clamp_outside(&self, h: TetId, p: DVec3) -> (TetId, (f64, DVec3)) {
        let m = &self.mesh;
        if h == TetId::NONE || !m.is_hull(h) {
            // No hull (cannot happen for a closed mesh with a finite tet).
            let t = self.grid.fallback;
            return (t, self.in_tet(t, p, true));
        }
        let dist = |g: TetId| {
            let (tri, _) = self.hull_face(g);
            (closest_point_on_triangle(p, tri).0 - p).length_squared()
        };
        let mut cur = h;
        let mut best = dist(cur);
        let mut ring = Vec::new();
        // Each step strictly decreases the distance, so no face repeats.
        for _ in 0..m.num_tet_slots() {
            let mut next = None;
            for v in m.tet(cur) {
                if v.is_infinite() {
                    continue;
                }
                m.edge_ring(cur, v, VertId::INFINITE, &mut ring);
                for &g in &ring {
                    if g != cur && m.is_hull(g) {
                        let d = dist(g);
                        if d < best {
                            best = d;
                            next = Some(g);
                        }
                    }
                }
            }
            match next {
                Some(g) => cur = g,
                None => break,
            }
        }
        let (tri, hs) = self.hull_face(cur);
        let (_, w) = closest_point_on_triangle(p, tri);
        let x = w[0] * hs[0] + w[1] * hs[1] + w[2] * hs[2];
        let x = x.clamp(hs[0].min(hs[1]).min(hs[2]), hs[0].max(hs[1]).max(hs[2]));
        let zeros = w.iter().filter(|&&b| b == 0.0).count();
        let g = match zeros {
            0 => triangle_gradient(tri, hs),
            1 => {
                // On an edge: the variation along it.
                let k = w.iter().position(|&b| b == 0.0).unwrap_or(0);
                let (i, j) = ((k + 1) % 3, (k + 2) % 3);
                let e = tri[j] - tri[i];
                let l2 = e.length_squared();
                if l2 > 0.0 {
                    (hs[j] - hs[i]) / l2 * e
                } else {
                    DVec3::ZERO
                }
            }
            _ => DVec3::ZERO,
        };
        (cur, (x, g))
    }
}

/// Gradient (in the triangle's plane) of the linear interpolant of `h` on
/// `[a, b, c]`: `∇λ_a = n × (c - b) / |n|²` etc., `n = (b - a) × (c - a)`.
fn triangle_gradient([a, b, c]: [DVec3; 3], h: [f64; 3]) -> DVec3 {
    let n = (b - a).cross(c - a);
    let n2 = n.length_squared();
    if n2.is_nan() || n2 <= 0.0 {
        return DVec3::ZERO;
    }
    (h[0] * n.cross(c - b) + h[1] * n.cross(a - c) + h[2] * n.cross(b - a)) / n2
}

#[cfg(test)]
mod tests;
