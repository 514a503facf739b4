//! Voronoi cell moments (Du–Wang 2003 §4.2, Figure 2): the Voronoi cell of
//! a vertex `v` is decomposed, through the dual of the Delaunay mesh, into
//! signed tetrahedra `(v, m_vw, c_f, c_t)` — for every finite tetrahedron
//! `t` around `v`, every edge `vw` of `t` and both faces `f` of `t` through
//! `vw`: the vertex, the edge midpoint, the face circumcentre (the dual
//! point of the face's Voronoi edge) and the tetrahedron circumcentre (a
//! Voronoi vertex). The sign is the parity of the local permutation
//! `(v, w, a, b)` (`f = vwa`) times the orientation of the sub-tetrahedron,
//! so that circumcentres outside their tetrahedra are handled exactly: as
//! chains, the signed sub-tetrahedra sum to the Voronoi cell. Hull
//! tetrahedra are skipped: their (unbounded) pieces lie beyond the hull
//! face, outside every region.
//!
//! The restriction to the vertex's region `R` ([`Restriction`]):
//! * [`Restriction::PaperRule`]: a sub-tetrahedron is dropped when its face
//!   circumcentre or its tetrahedron circumcentre lies outside `R` (in a
//!   tetrahedron of another region, or outside the hull); the vertex and
//!   the edge midpoint are always in `R`. This is the paper's heuristic
//!   ("if any vertex of some tetrahedron is outside the given domain, the
//!   contribution of this vertex is deleted"): parts of cells beyond the
//!   boundary are kept when both circumcentres are inside, and parts inside
//!   are lost when one is outside, so the cells do not tile the domain.
//! * [`Restriction::Clip`]: the exact restricted cell `V ∩ R`, each signed
//!   sub-tetrahedron `S` replaced by `S ∩ R`.
//!
//! Both rules decide, cheapest test first, whether `S` lies in `R`:
//! 1. both circumcentres lie in the closed tetrahedron `S` was built from
//!    (then `S` is inside it);
//! 2. every vertex of `S` is closer to the vertex than a lower bound of the
//!    vertex's clearance, the distance to the nearest face of `R`'s
//!    boundary: the distance to the nearest plane of the star's link faces
//!    when the whole star is in `R`, and where a sub-tetrahedron reaches
//!    past that, a grid search of the boundary faces
//!    ([`crate::boundary::BoundaryIndex`]) out to the farthest such one
//!    ([`star_clearance`]);
//! 3. `S` meets no boundary face (separating-axis tests): a connected set
//!    holding a point of `R` and no boundary point lies in `R`.
//!
//! A sub-tetrahedron lying in a tetrahedron outside `R` (test 1's points in
//! it) is dropped. For a vertex on the domain's outer boundary (a fixed
//! vertex's cell, restricted to the whole domain with Clip) the clearance
//! is zero, so tests 2–3 give way to its umbrella ([`crate::umbrella`]):
//! within the distance of the nearest boundary face not through `z`, and
//! beyond it when no such face meets the interior of `S`, `R ∩ S` is `S`
//! within the cone of the boundary faces at `z`.
//!
//! Otherwise, when every boundary face `S` meets lies in one plane (exact
//! plane ids), `R ∩ S` is the part of `S` on the region's side of that plane
//! (the side of the vertex, or for a vertex on the boundary the side of its
//! region tetrahedron): Clip clips `S` by the plane, PaperRule tests the
//! circumcentres' sides with exact `orient3d`. In the remaining cases
//! PaperRule locates the circumcentres (exact walk from the tetrahedron);
//! Clip keeps or drops `S` whole, by the region of its centroid, when no
//! boundary face meets its interior, and otherwise clips `S` against every
//! region tetrahedron it meets ([`crate::clip`]). Tests 1–3 and the
//! interior tests are floating point; they choose between computations of
//! the same integral, so a wrong answer costs a rounding error of the order
//! of the sub-tetrahedron's volume times `1e-13`.
//!
//! The identity "cells tile space" needs the mesh to be Delaunay; in a
//! constrained Delaunay mesh that is not Delaunay across some constrained
//! faces the decomposition is the dual of the mesh, not a true Voronoi
//! cell, near those faces.

use crate::boundary::{BoundaryIndex, Crossing};
use crate::clip::clip_soup;
use crate::clip::{integrate_clipped, split, ClipScratch, RhoTet};
use crate::quad::{Integrand, Moments};
use crate::umbrella::{integrate_in_cone, star_cones, ConeScratch, Shape};
use crate::Restriction;
use cvdt_delaunay3d::{locate, Location};
use cvdt_predicates::{orient3d, Sign};
use cvdt_sizing::SizingField;
use cvdt_tetmesh::{TetId, TetMesh, VertId, EXTERIOR, FACE_VERTS};
use glam::DVec3;
use rayon::prelude::*;
use std::sync::OnceLock;

/// Per-tetrahedron dual geometry, computed once per iteration.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct TetDual {
    /// Circumcentre.
    cc: DVec3,
    /// Circumcentre of face `l` (opposite local vertex `l`).
    fcc: [DVec3; 4],
    /// Bit `l`: `fcc[l]` lies in the closed tetrahedron; bit 4: `cc` does
    /// (floating-point test against the face planes).
    inside: u8,
}

/// `a.map(f)` for three elements, written out: the array `map` closures of
/// the hot loops below stayed out of line (a call per element).
#[inline(always)]
fn map3<T: Copy, U>(a: [T; 3], f: impl Fn(T) -> U) -> [U; 3] {
    [f(a[0]), f(a[1]), f(a[2])]
}

/// `std::array::from_fn(f)` for three elements, written out ([`map3`]).
#[inline(always)]
fn from3<U>(f: impl Fn(usize) -> U) -> [U; 3] {
    [f(0), f(1), f(2)]
}

/// `a.map(f)` for four elements, written out ([`map3`]).
#[inline(always)]
fn map4<T: Copy, U>(a: [T; 4], f: impl Fn(T) -> U) -> [U; 4] {
    [f(a[0]), f(a[1]), f(a[2]), f(a[3])]
}

/// Circumcentre of the triangle `abc`.
pub(crate) fn tri_circumcentre(a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    let u = b - a;
    let v = c - a;
    let n = u.cross(v);
    a + (u.length_squared() * v.cross(n) + v.length_squared() * n.cross(u)) / (2.0 * n.length_squared())
}

