//! Surface refinement to the sizing field, before boundary recovery: a
//! surface whose triangles are much larger than the size `H` asked for (a
//! box exported as 12 triangles and meshed at `H = 0.1`) would otherwise
//! keep them, and every tetrahedron at the boundary would stretch from a
//! fine interior to a coarse surface.
//!
//! The surface is cut into flat patches: connected triangles of one
//! surface id lying in one plane, exactly or within rounding (`1e-12` of a
//! triangle's size: the two triangles of a rectangle of a rotated box are
//! one patch). On a curved part each triangle is its own patch.
//! * A patch in an axis-aligned plane keeps the geometry exactly: new
//!   vertices copy the constant coordinate bit for bit (a point on an edge
//!   between two of them keeps the two coordinates the edge holds
//!   constant), so the refined surface covers exactly the same set.
//! * A tilted patch (and every triangle of a curved part) is refined in an
//!   orthonormal frame of its plane; new vertices are within rounding of the
//!   plane (a few ulps of the coordinates). Where four of them are nearly
//!   coplanar and the 3D Delaunay tetrahedralization holds a flat
//!   tetrahedron between two faces of the patch, [`crate::folds`] deals with
//!   it.
//!
//! 1. Every input edge gets its length in
//!    units of `H` (the integral of `1/H` along it, 8-point midpoint
//!    rule). An edge longer than
//!    [`SurfaceRefineOptions::max_edge`] is split into `round(length)`
//!    pieces of equal length in that unit, the same points for both of its
//!    triangles.
//! 2. Each patch with a long edge is
//!    retriangulated in its plane: the 2D constrained Delaunay
//!    triangulation (spade) of its vertices and the split points, the
//!    patch's boundary (with its split points) as constraints, refined by
//!    inserting the circumcentre of every triangle whose circumradius
//!    exceeds `0.75 H` (an equilateral triangle of side `1.3 H`), worst
//!    first, while it is at least `0.5 H` from every vertex, round after
//!    round until none is left. (Measured on a
//!    12-triangle unit cube at `H` = 0.1 / 0.05, `cvdt mesh cube.stl --size
//!    H`: with `0.62` the surface edges average 0.84 / 0.83 H and the mean
//!    Q is 0.766 / 0.786, with `0.76` 0.96 / 0.99 H and 0.773 / 0.790.)
//!    Faces outside the patch (and in its holes) are told apart by
//!    spade's winding-parity flood fill.
//! 3. Patches without a long edge are kept as they are.
//!
//! The input's vertices stay first, in their order; each new vertex records
//! the input triangle it lies on and its barycentric coordinates there, so
//! per-vertex data (sizes `H_B`) can be interpolated onto it.

use crate::surface::Surface;
use glam::{DVec2, DVec3};
use spade::handles::{FixedFaceHandle, InnerTag};
use spade::{
    ConstrainedDelaunayTriangulation, Point2, PositionInTriangulation, RefinementParameters, Triangulation,
};
use std::collections::HashSet;

/// Options of [`refine_surface`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceRefineOptions {
    /// An edge longer than this, in units of `H`, is split. Default 1.6:
    /// surfaces meshed at the size asked for (edges about `H`) are kept.
    pub max_edge: f64,
    /// An input edge kept whole that is the side opposite an angle larger
    /// than this (degrees) of a new triangle is split too, into two pieces
    /// at least, and the patches around it refined again. Default 100:
    /// measured on `cvdt mesh fixtures/torus.mesh --size H` for H = 0.05,
    /// 0.055, 0.06, 0.065, 0.07 (and fixtures/shell.mesh at 0.0625,
    /// 0.0813), the smallest dihedral angle of the output is 23.1, 22.3,
    /// 21.8, 22.0, 24.6° (22.3, 24.1°) with 100, 20.2, 20.8, 18.4, 25.0,
    /// 25.1° (19.7, 2.5°) with 110, and 0.3, 0.0, 3.9, 18.2, 25.1° (1.3,
    /// 17.2°) without the rule. Splitting the edges whose two opposite
    /// angles add up to more than 180° (not locally Delaunay) instead gave
    /// 19.1, 20.2, 18.6, 19.5, 25.0° (24.1, 22.7°).
    pub max_angle: f64,
    /// Upper bound on the number of vertices the refined surface may have
    /// (a refusal, not a truncation: [`refine_surface`] returns
    /// [`RefineSurfaceError::TooManyVertices`]). Default 20 million.
    pub max_vertices: usize,
}

impl Default for SurfaceRefineOptions {
    fn default() -> Self {
        SurfaceRefineOptions {
            max_edge: 1.6,
            max_angle: 100.0,
            max_vertices: 20_000_000,
        }
    }
}

/// Why [`refine_surface`] refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RefineSurfaceError {
    /// The size is not finite and positive at a point of the surface.
    #[error("the size H is {value} at ({}, {}, {}) on surface triangle {triangle}; it must be finite and > 0", point[0], point[1], point[2])]
    BadSize {
        /// Input triangle (0-based).
        triangle: usize,
        /// The point.
        point: [f64; 3],
        /// The size there.
        value: f64,
    },
    /// A planar patch could not be retriangulated in its plane: its
    /// projected boundary crosses itself or holds coincident points (from
    /// rounding, on a nearly degenerate patch), or a coordinate is out of
    /// the 2D triangulator's range. The surface can still be meshed as it
    /// is.
    #[error("the flat patch of surface triangle {triangle} cannot be retriangulated in its plane")]
    Degenerate {
        /// An input triangle of the patch (0-based).
        triangle: usize,
    },
    /// The refined surface would have more vertices than allowed.
    #[error("refining the surface to the sizing field needs more than {limit} vertices")]
    TooManyVertices {
        /// [`SurfaceRefineOptions::max_vertices`].
        limit: usize,
    },
}

