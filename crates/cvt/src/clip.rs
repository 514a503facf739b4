//! Exact restriction of a Voronoi sub-tetrahedron to a region of the mesh:
//! `S ∩ R = ∪_{T ⊂ R} S ∩ T`, each `S ∩ T` computed by clipping `S` against
//! the four face planes of `T` (Sutherland–Hodgman on a tetrahedron soup:
//! a tetrahedron cut by a plane leaves a tetrahedron or a prism, split into
//! three), the tetrahedra `T` reached by a flood fill from the tetrahedron
//! `S` was built from, crossing every face beyond which `S` extends. This is
//! the restricted Voronoi cell used by the [`crate::Restriction::Clip`]
//! option; it is exact up to the floating-point rounding of the
//! constructions (plane offsets, edge–plane intersection points).

use crate::cell::RegionSel;
use crate::quad::{Integrand, Moments};
use cvdt_tetmesh::{TetId, TetMesh, FACE_VERTS};
use glam::{DVec3, DVec4};

/// A tetrahedron with the density at its vertices (`w`), interpolated
/// linearly by clipping.
pub(crate) type RhoTet = [DVec4; 4];

/// Positions and densities of a [`RhoTet`].
#[inline]
pub(crate) fn split(t: &RhoTet) -> ([DVec3; 4], [f64; 4]) {
    (t.map(|p| p.truncate()), t.map(|p| p.w))
}

/// Flood fills larger than this many tetrahedra are cut short (never seen
/// on sane meshes; reported through [`crate::IterationRecord::clip_overflows`]).
const MAX_FLOOD: usize = 4096;

/// Reusable buffers for [`integrate_clipped`].
#[derive(Debug, Default)]
pub(crate) struct ClipScratch {
    soup: Vec<RhoTet>,
    next: Vec<RhoTet>,
    visited: Vec<TetId>,
    /// `mark[t] == stamp`: `t` is in `visited` (a flood fill reaches
    /// thousands of tetrahedra around a sliver's far circumcentres, where
    /// a scan of `visited` made each fill quadratic).
    mark: Vec<u32>,
    stamp: u32,
}

impl ClipScratch {
    /// Start a flood fill in a mesh of `slots` tetrahedron slots: no
    /// tetrahedron visited.
    fn start(&mut self, slots: usize) {
        if self.mark.len() < slots {
            self.mark.resize(slots, 0);
        }
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.mark.fill(0);
            self.stamp = 1;
        }
        self.visited.clear();
    }

    /// Whether `t` was visited in this fill; marks it.
    fn seen(&mut self, t: TetId) -> bool {
        let m = &mut self.mark[t.idx()];
        let was = *m == self.stamp;
        *m = self.stamp;
        was
    }
}

/// Keep the part of every tetrahedron of `soup` where `n·x + off >= 0`
/// (the densities interpolated along the cut edges).
pub(crate) fn clip_soup(soup: &[RhoTet], n: DVec3, off: f64, out: &mut Vec<RhoTet>) {
    out.clear();
    for t in soup {
        let d = t.map(|p| n.dot(p.truncate()) + off);
        let inside = d.iter().filter(|&&x| x >= 0.0).count();
        match inside {
            0 => {}
            4 => out.push(*t),
            _ => {
                let (mut ins, mut outs) = ([0usize; 4], [0usize; 4]);
                let (mut ni, mut no) = (0, 0);
                for k in 0..4 {
                    if d[k] >= 0.0 {
                        ins[ni] = k;
                        ni += 1;
                    } else {
                        outs[no] = k;
                        no += 1;
                    }
                }
                let x = |i: usize, o: usize| t[i] + (t[o] - t[i]) * (d[i] / (d[i] - d[o]));
                match ni {
                    1 => {
                        let a = ins[0];
                        out.push([t[a], x(a, outs[0]), x(a, outs[1]), x(a, outs[2])]);
                    }
                    3 => {
                        let o = outs[0];
                        let (a, b, c) = (ins[0], ins[1], ins[2]);
                        prism([t[a], t[b], t[c]], [x(a, o), x(b, o), x(c, o)], out);
                    }
                    _ => {
                        let (a, b) = (ins[0], ins[1]);
                        let (c, e) = (outs[0], outs[1]);
                        prism([t[a], x(a, c), x(a, e)], [t[b], x(b, c), x(b, e)], out);
                    }
                }
            }
        }
    }
}

/// The prism with triangles `p` and `q` (edges `p[k] q[k]`) as three tetrahedra.
fn prism(p: [DVec4; 3], q: [DVec4; 3], out: &mut Vec<RhoTet>) {
    out.push([p[0], p[1], p[2], q[0]]);
    out.push([p[1], p[2], q[0], q[1]]);
    out.push([p[2], q[0], q[1], q[2]]);
}