/// Circumcentre of the tetrahedron `abcd`.
pub(crate) fn tet_circumcentre(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> DVec3 {
    let u = b - a;
    let v = c - a;
    let w = d - a;
    let num =
        u.length_squared() * v.cross(w) + v.length_squared() * w.cross(u) + w.length_squared() * u.cross(v);
    a + num / (2.0 * u.dot(v.cross(w)))
}

fn located_region(mesh: &TetMesh, p: DVec3, hint: TetId) -> u32 {
    if !p.is_finite() {
        return EXTERIOR;
    }
    match locate(mesh, p, hint) {
        Location::Inside(t) => mesh.region(t),
        Location::Outside(_) => EXTERIOR,
    }
}

fn tet_dual(mesh: &TetMesh, t: TetId, domain_only: bool) -> TetDual {
    let mut d = TetDual::default();
    if !mesh.is_live(t) || mesh.is_hull(t) || (domain_only && mesh.region(t) == EXTERIOR) {
        return d;
    }
    let v = mesh.tet(t);
    let p = map4(v, |w| mesh.point(w));
    d.cc = tet_circumcentre(p[0], p[1], p[2], p[3]);
    for l in 0..4 {
        // Canonical vertex order (by id) so both tetrahedra sharing the
        // face compute the bit-identical point.
        let mut f = map3(FACE_VERTS[l], |k| v[k]);
        f.sort_unstable();
        d.fcc[l] = tri_circumcentre(mesh.point(f[0]), mesh.point(f[1]), mesh.point(f[2]));
    }
    // Inward face planes; a point is inside when on the inner side of all.
    let planes = map4(FACE_VERTS, |f| {
        let n = (p[f[1]] - p[f[0]]).cross(p[f[2]] - p[f[0]]);
        (n, n.dot(p[f[0]]))
    });
    let side = |i: usize, x: DVec3| planes[i].0.dot(x) >= planes[i].1;
    if d.cc.is_finite() && (0..4).all(|i| side(i, d.cc)) {
        d.inside |= 1 << 4;
    }
    for l in 0..4 {
        if d.fcc[l].is_finite() && (0..4).filter(|&i| i != l).all(|i| side(i, d.fcc[l])) {
            d.inside |= 1 << l;
        }
    }
    d
}

/// Dual geometry of every tetrahedron slot, and the tetrahedra around
/// every vertex (in increasing id order), computed once per iteration.
#[derive(Debug, Default)]
pub(crate) struct Duals {
    tets: Vec<TetDual>,
    /// Exterior tetrahedra were skipped (their dual points and densities
    /// left at zero): only cells of free vertices, whose stars hold none,
    /// may be computed.
    domain_only: bool,
    star_start: Vec<u32>,
    star: Vec<TetId>,
    /// The density at the dual points, filled by the first cell computed
    /// (every cell of an iteration uses the same field and exponent).
    rho: OnceLock<DualRho>,
}

/// The density at the dual points of one tetrahedron (the edge midpoints'
/// densities are computed per cell, [`CellScratch::mids`]).
#[derive(Clone, Copy, Debug, Default)]
struct TetRho {
    cc: f64,
    fcc: [f64; 4],
}

/// The density at every vertex and at every tetrahedron's dual points.
#[derive(Debug, Default)]
struct DualRho {
    vert: Vec<f64>,
    tets: Vec<TetRho>,
    exponent: f64,
}

/// The density at the dual points of `mesh`, each value depending only on
/// its point (the sizing walk restarts per tetrahedron and per vertex), so
/// the result does not depend on the thread count. A face's circumcentre
/// is the same point in both its tetrahedra (canonical vertex order), so
/// its density is evaluated once, by the lower-numbered one, and copied.
fn dual_rho(mesh: &TetMesh, duals: &Duals, sizing: &SizingField, exponent: f64) -> DualRho {
    let integrand = || Integrand {
        sizing,
        exponent,
        z: DVec3::ZERO,
        hint: TetId::NONE,
    };
    let rho = |x: DVec3, f: &mut Integrand<'_>| -> f64 {
        if x.is_finite() {
            f.rho(x)
        } else {
            f64::NAN
        }
    };
    let vert = (0..mesh.num_points())
        .into_par_iter()
        .map(|v| rho(mesh.point(VertId(v as u32)), &mut integrand()))
        .collect();
    // Does face `l` of `t` take its density from the neighbour?
    let skipped = |t: TetId| duals.domain_only && mesh.region(t) == EXTERIOR;
    let copied = |t: TetId, l: usize| {
        let n = mesh.adj(t, l).tet();
        n < t && mesh.is_live(n) && !mesh.is_hull(n) && !skipped(n)
    };
    // With each tetrahedron's own densities, bit `l` set where face `l`'s
    // comes from the neighbour (so the copy does not test it again).
    let own: Vec<(TetRho, u8)> = (0..mesh.num_tet_slots())
        .into_par_iter()
        .map(|t| {
            let t = TetId(t as u32);
            let (mut r, mut from) = (TetRho::default(), 0u8);
            if !mesh.is_live(t) || mesh.is_hull(t) || skipped(t) {
                return (r, from);
            }
            let d = &duals.tets[t.idx()];
            let mut f = integrand();
            r.cc = rho(d.cc, &mut f);
            for l in 0..4 {
                if copied(t, l) {
                    from |= 1 << l;
                } else {
                    r.fcc[l] = rho(d.fcc[l], &mut f);
                }
            }
            (r, from)
        })
        .collect();
    let tets = (0..mesh.num_tet_slots())
        .into_par_iter()
        .map(|t| {
            let t = TetId(t as u32);
            let (mut r, from) = own[t.idx()];
            for l in (0..4).filter(|&l| from & (1 << l) != 0) {
                let n = mesh.adj(t, l);
                r.fcc[l] = own[n.tet().idx()].0.fcc[n.local()];
            }
            r
        })
        .collect();
    DualRho { vert, tets, exponent }
}

impl Duals {
    /// Evaluate the density at the dual points now, in parallel (else the
    /// first cell does it, holding up the cells waiting for it).
    pub(crate) fn init_rho(&self, mesh: &TetMesh, sizing: &SizingField, exponent: f64) {
        self.rho.get_or_init(|| dual_rho(mesh, self, sizing, exponent));
    }

    fn star(&self, v: VertId) -> &[TetId] {
        let i = v.idx();
        if i + 1 >= self.star_start.len() {
            return &[];
        }
        &self.star[self.star_start[i] as usize..self.star_start[i + 1] as usize]
    }
}

/// [`Duals`] of `mesh`: the per-tetrahedron part in parallel (each slot is
/// independent, so the result does not depend on the thread count), the
/// vertex stars by a counting sort over the tetrahedra. With
/// `domain_only`, exterior tetrahedra get no dual points (when only free
/// vertices' cells are wanted: the tubes of paper2 are filled with
/// exterior tetrahedra).
pub(crate) fn tet_duals(mesh: &TetMesh, domain_only: bool) -> Duals {
    let tets = (0..mesh.num_tet_slots() as u32)
        .into_par_iter()
        .map(|t| tet_dual(mesh, TetId(t), domain_only))
        .collect();
    let n = mesh.num_points();
    let mut star_start = vec![0u32; n + 1];
    for t in mesh.live_tets() {
        for w in mesh.tet(t) {
            if !w.is_infinite() {
                star_start[w.idx() + 1] += 1;
            }
        }
    }
    for i in 0..n {
        star_start[i + 1] += star_start[i];
    }
    let mut fill = star_start.clone();
    let mut star = vec![TetId::NONE; star_start[n] as usize];
    for t in mesh.live_tets() {
        for w in mesh.tet(t) {
            if !w.is_infinite() {
                star[fill[w.idx()] as usize] = t;
                fill[w.idx()] += 1;
            }
        }
    }
    Duals {
        tets,
        domain_only,
        star_start,
        star,
        rho: OnceLock::new(),
    }
}

/// The density at the midpoint of the current cell vertex's edge to each
/// vertex, by the other end: an entry holds when its stamp is the cell's
/// ([`MidRho::start`]), so starting a cell clears nothing.
#[derive(Debug, Default)]
struct MidRho {
    stamp: u32,
    at: Vec<(u32, f64)>,
}