/// A refined surface: the input's points first, then the new ones.
#[derive(Clone, Debug, PartialEq)]
pub struct RefinedSurface {
    /// Points: the input's, then one per new vertex.
    pub points: Vec<DVec3>,
    /// Triangles, oriented as the input triangles they tile.
    pub triangles: Vec<[u32; 3]>,
    /// Surface id of each triangle (its input triangle's).
    pub tri_refs: Vec<i32>,
    /// The flat patch of the input each triangle lies in (the module docs):
    /// triangles of one patch lie in one plane, exactly where it is
    /// axis-aligned and within rounding elsewhere, for
    /// [`crate::folds::open_folds`].
    pub tri_patch: Vec<u32>,
    /// For each new vertex (`points[input_points + k]`): the input triangle
    /// it lies on and its barycentric coordinates in it.
    pub parents: Vec<(u32, [f64; 3])>,
    /// Input edges split.
    pub split_edges: usize,
    /// Planar patches retriangulated.
    pub patches: usize,
    /// One input triangle of each patch kept as it is because it could not
    /// be retriangulated in its plane (nearly degenerate), in patch order.
    pub kept_degenerate: Vec<usize>,
}

/// Refine `surface` to the size `size(t, p)` (`H` at the point `p` of input
/// triangle `t`), or `None` when no edge is longer than
/// [`SurfaceRefineOptions::max_edge`] (the surface is kept as it is).
///
/// A patch that cannot be retriangulated in its plane (nearly degenerate:
/// [`RefineSurfaceError::Degenerate`]) keeps its triangles, and its edges
/// are not split; the others are refined
/// ([`RefinedSurface::kept_degenerate`]). The patches found so in a pass
/// cost one more pass (their edges' split points go from their
/// neighbours).
pub fn refine_surface(
    surface: &Surface,
    size: &dyn Fn(usize, DVec3) -> f64,
    opts: &SurfaceRefineOptions,
) -> Result<Option<RefinedSurface>, RefineSurfaceError> {
    let (patch_of, np) = flat_patches(surface);
    let mut kept = vec![None; np];
    let mut forced: HashSet<(u32, u32)> = HashSet::new();
    loop {
        let mut degenerate = Vec::new();
        let out = refine_except(
            surface,
            size,
            opts,
            &patch_of,
            np,
            &kept,
            &forced,
            &mut degenerate,
        )?;
        // Patches found degenerate in this pass: kept from the next one (the
        // split points of their edges must go from their neighbours too).
        let mut new = false;
        for t in degenerate {
            let k = &mut kept[patch_of[t] as usize];
            if k.is_none() {
                *k = Some(t);
                new = true;
            }
        }
        // Input edges left whole as the long side of an obtuse new triangle:
        // split too, in the next pass.
        if let Some(out) = &out {
            let more = obtuse_whole_edges(surface, out, opts.max_angle);
            let before = forced.len();
            forced.extend(more);
            new |= forced.len() > before;
        }
        if !new {
            return Ok(out.map(|mut out| {
                out.kept_degenerate = kept.into_iter().flatten().collect();
                out
            }));
        }
    }
}

/// The input edges of `surface` kept whole in `out` (both ends input
/// vertices, adjacent in `out`) that are the side opposite an angle above
/// `max_angle` degrees of a triangle of `out` that is not an input
/// triangle (one of a retriangulated patch). Sorted.
///
/// Such an edge, just under [`SurfaceRefineOptions::max_edge`] beside split
/// ones, is the long side of flat, obtuse triangles, and two of those
/// across a bent edge make a flat tetrahedron that no flip removes:
/// torus.mesh (input edges 0.059-0.122) at `--size 0.055` had triangles of
/// up to 144.6° and 15 such tetrahedra with Q under 0.1 in the final mesh.
fn obtuse_whole_edges(surface: &Surface, out: &RefinedSurface, max_angle: f64) -> Vec<(u32, u32)> {
    let n_in = surface.points().len() as u32;
    let key = |t: [u32; 3]| {
        let mut k = t;
        k.sort_unstable();
        k
    };
    let input: HashSet<[u32; 3]> = surface.triangles().iter().map(|&t| key(t)).collect();
    let mut edges: HashSet<(u32, u32)> = HashSet::new();
    for t in surface.triangles() {
        for i in 0..3 {
            edges.insert((t[i].min(t[(i + 1) % 3]), t[i].max(t[(i + 1) % 3])));
        }
    }
    let cos_max = max_angle.to_radians().cos();
    let mut found = Vec::new();
    for &t in &out.triangles {
        if input.contains(&key(t)) {
            continue;
        }
        let p = t.map(|v| out.points[v as usize]);
        for i in 0..3 {
            // The angle at vertex i, opposite the edge (i+1, i+2).
            let (u, v) = (t[(i + 1) % 3], t[(i + 2) % 3]);
            let (a, b) = (p[(i + 1) % 3] - p[i], p[(i + 2) % 3] - p[i]);
            let obtuse = a.dot(b) < cos_max * a.length() * b.length();
            let e = (u.min(v), u.max(v));
            if obtuse && u < n_in && v < n_in && edges.contains(&e) {
                found.push(e);
            }
        }
    }
    found.sort_unstable();
    found.dedup();
    found
}