fn volume(t: &RhoTet) -> f64 {
    let [a, b, c, d] = t.map(|p| p.truncate());
    ((b - a).cross(c - a).dot(d - a) / 6.0).abs()
}

/// Inward plane of face `i` of the finite tetrahedron `t`: `n·x + off > 0`
/// on the side of vertex `i`.
#[inline]
fn face_plane(mesh: &TetMesh, t: TetId, i: usize) -> (DVec3, f64) {
    let v = mesh.tet(t);
    let f = FACE_VERTS[i];
    let a = mesh.point(v[f[0]]);
    let n = (mesh.point(v[f[1]]) - a).cross(mesh.point(v[f[2]]) - a);
    (n, -n.dot(a))
}

/// Add `sign` times the integrals over `s ∩ R` (R: the tetrahedra whose
/// region `region` holds), flooding from `start`, the tetrahedron `s` was
/// built from, across the faces beyond which `s` extends, from every
/// tetrahedron that meets `s` in positive volume. Those tetrahedra form a
/// face-connected set (a subdivision of the convex `s ∩ hull`); when
/// `start` meets `s` only in a point or a face, the flood restarts from
/// `star`, the tetrahedra around the sub-tetrahedron's vertex, one of which
/// meets it in positive volume. Returns false when the flood was cut short
/// at [`MAX_FLOOD`].
pub(crate) fn integrate_clipped(
    mesh: &TetMesh,
    s: RhoTet,
    sign: f64,
    start: TetId,
    star: &[TetId],
    region: RegionSel,
    f: &mut Integrand<'_>,
    acc: &mut Moments,
    scratch: &mut ClipScratch,
) -> bool {
    scratch.start(mesh.num_tet_slots());
    scratch.seen(start);
    scratch.visited.push(start);
    let sp = s.map(|p| p.truncate());
    let lo = sp[0].min(sp[1]).min(sp[2]).min(sp[3]);
    let hi = sp[0].max(sp[1]).max(sp[2]).max(sp[3]);
    let mut k = 0;
    while k < scratch.visited.len() {
        let t = scratch.visited[k];
        k += 1;
        if mesh.is_hull(t) {
            continue;
        }
        let p = mesh.tet(t).map(|v| mesh.point(v));
        if k > 1
            && (p[0].min(p[1]).min(p[2]).min(p[3]).cmpgt(hi).any()
                || p[0].max(p[1]).max(p[2]).max(p[3]).cmplt(lo).any())
        {
            continue;
        }
        if k > 1 && !region.holds(mesh.region(t)) {
            // Outside the region, `t` only leads to region tetrahedra
            // beyond it: cross every face `s` reaches past, without
            // clipping `s` to find whether it meets `t` at all (crossing
            // more faces than needed only visits more tetrahedra; the box
            // test above keeps the fill near `s`).
            for i in 0..4 {
                let (n, off) = face_plane(mesh, t, i);
                if sp.iter().any(|&p| n.dot(p) + off < 0.0) {
                    let n = mesh.adj(t, i).tet();
                    if !scratch.seen(n) {
                        if scratch.visited.len() >= MAX_FLOOD {
                            return false;
                        }
                        scratch.visited.push(n);
                    }
                }
            }
            continue;
        }
        scratch.soup.clear();
        scratch.soup.push(s);
        let mut beyond = [false; 4];
        for i in 0..4 {
            let (n, off) = face_plane(mesh, t, i);
            beyond[i] = sp.iter().any(|&p| n.dot(p) + off < 0.0);
            if beyond[i] {
                clip_soup(&scratch.soup, n, off, &mut scratch.next);
                std::mem::swap(&mut scratch.soup, &mut scratch.next);
                if scratch.soup.is_empty() {
                    break;
                }
            }
        }
        let kept: f64 = scratch.soup.iter().map(volume).sum();
        if k == 1 && kept <= 1e-9 * volume(&s) {
            // `start` meets `s` in (numerically) no volume: restart from
            // the star, and never expand from a mere contact.
            for &t in star {
                if !scratch.seen(t) {
                    scratch.visited.push(t);
                }
            }
        }
        if kept <= 0.0 {
            continue;
        }
        if region.holds(mesh.region(t)) {
            for piece in &scratch.soup {
                let (p, r) = split(piece);
                f.add_linear(p, r, sign, acc);
            }
        }
        for i in 0..4 {
            if !beyond[i] {
                continue;
            }
            let n = mesh.adj(t, i).tet();
            if !scratch.seen(n) {
                if scratch.visited.len() >= MAX_FLOOD {
                    return false;
                }
                scratch.visited.push(n);
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use cvdt_sizing::SizingField;

    fn vol(t: &RhoTet) -> f64 {
        volume(t)
    }

    /// The flood fill reaches every region tetrahedron a sub-tetrahedron
    /// meets, also those it reaches only across tetrahedra of another
    /// region (crossed without clipping): in a unit cube whose slab
    /// `0.4 < x < 0.6` is a second region, large sub-tetrahedra started in
    /// the first region on one side and reaching past the slab get the
    /// volume and first moment of their clipping against every tetrahedron
    /// of the first region, brute force.
    #[test]
    fn flood_fill_crosses_other_regions() {
        let (mut mesh, _) = crate::cell::unit_cube_mesh(400, 21, 0.01);
        let tets: Vec<TetId> = mesh.finite_tets().collect();
        for &t in &tets {
            let c = mesh.tet(t).map(|v| mesh.point(v)).iter().sum::<DVec3>() / 4.0;
            mesh.set_region(t, if (0.4..0.6).contains(&c.x) { 2 } else { 1 });
        }
        let sizing = SizingField::Constant(1.0);
        let mut rng = cvdt_test_support::SplitMix64::new(5);
        let mut u = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        let (mut sc, mut soup, mut next) = (ClipScratch::default(), Vec::new(), Vec::new());
        let mut crossing = 0;
        for _ in 0..60 {
            // A first-region tetrahedron left of the slab, and a
            // sub-tetrahedron from its centroid reaching past the slab.
            let start = tets[(u() * tets.len() as f64) as usize % tets.len()];
            let p = mesh.tet(start).map(|v| mesh.point(v));
            let c = p.iter().sum::<DVec3>() / 4.0;
            if mesh.region(start) != 1 || c.x > 0.35 {
                continue;
            }
            let far = |u: &mut dyn FnMut() -> f64| DVec3::new(0.65 + 0.3 * u(), u(), u());
            let s: RhoTet =
                [c, far(&mut u), far(&mut u), DVec3::new(c.x + 0.1 * u(), u(), u())].map(|q| q.extend(1.0));
            if volume(&s) < 1e-4 {
                continue;
            }
            let mut f = Integrand {
                sizing: &sizing,
                exponent: 5.0,
                z: c,
                hint: TetId::NONE,
            };
            let mut got = Moments::default();
            let star: Vec<TetId> = vec![start];
            assert!(integrate_clipped(
                &mesh,
                s,
                1.0,
                start,
                &star,
                RegionSel::One(1),
                &mut f,
                &mut got,
                &mut sc
            ));
            let (mut want, mut beyond) = (Moments::default(), 0.0);
            for &t in tets.iter().filter(|&&t| mesh.region(t) == 1) {
                soup.clear();
                soup.push(s);
                for i in 0..4 {
                    let (n, off) = face_plane(&mesh, t, i);
                    clip_soup(&soup, n, off, &mut next);
                    std::mem::swap(&mut soup, &mut next);
                }
                let right = mesh.tet(t).iter().all(|&w| mesh.point(w).x > 0.5);
                for piece in &soup {
                    let (q, r) = split(piece);
                    f.add_linear(q, r, 1.0, &mut want);
                    beyond += if right { volume(piece) } else { 0.0 };
                }
            }
            let v = volume(&s);
            assert!((got.volume - want.volume).abs() < 1e-9 * v, "{got:?} {want:?}");
            assert!((got.first - want.first).length() < 1e-9 * v, "{got:?} {want:?}");
            // The fill had to cross the slab: part of the result is beyond.
            crossing += usize::from(beyond > 0.01 * v);
        }
        assert!(crossing > 10, "{crossing}");
    }

    #[test]
    fn plane_cuts_keep_the_exact_volume() {
        let t = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z].map(|p| p.extend(0.0));
        let mut out = Vec::new();
        // x >= 0.5 keeps the corner tet scaled by 1/2: volume 1/48.
        clip_soup(&[t], DVec3::X, -0.5, &mut out);
        let v: f64 = out.iter().map(vol).sum();
        assert!((v - 1.0 / 48.0).abs() < 1e-15, "{v}");
        // x <= 0.5 keeps the rest.
        clip_soup(&[t], -DVec3::X, 0.5, &mut out);
        let v: f64 = out.iter().map(vol).sum();
        assert!((v - (1.0 / 6.0 - 1.0 / 48.0)).abs() < 1e-15, "{v}");
        // x + y <= 0.5: two vertices beyond, the wedge case.
        clip_soup(&[t], -DVec3::new(1.0, 1.0, 0.0), 0.5, &mut out);
        let v: f64 = out.iter().map(vol).sum();
        // Volume where x + y = s <= 1/2: ∫_0^{1/2} s (1 - s) ds = 1/12.
        assert!((v - (1.0 / 6.0 - 1.0 / 12.0)).abs() < 1e-15, "{v}");
    }
}