impl MidRho {
    /// Forget every entry, for a cell in a mesh of `n` points.
    fn start(&mut self, n: usize) {
        if self.at.len() < n {
            self.at.resize(n, (0, 0.0));
        }
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.at.fill((0, 0.0));
            self.stamp = 1;
        }
    }

    /// The density at `m`, the midpoint of the cell vertex's edge to `w`:
    /// looked up, or evaluated and kept.
    #[inline]
    fn get(&mut self, w: VertId, m: DVec3, f: &mut Integrand<'_>) -> f64 {
        let e = &mut self.at[w.idx()];
        if e.0 != self.stamp {
            *e = (self.stamp, if m.is_finite() { f.rho(m) } else { f64::NAN });
        }
        e.1
    }
}

/// A sub-tetrahedron with its vertex densities, for clipping.
fn rho_tet(s: [DVec3; 4], r: [f64; 4]) -> RhoTet {
    std::array::from_fn(|k| s[k].extend(r[k]))
}

/// Parity of the permutation `(i, j, k, l)` of `0..4`: +1 even, -1 odd
/// (the reference of [`SUBS`]).
#[cfg(test)]
fn parity(p: [usize; 4]) -> f64 {
    let mut inv = 0;
    for a in 0..4 {
        for b in a + 1..4 {
            if p[a] > p[b] {
                inv += 1;
            }
        }
    }
    if inv % 2 == 0 {
        1.0
    } else {
        -1.0
    }
}

/// The six sub-tetrahedra of a tetrahedron seen from its local vertex
/// `i`: for `j` then `k` increasing over the other local vertices, `(j, l,
/// parity([i, j, k, l]))` with `l` the fourth (the order of the summation).
const SUBS: [[(usize, usize, f64); 6]; 4] = sub_tets();

const fn sub_tets() -> [[(usize, usize, f64); 6]; 4] {
    let mut out = [[(0, 0, 0.0); 6]; 4];
    let mut i = 0;
    while i < 4 {
        let mut n = 0;
        let mut j = 0;
        while j < 4 {
            let mut k = 0;
            while k < 4 {
                if j != i && k != i && k != j {
                    let l = 6 - i - j - k;
                    let p = [i, j, k, l];
                    let mut inv = 0;
                    let mut a = 0;
                    while a < 4 {
                        let mut b = a + 1;
                        while b < 4 {
                            if p[a] > p[b] {
                                inv += 1;
                            }
                            b += 1;
                        }
                        a += 1;
                    }
                    out[i][n] = (j, l, if inv % 2 == 0 { 1.0 } else { -1.0 });
                    n += 1;
                }
                k += 1;
            }
            j += 1;
        }
        i += 1;
    }
    out
}

/// The local vertices other than the index, increasing.
const OTHERS: [[usize; 3]; 4] = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]];

/// The sub-tetrahedra of [`SUBS`] as positions `(a, c)` in [`OTHERS`]: the
/// sub-tetrahedron `SUBS[i][n]` is `(OTHERS[i][a], OTHERS[i][c])`, for every
/// `i` (test `whole_pieces_follow_the_sub_tetrahedra`).
const PAIRS: [(usize, usize); 6] = [(0, 2), (0, 1), (1, 2), (1, 0), (2, 1), (2, 0)];

/// The common case of [`cell_moments`]: star tetrahedra whose six
/// sub-tetrahedra each lie in the region whole. Their moments, those of
/// [`Integrand::add_at_z`] (the same closed form), summed in units of six
/// times the volume and with the first moment about `z`, and converted
/// once per cell ([`WholePieces::add_to`]); the terms shared by the
/// sub-tetrahedra of a tetrahedron (the cross products of the volumes, the
/// density-weighted vectors) computed once.
#[derive(Clone, Copy, Debug, Default)]
struct WholePieces {
    /// `Σ 6V · Σ_k r_k`.
    mass: f64,
    /// `Σ 6V · (Σ_k r_k · Σ_k y_k + Σ_k r_k y_k)`, about `z`.
    first: DVec3,
    /// `Σ 6V · (Σ_k r_k (|Σ_k y_k|² + Σ_k |y_k|²) + 2 (Σ_k r_k y_k · Σ_k y_k + Σ_k r_k |y_k|²))`.
    energy: f64,
    /// `Σ 6V`.
    volume: f64,
}

impl WholePieces {
    /// Add the six sub-tetrahedra of the star tetrahedron `sn` when each
    /// lies in the region whole: inside the tetrahedron, of the region
    /// (`t_in_r`); or within the clearance (`clear2`, squared; the caller
    /// has no umbrella). Returns false, adding nothing, when one of them
    /// needs the sub-tetrahedron loop's other cases.
    #[inline(always)]
    fn add_piece(&mut self, sn: &Seen, t_in_r: bool, clear2: f64, rz: f64) -> bool {
        let o = OTHERS[sn.i];
        let m2 = map3(o, |k| sn.m2[k]);
        let f2 = map3(o, |k| sn.f2[k]);
        let in_t = map3(o, |k| sn.inside & (1 << 4) != 0 && sn.inside & (1 << k) != 0);
        let c2 = sn.c2;
        for (a, c) in PAIRS {
            let whole = if in_t[c] {
                t_in_r
            } else {
                m2[a].max(f2[c]).max(c2) < clear2
            };
            if !whole {
                return false;
            }
        }
        let (yc, rc) = (sn.yc, sn.rho.cc);
        let ym = map3(o, |k| sn.ym[k]);
        let yf = map3(o, |k| sn.yf[k]);
        let rm = map3(o, |k| sn.rm[k]);
        let rf = map3(o, |k| sn.rho.fcc[k]);
        // Per edge (position `a`) and per face (`c`): the volume's cross
        // product, and the sums' parts of the edge, face and centre.
        let g = map3(yf, |y| y.cross(yc));
        let rs_a = map3(rm, |r| rz + r + rc);
        let ys_a = map3(ym, |y| y + yc);
        let ry_a: [DVec3; 3] = from3(|a| rm[a] * ym[a] + rc * yc);
        let yy_a = map3(m2, |m| m + c2);
        let ryy_a: [f64; 3] = from3(|a| rm[a] * m2[a] + rc * c2);
        let ry_c: [DVec3; 3] = from3(|c| rf[c] * yf[c]);
        let ryy_c: [f64; 3] = from3(|c| rf[c] * f2[c]);
        let subs = &SUBS[sn.i];
        for (n, (a, c)) in PAIRS.into_iter().enumerate() {
            let vol6 = ym[a].dot(g[c]);
            if vol6 == 0.0 || !vol6.is_finite() {
                continue;
            }
            let w6 = subs[n].2 * vol6;
            let rs = rs_a[a] + rf[c];
            let ys = ys_a[a] + yf[c];
            let ry = ry_a[a] + ry_c[c];
            let yys = yy_a[a] + f2[c];
            let ryy = ryy_a[a] + ryy_c[c];
            self.mass += w6 * rs;
            self.first += w6 * (rs * ys + ry);
            self.energy += w6 * (rs * (ys.length_squared() + yys) + 2.0 * (ry.dot(ys) + ryy));
            self.volume += w6;
        }
        true
    }