/// [`refine_surface`] with the patches `kept` (`Some`) left as they are and
/// the edges `forced` split (into two pieces at least) whatever their
/// length; a patch found degenerate is skipped and one of its triangles
/// pushed to `degenerate` (the result is then to be redone without it).
fn refine_except(
    surface: &Surface,
    size: &dyn Fn(usize, DVec3) -> f64,
    opts: &SurfaceRefineOptions,
    patch_of: &[u32],
    np: usize,
    kept: &[Option<usize>],
    forced: &HashSet<(u32, u32)>,
    degenerate: &mut Vec<usize>,
) -> Result<Option<RefinedSurface>, RefineSurfaceError> {
    let pts = surface.points();
    let tris = surface.triangles();
    let nbrs = surface.neighbours();
    let h_at = |t: usize, p: DVec3| -> Result<f64, RefineSurfaceError> {
        let h = size(t, p);
        if h.is_finite() && h > 0.0 {
            Ok(h)
        } else {
            Err(RefineSurfaceError::BadSize {
                triangle: t,
                point: p.to_array(),
                value: h,
            })
        }
    };
    // 1. Split points of long edges, keyed by (smaller, larger) vertex.
    // (Only edges between patches: a patch's inner edges vanish when it is
    // retriangulated.) The value holds a triangle of the edge.
    let mut splits: std::collections::HashMap<(u32, u32), (Vec<DVec3>, usize)> =
        std::collections::HashMap::new();
    let mut refine_patch = vec![false; np];
    let tilted = tilted_patches(surface, patch_of, np);
    let mut any = false;
    for (t, tri) in tris.iter().enumerate() {
        for i in 0..3 {
            let n = nbrs[t][i] as usize;
            if n < t {
                continue;
            }
            let (u, v) = (tri[i].min(tri[(i + 1) % 3]), tri[i].max(tri[(i + 1) % 3]));
            let (a, b) = (pts[u as usize], pts[v as usize]);
            let pieces = metric_pieces(a, b, |p| h_at(t, p))?;
            let m = pieces.iter().sum::<f64>();
            if (m <= opts.max_edge && !forced.contains(&(u, v)))
                || kept[patch_of[t] as usize].is_some()
                || kept[patch_of[n] as usize].is_some()
            {
                continue;
            }
            any = true;
            refine_patch[patch_of[t] as usize] = true;
            refine_patch[patch_of[n] as usize] = true;
            if patch_of[t] != patch_of[n] {
                let k = (m.round() as usize).max(2);
                // Shifted on tilted patches, by less next to a sliver: two
                // chains of split points on nearly parallel edges 1e-9 apart
                // (an input vertex just off an edge), shifted apart by 1e-7,
                // made 59 Steiner points and four times the bad elements.
                let jitter = (tilted[patch_of[t] as usize] || tilted[patch_of[n] as usize]).then(|| {
                    let shape = |x: usize| {
                        let c = tris[x].map(|w| pts[w as usize]);
                        (c[1] - c[0]).cross(c[2] - c[0]).length() / (b - a).length_squared()
                    };
                    ((u, v), (shape(t).min(shape(n)) / 0.1).min(1.0))
                });
                splits.insert((u, v), (split_points(a, b, &pieces, k, jitter), t));
            }
        }
    }
    if !any {
        return Ok(None);
    }
    let mut out = RefinedSurface {
        points: pts.to_vec(),
        triangles: Vec::new(),
        tri_refs: Vec::new(),
        tri_patch: Vec::new(),
        parents: Vec::new(),
        split_edges: splits.len(),
        patches: refine_patch.iter().filter(|&&r| r).count(),
        kept_degenerate: Vec::new(),
    };
    // Split points become vertices in a fixed order (sorted edges).
    let mut edges: Vec<(u32, u32)> = splits.keys().copied().collect();
    edges.sort_unstable();
    let mut chain_ids: std::collections::HashMap<(u32, u32), Vec<u32>> = std::collections::HashMap::new();
    for e in edges {
        let (u, v) = e;
        let (points, t) = &splits[&e];
        let mut ids = vec![u];
        let scale = pts[u as usize].abs().max(pts[v as usize].abs()).max_element();
        for &p in points {
            let t = *t;
            let Some(p) = clean_point(p, scale) else {
                degenerate.push(t);
                continue;
            };
            ids.push(push_point(&mut out, p, t, tris, pts, opts)?);
        }
        ids.push(v);
        chain_ids.insert(e, ids);
    }
    // 2. Retriangulate the patches with a split edge, in triangle order.
    let mut patch_tris: Vec<Vec<usize>> = vec![Vec::new(); refine_patch.len()];
    for (t, &p) in patch_of.iter().enumerate() {
        patch_tris[p as usize].push(t);
    }
    let mut done = vec![false; refine_patch.len()];
    for (t, &p) in patch_of.iter().enumerate() {
        let p = p as usize;
        if !refine_patch[p] {
            out.triangles.push(tris[t]);
            out.tri_refs.push(surface.tri_refs()[t]);
            out.tri_patch.push(p as u32);
            continue;
        }
        if done[p] {
            continue;
        }
        done[p] = true;
        match retriangulate(
            surface,
            patch_of,
            &patch_tris[p],
            &chain_ids,
            &h_at,
            opts,
            &mut out,
        ) {
            Err(RefineSurfaceError::Degenerate { triangle }) => degenerate.push(triangle),
            other => other?,
        }
    }
    Ok(Some(out))
}