    /// Add the sums to the moments of the cell of `z`: `∫ rho = V Σ r / 4`,
    /// `∫ rho (x - z) = V (Σr Σy + Σ r y) / 20`, `∫ rho |x - z|² = V (...)
    /// / 120` per sub-tetrahedron ([`Integrand::add_at_z`]).
    fn add_to(&self, z: DVec3, acc: &mut Moments) {
        let mass = self.mass / 24.0;
        acc.mass += mass;
        acc.first += self.first / 120.0 + mass * z;
        acc.energy += self.energy / 720.0;
        acc.volume += self.volume / 6.0;
    }
}

/// Which tetrahedra a cell is restricted to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum RegionSel {
    /// One region (a free vertex's own).
    One(u32),
    /// Every region but [`EXTERIOR`] (a boundary vertex).
    Domain,
}

impl RegionSel {
    #[inline]
    pub(crate) fn holds(self, r: u32) -> bool {
        match self {
            RegionSel::One(x) => r == x,
            RegionSel::Domain => r != EXTERIOR,
        }
    }
}

/// Scratch buffers for [`cell_moments`], one per worker.
#[derive(Debug, Default)]
pub(crate) struct CellScratch {
    tets: Vec<TetId>,
    soup: Vec<RhoTet>,
    clip: ClipScratch,
    cone: ConeScratch,
    /// The cones of the domain tetrahedra at a saddle boundary vertex.
    cones: Vec<[DVec3; 3]>,
    /// Boundary faces near one tetrahedron's dual points.
    faces: Vec<u32>,
    /// Boundary faces near one tetrahedron's dual points, through `z` or
    /// not, for [`BoundaryIndex::crossing_among`].
    cross: Vec<u32>,
    /// The density at the midpoint of each edge of the cell's vertex
    /// computed so far.
    mids: MidRho,
    /// Sub-tetrahedra clipped against the mesh ([`integrate_clipped`]) so
    /// far, for tests.
    pub(crate) floods: usize,
    /// Clearance decisions so far, for tests.
    pub(crate) stats: CellStats,
    /// The star of the cell's vertex seen from it.
    seen: Vec<Seen>,
}

/// A finite tetrahedron `t` of the star of the cell's vertex `z` (local
/// vertex `i`): its edge midpoints (at the other local vertices `j`), face
/// circumcentres and circumcentre relative to `z`, their squared lengths,
/// and the density at the midpoints. Computed once per tetrahedron, used by
/// its six sub-tetrahedra and by the clearance bound.
#[derive(Clone, Copy, Debug, Default)]
struct Seen {
    t: TetId,
    i: usize,
    /// [`TetDual::inside`].
    inside: u8,
    ym: [DVec3; 4],
    yf: [DVec3; 4],
    yc: DVec3,
    m2: [f64; 4],
    f2: [f64; 4],
    c2: f64,
    rm: [f64; 4],
    /// The density at the circumcentres ([`TetRho`]), read here, where
    /// the reads of consecutive tetrahedra overlap, not in the longer
    /// sub-tetrahedron loop.
    rho: TetRho,
}

/// A lower bound of a free vertex's clearance found in one Lloyd iteration
/// and used in the next ones: no boundary face of region `region` lies
/// within `bound` of `at`. The distance to a fixed set of faces is
/// 1-Lipschitz, so from `z` none lies within `bound - |z - at|`. It holds
/// while the boundary does not move (the Lloyd loop forgets every bound
/// when it does) and only for the same region (checked here).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct KnownClearance {
    /// The clearance bound at `at`.
    pub(crate) bound: f64,
    /// Where it was found.
    pub(crate) at: DVec3,
    /// The region it holds for ([`EXTERIOR`]: no bound).
    pub(crate) region: u32,
    /// The search found a face within its reach: `bound` is (up to
    /// rounding) the distance to the nearest boundary face from `at`, so no
    /// search nearby can raise it by more than twice the distance moved.
    pub(crate) nearest: bool,
}

impl Default for KnownClearance {
    fn default() -> Self {
        KnownClearance {
            bound: 0.0,
            at: DVec3::ZERO,
            region: EXTERIOR,
            nearest: false,
        }
    }
}

impl KnownClearance {
    /// The bound it gives at `z` for a cell restricted to `sel`.
    fn at(&self, z: DVec3, sel: RegionSel) -> f64 {
        match sel {
            RegionSel::One(r) if r == self.region && r != EXTERIOR => {
                // `max` also turns a NaN (a point at infinity) into zero.
                (self.bound - (z - self.at).length() * (1.0 + 1e-12)).max(0.0)
            }
            _ => 0.0,
        }
    }

    /// True when the bound is the distance to the nearest face, found from
    /// within `DRIFT` times that distance of `z`, for the same region: a
    /// new search would gain at most twice the drift.
    fn is_tight(&self, z: DVec3, sel: RegionSel) -> bool {
        /// How far a vertex may drift before its nearest face is sought
        /// again, relative to that face's distance.
        const DRIFT: f64 = 0.05;
        matches!(sel, RegionSel::One(r) if r == self.region)
            && self.nearest
            && (z - self.at).length() <= DRIFT * self.bound
    }
}

/// How much farther than needed a clearance search looks, so that the
/// bound it leaves ([`KnownClearance`]) still covers the cell in the next
/// iterations, when the vertex has moved and its cell changed a little.
const SEARCH_SLACK: f64 = 1.25;

/// A clearance of `v` (at `z`) good enough for every sub-tetrahedron of its
/// cell that test 1 of [`cell_moments`] does not settle: no boundary face
/// of the regions `sel` lies within the returned distance of `z`.
///
/// Three bounds, the cheap ones first. `known`, kept from an earlier
/// iteration (and replaced when a search is made). When every tetrahedron
/// of the star is in `sel`, the star is a neighbourhood of `z` inside the
/// region, so the ball reaching the nearest plane of the link faces (the
/// faces opposite `z`) holds no boundary point: for well-shaped stars that
/// ball already holds every dual point of the cell. Only when a
/// sub-tetrahedron reaches past both is the boundary index searched —
/// unless `known` is the distance to the nearest face, found nearby
/// ([`KnownClearance::is_tight`]): the cell then reaches the boundary, and
/// a search would barely raise the bound — as far
/// as [`SEARCH_SLACK`] times the farthest such sub-tetrahedron (at most
/// twice the longest edge at `z`: slivers have far circumcentres, and their
/// sub-tetrahedra take the slow path instead of a wide search). Searching
/// nearer than the farthest dual point changes which of two computations
/// of the same integral a sub-tetrahedron takes, not the integral.
#[allow(clippy::too_many_arguments)]
fn star_clearance(
    mesh: &TetMesh,
    index: &BoundaryIndex,
    v: VertId,
    sel: RegionSel,
    seen: &[Seen],
    has_hull: bool,
    known: &mut KnownClearance,
    stats: &mut CellStats,
) -> f64 {
    let z = mesh.point(v);
    let (mut star_in, mut link2, mut need2, mut edge2) = (!has_hull, f64::INFINITY, 0.0f64, 0.0f64);
    for sn in seen {
        let (t, i) = (sn.t, sn.i);
        star_in &= sel.holds(mesh.region(t));
        let [a, b, c] = map3(FACE_VERTS[i], |k| mesh.point(mesh.tet(t)[k]));
        let n = (b - a).cross(c - a);
        let h = n.dot(z - a);
        link2 = link2.min(h * h / n.length_squared());
        let inside = sn.inside;
        for j in (0..4).filter(|&j| j != i) {
            edge2 = edge2.max(4.0 * sn.m2[j]);
        }
        for &(j, l, _) in &SUBS[i] {
            // Test 1 settles sub-tetrahedra inside `t`.
            if inside & (1 << 4) == 0 || inside & (1 << l) == 0 {
                // `max` drops a NaN (a flat tetrahedron, skipped).
                need2 = need2.max(sn.m2[j].max(sn.f2[l]).max(sn.c2));
            }
        }
    }
    // A NaN (a flat link face) leaves the bound at zero.
    let link = if star_in && link2 > 0.0 {
        link2.sqrt() * (1.0 - 1e-9)
    } else {
        0.0
    };
    let kept = known.at(z, sel);
    let lower = link.max(kept);
    if need2 < lower * lower {
        if kept > link {
            stats.known_bound += 1;
        } else {
            stats.star_bound += 1;
        }
        return lower;
    }
    // The cell reaches past a nearest face found before: sub-tetrahedra
    // beyond the bound take the crossing tests whatever a new search finds.
    if known.is_tight(z, sel) {
        stats.known_bound += 1;
        return lower;
    }
    // Beyond the farthest sub-tetrahedron, so that it passes when no face
    // is nearer.
    let reach = (need2.sqrt() * (SEARCH_SLACK + 1e-6)).min(2.0 * edge2.sqrt());
    if reach.is_nan() || reach <= lower {
        return lower;
    }
    stats.searches += 1;
    let distance = index.clearance(z, sel, reach);
    let found = lower.max(distance * (1.0 - 1e-9));
    if let RegionSel::One(r) = sel {
        *known = KnownClearance {
            bound: found,
            at: z,
            region: r,
            nearest: distance < reach,
        };
    }
    found
}

/// How [`cell_moments`] took its decisions, for tests.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct CellStats {
    /// Cells whose clearance came from the star alone.
    pub(crate) star_bound: usize,
    /// Cells whose clearance came from a bound kept from an earlier
    /// iteration ([`KnownClearance`]).
    pub(crate) known_bound: usize,
    /// Cells whose clearance needed a search of the boundary index.
    pub(crate) searches: usize,
}

/// The moments of `v`'s restricted Voronoi cell about `v`, and whether a
/// clipping flood fill was cut short. `known` is a clearance bound of `v`
/// kept from an earlier iteration (the default: none), replaced when a
/// search of the boundary index finds a new one.
#[allow(clippy::too_many_arguments)]
pub(crate) fn cell_moments(
    mesh: &TetMesh,
    duals: &Duals,
    index: &BoundaryIndex,
    v: VertId,
    sel: RegionSel,
    restrict: Restriction,
    sizing: &SizingField,
    exponent: f64,
    known: &mut KnownClearance,
    scratch: &mut CellScratch,
) -> (Moments, bool) {
    let z = mesh.point(v);
    let mut f = Integrand {
        sizing,
        exponent,
        z,
        hint: TetId::NONE,
    };
    let rho = duals.rho.get_or_init(|| dual_rho(mesh, duals, sizing, exponent));
    debug_assert_eq!(rho.exponent, exponent);
    debug_assert!(
        !duals.domain_only || matches!(sel, RegionSel::One(r) if r != EXTERIOR),
        "a cell that may reach exterior tetrahedra without their dual points"
    );
    let mut acc = Moments::default();
    let mut overflow = false;
    scratch.mids.start(mesh.num_points());
    // The star in increasing tetrahedron id: a fixed summation order.
    scratch.tets.clear();
    scratch.tets.extend_from_slice(duals.star(v));
    // Is `z` on a face separating the selected regions from the others?
    // (Asked only by the rare plane crossings through `z`.)
    let z_on_boundary = |tets: &[TetId]| {
        tets.iter().any(|&t| {
            let inside = sel.holds(mesh.region(t));
            mesh.tet(t)
                .iter()
                .enumerate()
                .any(|(i, &w)| w != v && inside != sel.holds(mesh.region(mesh.adj(t, i).tet())))
        })
    };
    // The star's finite tetrahedra seen from `z`, with their dual points
    // relative to `z`: shared by the clearance and the sub-tetrahedra.
    let mut seen = std::mem::take(&mut scratch.seen);
    seen.clear();
    let mut has_hull = false;
    for &t in &scratch.tets {
        if mesh.is_hull(t) {
            has_hull = true;
            continue;
        }
        let verts = mesh.tet(t);
        let Some(i) = mesh.local_index(t, v) else {
            continue;
        };
        let d = &duals.tets[t.idx()];
        // Filled in place (a `Seen` is large to copy).
        seen.push(Seen {
            t,
            i,
            inside: d.inside,
            yc: d.cc - z,
            rho: rho.tets[t.idx()],
            ..Seen::default()
        });
        let sn = seen.last_mut().expect("just pushed");
        sn.c2 = sn.yc.length_squared();
        // Faces through `z` only (face `i` is no sub-tetrahedron's).
        for l in (0..4).filter(|&l| l != i) {
            sn.yf[l] = d.fcc[l] - z;
            sn.f2[l] = sn.yf[l].length_squared();
        }
        for j in (0..4).filter(|&j| j != i) {
            let m = 0.5 * (z + mesh.point(verts[j]));
            sn.ym[j] = m - z;
            sn.m2[j] = sn.ym[j].length_squared();
            sn.rm[j] = scratch.mids.get(verts[j], m, &mut f);
        }
    }
    // On the domain's outer boundary: its umbrella (`crate::umbrella`).
    let umbrella = match (restrict, sel) {
        (Restriction::Clip, RegionSel::Domain) => index.umbrella(v),
        _ => None,
    };
    // Clearance: no region boundary within `clear` of `z`, so every
    // sub-tetrahedron within that distance of `z` lies in the region (with
    // an umbrella: no boundary face but the umbrella's, so every such
    // sub-tetrahedron meets the region in the umbrella's cone).
    let clear = if restrict == Restriction::Unrestricted {
        f64::INFINITY
    } else if let Some(u) = umbrella {
        scratch.cones.clear();
        if u.shape == Shape::Saddle {
            star_cones(mesh, v, &scratch.tets, sel, &mut scratch.cones);
        }
        u.far
    } else {
        star_clearance(mesh, index, v, sel, &seen, has_hull, known, &mut scratch.stats)
    };
    // A NaN (far sliver circumcentres) compares false, as the distance did.
    let clear2 = clear * clear;
    let rz = rho.vert[v.idx()];
    let mut fast = WholePieces::default();
    for sn in &seen {
        let (t, i) = (sn.t, sn.i);
        let verts = mesh.tet(t);
        let d = &duals.tets[t.idx()];
        let dr = &sn.rho;
        let t_in_r = sel.holds(mesh.region(t));
        if umbrella.is_none() && fast.add_piece(sn, t_in_r, clear2, rz) {
            continue;
        }
        // With an umbrella: the boundary faces not through `z` near the
        // sub-tetrahedra of `t`, gathered for the first one reaching past
        // `clear` (`None`: not yet; `Some(false)`: too far for the grid).
        let mut near_faces: Option<bool> = None;
        // Likewise every boundary face near them, for the crossing tests.
        let mut cross_faces: Option<bool> = None;
        for &(j, l, par) in &SUBS[i] {
            let y = [sn.ym[j], sn.yf[l], sn.yc];
            let vol6 = y[0].cross(y[1]).dot(y[2]);
            if vol6 == 0.0 || !vol6.is_finite() {
                continue;
            }
            let sign = par * vol6.signum();
            let r = [rz, sn.rm[j], dr.fcc[l], dr.cc];
            let in_t = sn.inside & (1 << 4) != 0 && sn.inside & (1 << l) != 0;
            let near2 = sn.m2[j].max(sn.f2[l]).max(sn.c2);
            // The common case, inlined: the whole sub-tetrahedron.
            if (in_t && t_in_r) || (!in_t && near2 < clear2 && umbrella.is_none()) {
                f.add_at_z(
                    y,
                    [sn.m2[j], sn.f2[l], sn.c2],
                    r,
                    sign * (vol6 / 6.0).abs(),
                    &mut acc,
                );
                continue;
            }
            if in_t && restrict != Restriction::Unrestricted {
                // `s` lies in a tetrahedron outside the region.
                continue;
            }
            // The whole sub-tetrahedron, from the vectors at hand.
            let whole = |acc: &mut Moments| {
                f.add_at_z(y, [sn.m2[j], sn.f2[l], sn.c2], r, sign * (vol6 / 6.0).abs(), acc)
            };
            if near2 < clear2 && umbrella.is_none() {
                whole(&mut acc);
                continue;
            }
            let s = [z, 0.5 * (z + mesh.point(verts[j])), d.fcc[l], d.cc];
            if let Some(u) = &umbrella {
                // Within the clearance, or beyond it with no face not
                // through `z` meeting `s` (only those can stop
                // `s ∩ R = s ∩ C`): `s` within the umbrella's cone.
                let in_cone = near2 < clear2 || {
                    let gathered = *near_faces.get_or_insert_with(|| {
                        let mut pts = [z; 8];
                        for (q, w) in (0..4).filter(|&q| q != i).enumerate() {
                            pts[1 + q] = 0.5 * (z + mesh.point(verts[w]));
                            pts[4 + q] = d.fcc[w];
                        }
                        pts[7] = d.cc;
                        index.faces_in_box(&pts, sel, Some(v), &mut scratch.faces)
                    });
                    gathered && !index.faces_meet_interior(&s, &scratch.faces)
                };
                if in_cone {
                    integrate_in_cone(
                        u,
                        &scratch.cones,
                        rho_tet(s, r),
                        sign,
                        &f,
                        &mut acc,
                        &mut scratch.cone,
                    );
                    continue;
                }
            }
            let crossing = if restrict == Restriction::Unrestricted {
                Crossing::None
            } else {
                // The faces near all sub-tetrahedra of `t`, gathered for
                // the first one that needs them.
                let gathered = *cross_faces.get_or_insert_with(|| {
                    let mut pts = [z; 8];
                    for (q, w) in (0..4).filter(|&q| q != i).enumerate() {
                        pts[1 + q] = 0.5 * (z + mesh.point(verts[w]));
                        pts[4 + q] = d.fcc[w];
                    }
                    pts[7] = d.cc;
                    index.faces_in_box(&pts, sel, None, &mut scratch.cross)
                });
                if gathered {
                    index.crossing_among(&s, &scratch.cross)
                } else {
                    index.crossing(&s, sel)
                }
            };
            match crossing {
                Crossing::None => {
                    whole(&mut acc);
                    continue;
                }
                Crossing::Plane(p, _) => {
                    let [a, b, c] = p.map(|q| q.to_array());
                    let mut zs = orient3d(&a, &b, &c, &z.to_array());
                    if zs == Sign::Zero && sel.holds(mesh.region(t)) && z_on_boundary(&scratch.tets) {
                        // Every boundary face at `z` meets `s`, so lies in
                        // the plane: near `z` the region is one side of
                        // it, the side of the region tetrahedron `t`.
                        zs = verts
                            .iter()
                            .map(|&w| orient3d(&a, &b, &c, mesh.p(w)))
                            .find(|&o| o != Sign::Zero)
                            .unwrap_or(Sign::Zero);
                    }
                    if zs != Sign::Zero {
                        // Keep the side of `z` (the region side).
                        let side = |q: DVec3| orient3d(&a, &b, &c, &q.to_array()) != zs.flip();
                        if restrict == Restriction::PaperRule {
                            if side(d.cc) && side(d.fcc[l]) {
                                f.add_linear(s, r, sign, &mut acc);
                            }
                        } else {
                            let n = (p[1] - p[0]).cross(p[2] - p[0]);
                            let n = if zs == Sign::Positive { n } else { -n };
                            scratch.soup.clear();
                            clip_soup(&[rho_tet(s, r)], n, -n.dot(p[0]), &mut scratch.soup);
                            for piece in &scratch.soup {
                                let (q, w) = split(piece);
                                f.add_linear(q, w, sign, &mut acc);
                            }
                        }
                        continue;
                    }
                }
                Crossing::Complex => {}
            }
            match restrict {
                Restriction::Unrestricted => f.add_linear(s, r, sign, &mut acc),
                Restriction::PaperRule => {
                    let r_cc = if d.inside & (1 << 4) != 0 {
                        mesh.region(t)
                    } else {
                        located_region(mesh, d.cc, t)
                    };
                    let r_fcc = if d.inside & (1 << l) != 0 {
                        mesh.region(t)
                    } else {
                        located_region(mesh, d.fcc[l], t)
                    };
                    if sel.holds(r_cc) && sel.holds(r_fcc) {
                        f.add_linear(s, r, sign, &mut acc);
                    }
                }
                // A boundary vertex's sub-tetrahedra touch the faces at
                // the vertex, so on a curved surface the crossing test
                // (closed sets) finds several planes where no face meets
                // the interior. A free vertex's almost never only touch
                // one (11 of 120k sub-tetrahedra on `cvdt mesh
                // fixtures/torus.mesh --size 0.06`, none on the other
                // fixtures), so theirs go to the flood fill directly: the
                // interior test would cost 6% of that torus's iterations.
                Restriction::Clip if sel == RegionSel::Domain && !index.meets_interior(&s, sel, None) => {
                    // No boundary face meets the interior of `s`: it
                    // lies wholly in the region or wholly outside, as
                    // its centroid does.
                    let c = 0.25 * (s[0] + s[1] + s[2] + s[3]);
                    if sel.holds(located_region(mesh, c, t)) {
                        f.add_linear(s, r, sign, &mut acc);
                    }
                }
                Restriction::Clip => {
                    scratch.floods += 1;
                    if !integrate_clipped(
                        mesh,
                        rho_tet(s, r),
                        sign,
                        t,
                        &scratch.tets,
                        sel,
                        &mut f,
                        &mut acc,
                        &mut scratch.clip,
                    ) {
                        overflow = true;
                    }
                }
            }
        }
    }
    scratch.seen = seen;
    fast.add_to(z, &mut acc);
    (acc, overflow)
}