/// The flat patches of `surface` and their number: connected sets of
/// triangles of one surface id, across edges, whose vertices all lie within
/// rounding (`1e-12` of the patch's first triangle's longest edge) of the
/// plane of that triangle. Where every vertex has one coordinate exactly,
/// these are the exactly planar patches ([`Surface::tri_planar_patch`]);
/// elsewhere a rectangle of a rotated box, whose two triangles are not
/// exactly coplanar after rounding, is one patch, retriangulated as a whole
/// like an axis-aligned one.
pub fn flat_patches(surface: &Surface) -> (Vec<u32>, usize) {
    let (pts, tris, nbrs, refs) = (
        surface.points(),
        surface.triangles(),
        surface.neighbours(),
        surface.tri_refs(),
    );
    let mut patch = vec![u32::MAX; tris.len()];
    let mut count = 0;
    let mut stack = Vec::new();
    for seed in 0..tris.len() {
        if patch[seed] != u32::MAX {
            continue;
        }
        let c = tris[seed].map(|v| pts[v as usize]);
        let n = (c[1] - c[0]).cross(c[2] - c[0]);
        let longest = (0..3).map(|i| c[i].distance(c[(i + 1) % 3])).fold(0.0, f64::max);
        let (n, tol) = (n / n.length(), 1e-12 * longest);
        let on_plane = |t: usize| {
            tris[t]
                .iter()
                .all(|&v| (pts[v as usize] - c[0]).dot(n).abs() <= tol)
        };
        patch[seed] = count;
        stack.push(seed);
        while let Some(t) = stack.pop() {
            for &nb in &nbrs[t] {
                let nb = nb as usize;
                if patch[nb] == u32::MAX && refs[nb] == refs[seed] && on_plane(nb) {
                    patch[nb] = count;
                    stack.push(nb);
                }
            }
        }
        count += 1;
    }
    (patch, count as usize)
}

/// The length of each eighth of the segment `ab` over `H` at its midpoint.
fn metric_pieces(
    a: DVec3,
    b: DVec3,
    h: impl Fn(DVec3) -> Result<f64, RefineSurfaceError>,
) -> Result<[f64; 8], RefineSurfaceError> {
    let len = a.distance(b) / 8.0;
    let mut pieces = [0.0; 8];
    for (k, piece) in pieces.iter_mut().enumerate() {
        let s = (k as f64 + 0.5) / 8.0;
        *piece = len / h(a + (b - a) * s)?;
    }
    Ok(pieces)
}

/// `k - 1` points splitting `ab` into pieces of equal metric length
/// (`pieces`: the metric length of each eighth). Coordinates `a` and `b`
/// share are copied exactly. With `jitter_key` (the edge's vertex ids and a
/// scale in [0, 1]), on an edge of a tilted patch, each point moves along
/// the edge by up to `scale · JITTER` of its piece ([`jitter`]).
fn split_points(
    a: DVec3,
    b: DVec3,
    pieces: &[f64; 8],
    k: usize,
    jitter_key: Option<((u32, u32), f64)>,
) -> Vec<DVec3> {
    let total: f64 = pieces.iter().sum();
    let mut out = Vec::with_capacity(k - 1);
    let (mut acc, mut piece) = (0.0, 0);
    for j in 1..k {
        let shift = jitter_key.map_or(0.0, |((u, v), scale)| {
            scale * JITTER * jitter(&[u as u64, v as u64, j as u64])
        });
        let target = total * (j as f64 + shift) / k as f64;
        while piece < 7 && acc + pieces[piece] < target {
            acc += pieces[piece];
            piece += 1;
        }
        let s = ((piece as f64 + (target - acc) / pieces[piece]) / 8.0).clamp(0.0, 1.0);
        let mut p = a + (b - a) * s;
        for axis in 0..3 {
            if a[axis] == b[axis] {
                p[axis] = a[axis];
            }
        }
        out.push(p);
    }
    out
}

/// Relative size of the shifts that break the symmetry of new vertices on
/// tilted patches: split points along their edge, and refinement points
/// in the plane, by up to this fraction of their spacing. Four new vertices
/// that would be cocircular (the rows of an evenly split triangle make
/// isosceles trapezoids) are then `1e-6` away from it, far above the
/// rounding (`1e-16`) that puts them off their plane, so a flat tetrahedron
/// of them has its huge circumsphere on its own side of the surface, where
/// the interior points inserted later replace it (`crate::folds`). On an
/// axis-aligned patch the vertices are exactly coplanar and no flat
/// tetrahedron can form: no shift.
const JITTER: f64 = 1e-6;

/// The distance from `q` to the segment `ab`.
fn segment_distance(q: DVec2, a: DVec2, b: DVec2) -> f64 {
    let d = b - a;
    let t = ((q - a).dot(d) / d.length_squared()).clamp(0.0, 1.0);
    if t.is_finite() {
        q.distance(a + d * t)
    } else {
        q.distance(a)
    }
}

/// A number in `[-1, 1]` that depends only on `key` (splitmix64).
fn jitter(key: &[u64]) -> f64 {
    let mut h = 0x9e37_79b9_7f4a_7c15u64;
    for &k in key {
        h = (h ^ k).wrapping_add(0x9e37_79b9_7f4a_7c15);
        h = (h ^ (h >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        h = (h ^ (h >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        h ^= h >> 31;
    }
    (h >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// Whether each flat patch is tilted: no coordinate is the same at all its
/// vertices.
fn tilted_patches(surface: &Surface, patch_of: &[u32], np: usize) -> Vec<bool> {
    let (pts, tris) = (surface.points(), surface.triangles());
    let mut common: Vec<Option<[Option<f64>; 3]>> = vec![None; np];
    for (t, tri) in tris.iter().enumerate() {
        let c = &mut common[patch_of[t] as usize];
        for &v in tri {
            let p = pts[v as usize];
            let k = c.get_or_insert([Some(p.x), Some(p.y), Some(p.z)]);
            for a in 0..3 {
                if k[a] != Some(p[a]) {
                    k[a] = None;
                }
            }
        }
    }
    common
        .into_iter()
        .map(|c| c.is_none_or(|k| k.iter().all(Option::is_none)))
        .collect()
}

/// `v` with a non-zero magnitude below what the exact predicates accept
/// ([`cvdt_predicates::MIN_MAGNITUDE`]: the refined surface would be refused
/// by the surface validation) flushed to 0 where it is rounding noise next to
/// the coordinates' `scale` (a circumcentre on the symmetry plane of a box
/// `[-1e-25, 1e-25]^3` comes out at 1e-41 instead of 0); `None` where it is
/// not noise.
fn clean(v: f64, scale: f64) -> Option<f64> {
    if v == 0.0 || v.abs() >= cvdt_predicates::MIN_MAGNITUDE {
        Some(v)
    } else if v.abs() <= 4.0 * f64::EPSILON * scale {
        Some(0.0)
    } else {
        None
    }
}

/// [`clean`] on every coordinate of `p`.
fn clean_point(p: DVec3, scale: f64) -> Option<DVec3> {
    Some(DVec3::new(
        clean(p.x, scale)?,
        clean(p.y, scale)?,
        clean(p.z, scale)?,
    ))
}

/// Append a new vertex at `p` on input triangle `t`.
fn push_point(
    out: &mut RefinedSurface,
    p: DVec3,
    t: usize,
    tris: &[[u32; 3]],
    pts: &[DVec3],
    opts: &SurfaceRefineOptions,
) -> Result<u32, RefineSurfaceError> {
    if out.points.len() >= opts.max_vertices {
        return Err(RefineSurfaceError::TooManyVertices {
            limit: opts.max_vertices,
        });
    }
    let c = tris[t].map(|v| pts[v as usize]);
    out.parents.push((t as u32, barycentric(c, p)));
    out.points.push(p);
    Ok(out.points.len() as u32 - 1)
}

/// Barycentric coordinates of `p` (on the plane of `c`) in the triangle
/// `c`, for interpolating per-vertex values at a point of a triangle.
pub fn barycentric(c: [DVec3; 3], p: DVec3) -> [f64; 3] {
    let n = (c[1] - c[0]).cross(c[2] - c[0]);
    let nn = n.length_squared();
    let w0 = (c[1] - p).cross(c[2] - p).dot(n) / nn;
    let w1 = (c[2] - p).cross(c[0] - p).dot(n) / nn;
    [w0, w1, 1.0 - w0 - w1]
}

/// The patch's plane in 2D.
enum Plane {
    /// Every point of the patch has coordinate `drop` exactly `x`: the two
    /// other coordinates, and lifting copies `x`, so new points are exactly
    /// on the plane.
    Axis { drop: usize, keep: [usize; 2], x: f64 },
    /// A tilted plane: an orthonormal frame `u`, `v` at `origin` (an input
    /// vertex of the patch), so that lengths and circles in 2D are those of
    /// the plane, and the size and the Delaunay refinement measure the real
    /// triangles. Lifting is relative to `origin`, so a patch far from the
    /// origin of coordinates (1e6, size 0.1) keeps its new points within
    /// rounding of the plane.
    Frame { origin: DVec3, u: DVec3, v: DVec3 },
}

impl Plane {
    /// The plane of the patch through `c0`, one of its triangles; `fixed`
    /// when every point of the patch has coordinate `drop` (the normal's
    /// largest component) equal to `c0`'s.
    fn new(c0: [DVec3; 3], fixed: impl Fn(usize, f64) -> bool) -> Plane {
        let n = (c0[1] - c0[0]).cross(c0[2] - c0[0]);
        let drop = (0..3)
            .max_by(|&a, &b| n[a].abs().total_cmp(&n[b].abs()))
            .expect("three axes");
        let x = c0[0][drop];
        if fixed(drop, x) {
            return Plane::Axis {
                drop,
                keep: [(drop + 1) % 3, (drop + 2) % 3],
                x,
            };
        }
        let u = (c0[1] - c0[0]).normalize();
        let v = n.normalize().cross(u);
        Plane::Frame { origin: c0[0], u, v }
    }

    fn to_2d(&self, p: DVec3) -> DVec2 {
        match *self {
            Plane::Axis { keep, .. } => DVec2::new(p[keep[0]], p[keep[1]]),
            Plane::Frame { origin, u, v } => {
                let d = p - origin;
                DVec2::new(d.dot(u), d.dot(v))
            }
        }
    }

    fn to_3d(&self, q: DVec2) -> DVec3 {
        match *self {
            Plane::Axis { drop, keep, x } => {
                let mut p = DVec3::ZERO;
                p[keep[0]] = q.x;
                p[keep[1]] = q.y;
                p[drop] = x;
                p
            }
            Plane::Frame { origin, u, v } => origin + (u * q.x + v * q.y),
        }
    }
}

type Cdt = ConstrainedDelaunayTriangulation<Point2<f64>>;

/// 2D points in a hash grid, for "is a point within `r` of `q`?".
struct PointGrid {
    cell: f64,
    cells: std::collections::HashMap<(i64, i64), Vec<DVec2>>,
}

impl PointGrid {
    fn new(cell: f64) -> PointGrid {
        PointGrid {
            cell: if cell.is_finite() && cell > 0.0 { cell } else { 1.0 },
            cells: std::collections::HashMap::new(),
        }
    }

    fn key(&self, q: DVec2) -> (i64, i64) {
        ((q.x / self.cell).floor() as i64, (q.y / self.cell).floor() as i64)
    }

    fn insert(&mut self, q: DVec2) {
        let k = self.key(q);
        self.cells.entry(k).or_default().push(q);
    }

    /// Whether a point lies closer than `r` to `q`.
    fn near(&self, q: DVec2, r: f64) -> bool {
        let (lo, hi) = (self.key(q - DVec2::splat(r)), self.key(q + DVec2::splat(r)));
        (lo.0..=hi.0).any(|i| {
            (lo.1..=hi.1).any(|j| {
                self.cells
                    .get(&(i, j))
                    .is_some_and(|ps| ps.iter().any(|p| p.distance(q) < r))
            })
        })
    }
}

/// The faces of `cdt` outside its closed constraint loops (spade's
/// winding-parity flood fill).
fn outer_faces(cdt: &mut Cdt) -> HashSet<FixedFaceHandle<InnerTag>> {
    let params = RefinementParameters::<f64>::new()
        .exclude_outer_faces(true)
        .with_max_additional_vertices(0);
    cdt.refine(params).excluded_faces.into_iter().collect()
}

/// Retriangulate the planar patch made of the input triangles `tris_p`.
fn retriangulate(
    surface: &Surface,
    patch_of: &[u32],
    tris_p: &[usize],
    chains: &std::collections::HashMap<(u32, u32), Vec<u32>>,
    h_at: &dyn Fn(usize, DVec3) -> Result<f64, RefineSurfaceError>,
    opts: &SurfaceRefineOptions,
    out: &mut RefinedSurface,
) -> Result<(), RefineSurfaceError> {
    let tris = surface.triangles();
    let nbrs = surface.neighbours();
    let pts = surface.points();
    let this = patch_of[tris_p[0]];
    let t0 = tris_p[0];
    // The plane of the patch's best-shaped triangle (largest area over its
    // longest edge squared), not of its first one: a thin first triangle
    // (a fan of long triangles) has a normal off by rounding over its small
    // angle, and new vertices far along the patch were lifted up to 1e-12
    // off the input plane.
    let shape = |t: usize| {
        let c = tris[t].map(|v| pts[v as usize]);
        let l2 = (0..3)
            .map(|i| c[i].distance_squared(c[(i + 1) % 3]))
            .fold(0.0, f64::max);
        (c[1] - c[0]).cross(c[2] - c[0]).length() / l2
    };
    let best = tris_p
        .iter()
        .copied()
        .max_by(|&a, &b| shape(a).total_cmp(&shape(b)))
        .expect("a patch has a triangle");
    let c0 = tris[best].map(|v| pts[v as usize]);
    let plane = Plane::new(c0, |drop, x| {
        tris_p
            .iter()
            .all(|&t| tris[t].iter().all(|&v| pts[v as usize][drop] == x))
    });
    // Largest coordinate magnitude of the patch (what rounding is relative to).
    let scale = tris_p
        .iter()
        .flat_map(|&t| tris[t].map(|v| pts[v as usize].abs().max_element()))
        .fold(0.0, f64::max);
    // Orientation of the input triangles in the 2D frame.
    let o = {
        let [a, b, c] = c0.map(|p| plane.to_2d(p));
        (b - a).perp_dot(c - a) > 0.0
    };
    // Vertices: the patch's input vertices, then the split points of its
    // boundary edges; `ids[spade index]` is the output vertex.
    let mut cdt = Cdt::new();
    let mut ids: Vec<u32> = Vec::new();
    let mut handle = std::collections::HashMap::new();
    let degenerate = RefineSurfaceError::Degenerate { triangle: t0 };
    let mut add = |cdt: &mut Cdt, ids: &mut Vec<u32>, v: u32, p: DVec3| {
        if let Some(&h) = handle.get(&v) {
            return Ok(h);
        }
        let q = plane.to_2d(p);
        let h = cdt
            .insert(Point2::new(q.x, q.y))
            .map_err(|_| degenerate.clone())?;
        if h.index() >= ids.len() {
            ids.resize(h.index() + 1, u32::MAX);
        }
        if ids[h.index()] != u32::MAX {
            // Two vertices at one point of the plane.
            return Err(degenerate.clone());
        }
        ids[h.index()] = v;
        handle.insert(v, h);
        Ok(h)
    };
    let mut boundary = Vec::new();
    for &t in tris_p {
        for i in 0..3 {
            let (a, b) = (tris[t][i], tris[t][(i + 1) % 3]);
            let nb = nbrs[t][i] as usize;
            for v in [a, b] {
                add(&mut cdt, &mut ids, v, pts[v as usize])?;
            }
            if patch_of[nb] == this {
                continue;
            }
            let key = (a.min(b), a.max(b));
            let chain = chains.get(&key).cloned().unwrap_or_else(|| vec![key.0, key.1]);
            boundary.push(chain);
        }
    }
    boundary.sort();
    for chain in &boundary {
        let hs = chain
            .iter()
            .map(|&v| add(&mut cdt, &mut ids, v, out.points[v as usize]))
            .collect::<Result<Vec<_>, _>>()?;
        for w in hs.windows(2) {
            if cdt.try_add_constraint(w[0], w[1]).len() != 1 {
                // A crossing, or a vertex on the segment.
                return Err(degenerate.clone());
            }
        }
    }
    // Refinement rounds.
    let parents = Parents::new(surface, tris_p, &plane);
    let size2d = |q: DVec2| -> Result<f64, RefineSurfaceError> {
        let p = plane.to_3d(q);
        h_at(parents.parent_of(q), p)
    };
    // Every vertex, in a hash grid: a new vertex keeps `0.5 H` from all of
    // them, so the rounds end (H has a positive minimum on the patch); the
    // cap is a safeguard.
    let (mut h_min, mut h_max) = (f64::INFINITY, 0.0f64);
    for v in cdt.vertices() {
        let h = size2d(DVec2::new(v.position().x, v.position().y))?;
        h_min = h_min.min(h);
        h_max = h_max.max(h);
    }
    // Cells of half the smallest size, but a query spans at most about 32
    // cells a side where the sizes vary a lot.
    let mut grid = PointGrid::new((0.5 * h_min).max(h_max / 32.0));
    for v in cdt.vertices() {
        grid.insert(DVec2::new(v.position().x, v.position().y));
    }
    for round in 0..500 {
        let outer = outer_faces(&mut cdt);
        // (circumradius / H, [circumcentre, centroid, midpoint of the
        // longest edge]) of the faces to split.
        let mut cands: Vec<(f64, [DVec2; 3], f64)> = Vec::new();
        for f in cdt.inner_faces() {
            if outer.contains(&f.fix()) {
                continue;
            }
            let ps = f.positions().map(|p| DVec2::new(p.x, p.y));
            let (cc, r2) = {
                let c = f.circumcenter();
                let c = DVec2::new(c.x, c.y);
                (c, (c - ps[0]).length_squared())
            };
            let centroid = (ps[0] + ps[1] + ps[2]) / 3.0;
            let h = size2d(centroid)?;
            let ratio = r2.sqrt() / h;
            if ratio > 0.75 && cc.is_finite() {
                let longest = (0..3)
                    .max_by(|&a, &b| {
                        let la = ps[a].distance_squared(ps[(a + 1) % 3]);
                        let lb = ps[b].distance_squared(ps[(b + 1) % 3]);
                        la.total_cmp(&lb)
                    })
                    .expect("three edges");
                let mid = 0.5 * (ps[longest] + ps[(longest + 1) % 3]);
                cands.push((ratio, [cc, centroid, mid], r2.sqrt()));
            }
        }
        if cands.is_empty() {
            break;
        }
        cands.sort_by(|a, b| {
            b.0.total_cmp(&a.0)
                .then(a.1[0].x.total_cmp(&b.1[0].x))
                .then(a.1[0].y.total_cmp(&b.1[0].y))
        });
        let mut inserted = 0;
        for (k, (_, options, radius)) in cands.iter().enumerate() {
            // The circumcentre; where it falls outside the patch or next to
            // a vertex, the centroid; in a thin wedge at a small input angle,
            // where both are next to a vertex, the midpoint of the longest
            // edge (never a constraint: the boundary is split at H).
            let mut pick = None;
            for (i, &q) in options.iter().enumerate() {
                let q = match plane {
                    Plane::Axis { .. } => q,
                    Plane::Frame { .. } => {
                        let key = [this as u64, round as u64, k as u64, i as u64];
                        let d = DVec2::new(jitter(&key), jitter(&[key[0], key[1], key[2], key[3] + 4]));
                        q + d * (JITTER * radius)
                    }
                };
                let (Some(x), Some(y)) = (clean(q.x, scale), clean(q.y, scale)) else {
                    continue;
                };
                let q = DVec2::new(x, y);
                let Some(p) = clean_point(plane.to_3d(q), scale) else {
                    continue;
                };
                let faces: Vec<FixedFaceHandle<InnerTag>> = match cdt.locate(Point2::new(q.x, q.y)) {
                    PositionInTriangulation::OnFace(f) => vec![f],
                    PositionInTriangulation::OnEdge(e) => {
                        let e = cdt.directed_edge(e);
                        if e.is_constraint_edge() {
                            continue;
                        }
                        [e.face(), e.rev().face()]
                            .into_iter()
                            .filter_map(|f| f.as_inner().map(|f| f.fix()))
                            .collect()
                    }
                    _ => continue,
                };
                if faces.is_empty() || faces.iter().any(|f| outer.contains(f)) {
                    continue;
                }
                let h = size2d(q)?;
                // Not next to the patch's boundary: a point there (the
                // midpoint of a boundary edge, moved off it by rounding or
                // by the shift of a tilted patch) would make a triangle
                // 1e-8 high against that edge, and a flat tetrahedron.
                let near_boundary = faces.iter().any(|&f| {
                    cdt.face(f).adjacent_edges().iter().any(|e| {
                        let [a, b] = e.positions().map(|p| DVec2::new(p.x, p.y));
                        e.is_constraint_edge() && segment_distance(q, a, b) < 0.25 * h
                    })
                });
                if !near_boundary && !grid.near(q, 0.5 * h) {
                    pick = Some((q, p));
                    break;
                }
            }
            let Some((q, p)) = pick else {
                continue;
            };
            let t = parents.parent_of(q);
            let v = push_point(out, p, t, tris, pts, opts)?;
            grid.insert(q);
            let h = cdt
                .insert(Point2::new(q.x, q.y))
                .map_err(|_| degenerate.clone())?;
            if h.index() >= ids.len() {
                ids.resize(h.index() + 1, u32::MAX);
            }
            ids[h.index()] = v;
            inserted += 1;
        }
        if inserted == 0 {
            break;
        }
    }
    let outer = outer_faces(&mut cdt);
    let r = surface.tri_refs()[t0];
    for f in cdt.inner_faces() {
        if outer.contains(&f.fix()) {
            continue;
        }
        let [a, b, c] = f.vertices().map(|v| ids[v.fix().index()]);
        out.triangles.push(if o { [a, b, c] } else { [a, c, b] });
        out.tri_refs.push(r);
        out.tri_patch.push(this);
    }
    Ok(())
}

/// The input triangle of the patch holding a 2D point (the one where its
/// smallest barycentric coordinate is largest), found through a uniform grid
/// over the patch: the sizing is asked at every face's centroid in every
/// round, and scanning the whole patch there made a patch of 40 000 input
/// triangles take a minute.
struct Parents {
    /// The patch's triangles in 2D, with their index in the surface.
    tris: Vec<(usize, [DVec2; 3])>,
    lo: DVec2,
    cell: DVec2,
    side: usize,
    /// Per cell, the positions in `tris` whose bounding box meets it.
    cells: Vec<Vec<u32>>,
}

impl Parents {
    fn new(surface: &Surface, tris_p: &[usize], plane: &Plane) -> Self {
        let pts = surface.points();
        let tris: Vec<(usize, [DVec2; 3])> = tris_p
            .iter()
            .map(|&t| (t, surface.triangles()[t].map(|v| plane.to_2d(pts[v as usize]))))
            .collect();
        let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
        for (_, c) in &tris {
            for p in c {
                lo = lo.min(*p);
                hi = hi.max(*p);
            }
        }
        // Few triangles: one cell, a plain scan.
        let side = if tris.len() <= 32 {
            1
        } else {
            ((tris.len() as f64).sqrt().ceil() as usize).clamp(1, 64)
        };
        let cell = ((hi - lo) / side as f64).max(DVec2::splat(f64::MIN_POSITIVE));
        let mut cells = vec![Vec::new(); side * side];
        let index = |x: f64, lo: f64, cell: f64| (((x - lo) / cell).floor().max(0.0) as usize).min(side - 1);
        for (k, (_, c)) in tris.iter().enumerate() {
            let (a, b) = (c[0].min(c[1]).min(c[2]), c[0].max(c[1]).max(c[2]));
            for i in index(a.x, lo.x, cell.x)..=index(b.x, lo.x, cell.x) {
                for j in index(a.y, lo.y, cell.y)..=index(b.y, lo.y, cell.y) {
                    cells[i * side + j].push(k as u32);
                }
            }
        }
        Parents {
            tris,
            lo,
            cell,
            side,
            cells,
        }
    }

    /// The smallest barycentric coordinate of `q` in triangle `c`.
    fn min_weight(c: &[DVec2; 3], q: DVec2) -> f64 {
        let [a, b, c] = *c;
        let area = (b - a).perp_dot(c - a);
        let w = [
            (b - q).perp_dot(c - q) / area,
            (c - q).perp_dot(a - q) / area,
            (a - q).perp_dot(b - q) / area,
        ];
        w[0].min(w[1]).min(w[2])
    }

    /// The best of the triangles at positions `ks` (in increasing order:
    /// ties go to the first, as over the whole patch).
    fn best(&self, ks: impl Iterator<Item = usize>, q: DVec2) -> (f64, usize) {
        let mut best = (f64::NEG_INFINITY, self.tris[0].0);
        for k in ks {
            let (t, c) = &self.tris[k];
            let m = Self::min_weight(c, q);
            if m > best.0 {
                best = (m, *t);
            }
        }
        best
    }

    fn parent_of(&self, q: DVec2) -> usize {
        if self.side > 1 {
            let d = (q - self.lo) / self.cell;
            if d.x >= 0.0 && d.y >= 0.0 && d.x.is_finite() && d.y.is_finite() {
                let (i, j) = (
                    (d.x as usize).min(self.side - 1),
                    (d.y as usize).min(self.side - 1),
                );
                let cands = &self.cells[i * self.side + j];
                let best = self.best(cands.iter().map(|&k| k as usize), q);
                // Inside one of them: no triangle elsewhere holds `q`. On
                // the cell's border or outside, the whole patch decides.
                if best.0 > 0.0 {
                    return best.1;
                }
            }
        }
        self.best(0..self.tris.len(), q).1
    }
}