/// The moments of `v`'s cell with every sub-tetrahedron clipped by the
/// four face planes of every tetrahedron of the selected regions whose box
/// meets it: the brute-force reference of the tests, sharing nothing with
/// the shortcuts of [`cell_moments`] nor with the flood fill of
/// [`integrate_clipped`].
#[cfg(test)]
pub(crate) fn brute_force_cell_moments(
    mesh: &TetMesh,
    duals: &Duals,
    v: VertId,
    sel: RegionSel,
    sizing: &SizingField,
    exponent: f64,
) -> Moments {
    let z = mesh.point(v);
    let mut f = Integrand {
        sizing,
        exponent,
        z,
        hint: TetId::NONE,
    };
    let rho = duals.rho.get_or_init(|| dual_rho(mesh, duals, sizing, exponent));
    let region: Vec<TetId> = mesh
        .finite_tets()
        .filter(|&t| sel.holds(mesh.region(t)))
        .collect();
    let (mut acc, mut soup, mut next) = (Moments::default(), Vec::new(), Vec::new());
    for &t in duals.star(v) {
        let Some(i) = mesh.local_index(t, v).filter(|_| !mesh.is_hull(t)) else {
            continue;
        };
        let (d, dr) = (&duals.tets[t.idx()], &rho.tets[t.idx()]);
        for j in (0..4).filter(|&j| j != i) {
            let m = 0.5 * (z + mesh.point(mesh.tet(t)[j]));
            for k in (0..4).filter(|&k| k != i && k != j) {
                let l = 6 - i - j - k;
                let s = [z, m, d.fcc[l], d.cc];
                let r = [rho.vert[v.idx()], f.rho(m), dr.fcc[l], dr.cc];
                let vol6 = (s[1] - s[0]).cross(s[2] - s[0]).dot(s[3] - s[0]);
                if vol6 == 0.0 || !vol6.is_finite() {
                    continue;
                }
                let sign = parity([i, j, k, l]) * vol6.signum();
                let (lo, hi) = (
                    s[0].min(s[1]).min(s[2]).min(s[3]),
                    s[0].max(s[1]).max(s[2]).max(s[3]),
                );
                for &u in &region {
                    let p = mesh.tet(u).map(|w| mesh.point(w));
                    if p[0].min(p[1]).min(p[2]).min(p[3]).cmpgt(hi).any()
                        || p[0].max(p[1]).max(p[2]).max(p[3]).cmplt(lo).any()
                    {
                        continue;
                    }
                    soup.clear();
                    soup.push(rho_tet(s, r));
                    for face in FACE_VERTS {
                        let n = (p[face[1]] - p[face[0]]).cross(p[face[2]] - p[face[0]]);
                        clip_soup(&soup, n, -n.dot(p[face[0]]), &mut next);
                        std::mem::swap(&mut soup, &mut next);
                    }
                    for piece in &soup {
                        let (q, w) = split(piece);
                        f.add_linear(q, w, sign, &mut acc);
                    }
                }
            }
        }
    }
    acc
}

/// The unit cube's boundary-grid mesh (region 1, the hull its boundary)
/// with `n` random interior points (seed `seed`, at least `margin` from the
/// faces) inserted, and those points' vertices.
#[cfg(test)]
pub(crate) fn unit_cube_mesh(n: usize, seed: u64, margin: f64) -> (TetMesh, Vec<VertId>) {
    let (points, _) = cvdt_test_support::box_mesh(DVec3::ZERO, DVec3::ONE, 3);
    let (mut mesh, _) = cvdt_delaunay3d::Delaunay::from_points(&points).unwrap();
    let tets: Vec<TetId> = mesh.live_tets().collect();
    for &t in &tets {
        mesh.set_region(t, if mesh.is_hull(t) { EXTERIOR } else { 1 });
    }
    let mut d = cvdt_delaunay3d::Delaunay::from_mesh(mesh);
    let mut free = Vec::new();
    for p in cvdt_test_support::random_points(n, seed, DVec3::splat(margin), DVec3::splat(1.0 - margin)) {
        if let Ok(cvdt_delaunay3d::Inserted::New(v)) =
            d.insert(p, cvdt_tetmesh::VertKind::Interior, TetId::NONE)
        {
            free.push(v);
        }
    }
    (d.into_mesh(), free)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`PAIRS`] over [`OTHERS`] lists the sub-tetrahedra in the order and
    /// with the vertices of [`SUBS`].
    #[test]
    fn whole_pieces_follow_the_sub_tetrahedra() {
        for i in 0..4 {
            let o = OTHERS[i];
            assert!(o.iter().all(|&k| k != i) && o.windows(2).all(|w| w[0] < w[1]));
            for (n, (a, c)) in PAIRS.into_iter().enumerate() {
                assert_eq!((SUBS[i][n].0, SUBS[i][n].1), (o[a], o[c]), "i {i}, n {n}");
            }
        }
    }

    /// The grouped sums of [`WholePieces`] are the moments
    /// [`Integrand::add_at_z`] gives sub-tetrahedron by sub-tetrahedron, to
    /// rounding, on random star tetrahedra with random densities.
    #[test]
    fn whole_pieces_equal_the_sub_tetrahedra_moments() {
        let mut rng = cvdt_test_support::SplitMix64::new(77);
        let mut u = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        let sizing = SizingField::Constant(1.0);
        for _ in 0..200 {
            let z = DVec3::new(u(), u(), u());
            let mut sn = Seen {
                i: (u() * 4.0) as usize % 4,
                inside: 0b1_1111,
                yc: DVec3::new(u(), u(), u()) - 0.5,
                ..Seen::default()
            };
            sn.c2 = sn.yc.length_squared();
            sn.rho.cc = u();
            for k in 0..4 {
                sn.ym[k] = DVec3::new(u(), u(), u()) - 0.5;
                sn.yf[k] = DVec3::new(u(), u(), u()) - 0.5;
                sn.m2[k] = sn.ym[k].length_squared();
                sn.f2[k] = sn.yf[k].length_squared();
                sn.rm[k] = u();
                sn.rho.fcc[k] = u();
            }
            let rz = u();
            let mut fast = WholePieces::default();
            assert!(fast.add_piece(&sn, true, 0.0, rz));
            let mut got = Moments::default();
            fast.add_to(z, &mut got);
            let f = Integrand {
                sizing: &sizing,
                exponent: 5.0,
                z,
                hint: TetId::NONE,
            };
            let mut want = Moments::default();
            for &(j, l, par) in &SUBS[sn.i] {
                let y = [sn.ym[j], sn.yf[l], sn.yc];
                let vol6 = y[0].cross(y[1]).dot(y[2]);
                let r = [rz, sn.rm[j], sn.rho.fcc[l], sn.rho.cc];
                let w = par * vol6.signum() * (vol6 / 6.0).abs();
                f.add_at_z(y, [sn.m2[j], sn.f2[l], sn.c2], r, w, &mut want);
            }
            let scale = want.mass.abs().max(1e-3);
            assert!((got.mass - want.mass).abs() < 1e-12 * scale, "{got:?} {want:?}");
            assert!(
                (got.first - want.first).length() < 1e-12 * scale,
                "{got:?} {want:?}"
            );
            assert!(
                (got.energy - want.energy).abs() < 1e-12 * scale,
                "{got:?} {want:?}"
            );
            assert!((got.volume - want.volume).abs() < 1e-12, "{got:?} {want:?}");
            // Outside its tetrahedron and beyond the clearance: not whole.
            sn.inside = 0;
            assert!(!WholePieces::default().add_piece(&sn, true, 0.0, rz));
        }
    }

    #[test]
    fn circumcentres_are_equidistant() {
        let a = DVec3::new(0.1, 0.2, 0.3);
        let b = DVec3::new(1.3, 0.1, -0.2);
        let c = DVec3::new(0.4, 1.1, 0.5);
        let d = DVec3::new(0.2, 0.3, 1.7);
        let t = tet_circumcentre(a, b, c, d);
        let r = (t - a).length();
        for p in [b, c, d] {
            assert!(((t - p).length() - r).abs() < 1e-12);
        }
        let f = tri_circumcentre(a, b, c);
        assert!(((f - a).length() - (f - b).length()).abs() < 1e-12);
        assert!(((f - a).length() - (f - c).length()).abs() < 1e-12);
        assert!((f - a).dot((b - a).cross(c - a)).abs() < 1e-12);
    }

    #[test]
    fn parity_of_swaps() {
        assert_eq!(parity([0, 1, 2, 3]), 1.0);
        assert_eq!(parity([1, 0, 2, 3]), -1.0);
        assert_eq!(parity([1, 2, 0, 3]), 1.0);
    }

    /// A clearance bound a search leaves is a true one (no nearer face of
    /// the region's boundary: here the unit cube's), the exact distance
    /// when the search found the nearest face, holds only for its region
    /// and shrinks with the distance moved; a cell computed again with it
    /// skips the search and gives bit-identical moments.
    #[test]
    fn kept_clearance_bounds_are_true_and_change_nothing() {
        let (mesh, free) = unit_cube_mesh(300, 5, 0.01);
        let duals = tet_duals(&mesh, true);
        let index = BoundaryIndex::new(&mesh);
        let sizing = SizingField::Constant(0.3);
        let mut scratch = CellScratch::default();
        let (mut searched, mut reused, mut tight) = (0, 0, 0);
        let sel = RegionSel::One(1);
        let cell = |v: VertId, known: &mut KnownClearance, scratch: &mut CellScratch| {
            cell_moments(
                &mesh,
                &duals,
                &index,
                v,
                sel,
                Restriction::Clip,
                &sizing,
                5.0,
                known,
                scratch,
            )
            .0
        };
        for &v in &free {
            let z = mesh.point(v);
            let mut known = KnownClearance::default();
            let before = scratch.stats;
            let m0 = cell(v, &mut known, &mut scratch);
            if scratch.stats.searches == before.searches {
                assert_eq!(known, KnownClearance::default(), "no search, no bound");
                continue;
            }
            searched += 1;
            let wall = z.min_element().min((DVec3::ONE - z).min_element());
            assert!(
                known.region == 1 && known.at == z && known.bound <= wall,
                "{known:?} vs {wall}"
            );
            if known.nearest {
                // The nearest face was found: the bound is its distance.
                assert!(known.bound >= wall * (1.0 - 1e-8), "{known:?} vs {wall}");
                assert!(known.is_tight(z, sel) && !known.is_tight(z, RegionSel::One(2)));
                tight += 1;
            }
            assert_eq!(known.at(z, RegionSel::One(2)), 0.0);
            assert_eq!(known.at(z, RegionSel::Domain), 0.0);
            let step = DVec3::new(0.01, -0.02, 0.005);
            let moved = known.at(z + step, sel);
            assert!(moved <= (known.bound - step.length()).max(0.0));
            let wall_moved = (z + step)
                .min_element()
                .min((DVec3::ONE - z - step).min_element());
            assert!(moved <= wall_moved.max(0.0));
            let mut again = known;
            let before = scratch.stats;
            let m1 = cell(v, &mut again, &mut scratch);
            assert_eq!(m1, m0, "vertex {v:?}");
            if scratch.stats.known_bound > before.known_bound {
                reused += 1;
                assert_eq!(again, known, "a reused bound is kept");
            }
        }
        assert!(
            searched > 50 && reused > 20 && tight > 20,
            "{searched} searched, {reused} reused, {tight} tight"
        );
    }

    /// The sub-tetrahedron table lists, in the summation order of the
    /// reference loop, every `(j, k)` with its fourth index and parity.
    #[test]
    fn sub_tetrahedron_table_is_the_reference_loop() {
        for i in 0..4 {
            let mut expected = Vec::new();
            for j in (0..4).filter(|&j| j != i) {
                for k in (0..4).filter(|&k| k != i && k != j) {
                    let l = 6 - i - j - k;
                    expected.push((j, l, parity([i, j, k, l])));
                }
            }
            assert_eq!(SUBS[i].to_vec(), expected, "i = {i}");
        }
    }
}

#[cfg(test)]
mod clip_tests {
    use super::*;
    use crate::clip::RhoTet;
    use crate::clip::{clip_soup, ClipScratch};

    fn vol(p: &RhoTet) -> f64 {
        let p = split(p).0;
        ((p[1] - p[0]).cross(p[2] - p[0]).dot(p[3] - p[0]) / 6.0).abs()
    }

    /// In the unit cube (whose boundary is the hull), every sub-tetrahedron
    /// clipped against the mesh equals the sub-tetrahedron clipped by the
    /// six cube planes directly.
    #[test]
    fn clipping_against_the_mesh_equals_clipping_by_the_cube() {
        let (mesh, free) = unit_cube_mesh(150, 7, 0.02);
        assert_eq!(free.len(), 150);
        let duals = tet_duals(&mesh, false);
        let sizing = SizingField::Constant(1.0);
        let mut sc = ClipScratch::default();
        let mut star = Vec::new();
        let (mut soup, mut next) = (Vec::new(), Vec::new());
        let mut checked = 0;
        for t in mesh.finite_tets() {
            let verts = mesh.tet(t);
            let dd = &duals.tets[t.idx()];
            for (i, j, k) in (0..4).flat_map(|i| (0..4).flat_map(move |j| (0..4).map(move |k| (i, j, k)))) {
                if i == j || j == k || i == k {
                    continue;
                }
                let l = 6 - i - j - k;
                let z = mesh.point(verts[i]);
                let s = rho_tet([z, 0.5 * (z + mesh.point(verts[j])), dd.fcc[l], dd.cc], [1.0; 4]);
                mesh.tets_around_vertex(verts[i], &mut star);
                let mut f = Integrand {
                    sizing: &sizing,
                    exponent: 5.0,
                    z,
                    hint: TetId::NONE,
                };
                let mut acc = Moments::default();
                assert!(integrate_clipped(
                    &mesh,
                    s,
                    1.0,
                    t,
                    &star,
                    RegionSel::Domain,
                    &mut f,
                    &mut acc,
                    &mut sc
                ));
                soup.clear();
                soup.push(s);
                for a in 0..3 {
                    for (n, off) in [(1.0, 0.0), (-1.0, 1.0)] {
                        let mut nn = DVec3::ZERO;
                        nn[a] = n;
                        clip_soup(&soup, nn, off, &mut next);
                        std::mem::swap(&mut soup, &mut next);
                    }
                }
                let exact: f64 = soup.iter().map(vol).sum();
                assert!(
                    (exact - acc.volume).abs() <= 1e-12,
                    "{t:?} {i}{j}{k}: {exact} vs {}",
                    acc.volume
                );
                checked += 1;
            }
        }
        assert!(checked > 10_000);
    }
}
