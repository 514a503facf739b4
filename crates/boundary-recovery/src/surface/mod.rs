//! Surface input validation and classification (issue 4 §1), before any
//! meshing, with exact predicates for every decision:
//!
//! 1. coordinates can enter the exact predicates
//!    ([`cvdt_predicates::validate_points`]), indices are in range;
//! 2. no zero-area triangle (a repeated vertex, or three points with
//!    `orient2d` zero on all three coordinate projections);
//! 3. no duplicate triangle (same vertex set);
//! 4. every edge in exactly two triangles that traverse it in opposite
//!    directions (closed, consistently oriented 2-manifold), and one fan of
//!    triangles around every vertex;
//! 5. no two triangles meet except at the vertices and edge they share
//!    (exact triangle–triangle tests behind a uniform grid, see
//!    [`intersect`]); coplanar overlaps and touching count;
//! 6. shells (edge-connected components) are nested by exact ray parity and
//!    classified by orientation: positive signed volume bounds material,
//!    negative a cavity (see [`ShellKind`]).
//!
//! The result, [`Surface`], also carries planar patches, feature edges and
//! curves, and a [`VertKind`] per vertex (definitions in [`features`]).

mod error;
mod exact;
mod features;
mod intersect;
mod nesting;
mod plc;
mod topology;

pub use error::{Ids, Names, SurfaceError, TrianglePlace, Xyz};
pub use exact::collinear;
pub use nesting::{ShellInfo, ShellKind};
pub use plc::{orient_plc, PlcOrientation};

use cvdt_tetmesh::VertKind;
use glam::DVec3;

/// Options of [`validate_surface`].
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceOptions {
    /// An edge is a feature edge when the angle between its two triangles'
    /// normals exceeds this (degrees; 0° flat, 90° a cube edge). Also the
    /// largest turn of a feature curve at a `FeatureEdge` vertex; a sharper
    /// turn makes a corner. Default 60.
    pub feature_angle_deg: f64,
    /// Edges between triangles of different surface references are feature
    /// edges whatever their angle (and planar patches never cross them
    /// either way). Default true.
    pub ref_boundaries_are_features: bool,
}

impl Default for SurfaceOptions {
    fn default() -> Self {
        SurfaceOptions {
            feature_angle_deg: 60.0,
            ref_boundaries_are_features: true,
        }
    }
}

/// A validated closed surface: one or several non-intersecting, closed,
/// consistently oriented 2-manifold shells, with their nesting and regions.
#[derive(Clone, Debug)]
pub struct Surface {
    points: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    tri_refs: Vec<i32>,
    neighbours: Vec<[u32; 3]>,
    tri_shell: Vec<u32>,
    shell_tris: Vec<Vec<u32>>,
    shells: Vec<ShellInfo>,
    num_regions: u32,
    features: features::Features,
}

/// The first pair (smallest ids) of distinct vertices used by triangles at
/// exactly the same coordinates.
fn duplicate_vertices(raw: &[[f64; 3]], triangles: &[[u32; 3]]) -> Result<(), SurfaceError> {
    let mut user = vec![usize::MAX; raw.len()];
    for (t, tri) in triangles.iter().enumerate() {
        for &v in tri {
            if user[v as usize] == usize::MAX {
                user[v as usize] = t;
            }
        }
    }
    // Coordinates as bits (-0.0 and 0.0 are the same point).
    let key = |v: usize| raw[v].map(|x| if x == 0.0 { 0u64 } else { x.to_bits() });
    let mut used: Vec<usize> = (0..raw.len()).filter(|&v| user[v] != usize::MAX).collect();
    used.sort_unstable_by_key(|&v| (key(v), v));
    let mut first: Option<(usize, usize)> = None;
    for w in used.windows(2) {
        if key(w[0]) == key(w[1]) {
            let pair = (w[0].min(w[1]), w[0].max(w[1]));
            if first.is_none_or(|f| pair < f) {
                first = Some(pair);
            }
        }
    }
    match first {
        Some((a, b)) => Err(SurfaceError::DuplicateVertex {
            first: a as u32,
            second: b as u32,
            coords: raw[a],
            first_triangle: user[a],
            second_triangle: user[b],
        }),
        None => Ok(()),
    }
}

/// Two vertices closer than this times the diagonal of the surface's
/// bounding box are reported as near duplicates when the surface is open
/// ([`SurfaceError::NearDuplicateVertices`]): far below any feature a mesh
/// resolves, far above the rounding of coordinates written with 7 digits
/// (single-precision STL) relative to the model's size.
pub const NEAR_DUPLICATE_TOLERANCE: f64 = 1e-6;

/// `open` (an open edge) with the closest pair of distinct vertices used by
/// triangles that lie within [`NEAR_DUPLICATE_TOLERANCE`] of each other
/// relative to the bounding box (preferring a pair with a vertex of the open
/// edge), or `open` itself when there is none. A hash grid of that cell
/// size: each vertex is compared with those in its 27 neighbouring cells.
fn near_duplicates(points: &[DVec3], triangles: &[[u32; 3]], open: SurfaceError) -> SurfaceError {
    let SurfaceError::OpenEdge { edge, .. } = &open else {
        return open;
    };
    let edge = *edge;
    let mut used = vec![false; points.len()];
    for &v in triangles.iter().flatten() {
        used[v as usize] = true;
    }
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for (v, p) in points.iter().enumerate() {
        if used[v] {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
    }
    let tol = NEAR_DUPLICATE_TOLERANCE * (hi - lo).length();
    if !(tol > 0.0 && tol.is_finite()) {
        return open;
    }
    let cell = |p: DVec3| ((p - lo) / tol).floor().as_i64vec3();
    let mut grid: std::collections::HashMap<glam::I64Vec3, Vec<u32>> = std::collections::HashMap::new();
    for (v, p) in points.iter().enumerate() {
        if used[v] {
            grid.entry(cell(*p)).or_default().push(v as u32);
        }
    }
    // (0 at the open edge else 1, distance, first, second): the smallest.
    let mut best: Option<(u8, f64, u32, u32)> = None;
    let mut pairs = 0;
    for (v, p) in points.iter().enumerate() {
        if !used[v] {
            continue;
        }
        let c = cell(*p);
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let Some(near) = grid.get(&(c + glam::I64Vec3::new(dx, dy, dz))) else {
                        continue;
                    };
                    for &w in near {
                        if w as usize <= v {
                            continue;
                        }
                        let d = (points[w as usize] - *p).length();
                        if d > tol {
                            continue;
                        }
                        pairs += 1;
                        let at_edge = edge.contains(&(v as u32)) || edge.contains(&w);
                        let key = (u8::from(!at_edge), d, v as u32, w);
                        if best.is_none_or(|b| key < b) {
                            best = Some(key);
                        }
                    }
                }
            }
        }
    }
    match best {
        Some((_, distance, first, second)) => SurfaceError::NearDuplicateVertices {
            defect: Box::new(open),
            first,
            second,
            coords: [
                points[first as usize].to_array(),
                points[second as usize].to_array(),
            ],
            distance,
            pairs,
            tolerance: tol,
        },
        None => open,
    }
}

/// Validate and classify a triangulated surface. `triangles` index `points`
/// (0-based); `tri_refs` holds one surface id per triangle. Each defect is
/// reported as the [`SurfaceError`] naming the first place it occurs.
pub fn validate_surface(
    points: &[DVec3],
    triangles: &[[u32; 3]],
    tri_refs: &[i32],
    opts: &SurfaceOptions,
) -> Result<Surface, SurfaceError> {
    if tri_refs.len() != triangles.len() {
        return Err(SurfaceError::RefCount {
            triangles: triangles.len(),
            refs: tri_refs.len(),
        });
    }
    if triangles.is_empty() {
        return Err(SurfaceError::Empty);
    }
    let raw: Vec<[f64; 3]> = points.iter().map(|p| p.to_array()).collect();
    cvdt_predicates::validate_points(&raw)?;
    for (t, tri) in triangles.iter().enumerate() {
        if let Some(&vertex) = tri.iter().find(|&&v| v as usize >= points.len()) {
            return Err(SurfaceError::IndexOutOfRange {
                triangle: t,
                vertex,
                num_points: points.len(),
            });
        }
    }
    for (t, tri) in triangles.iter().enumerate() {
        let [a, b, c] = tri.map(|v| &raw[v as usize]);
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0] || collinear(a, b, c) {
            return Err(SurfaceError::ZeroArea {
                triangle: t,
                verts: *tri,
                coords: [*a, *b, *c],
            });
        }
    }
    // An open or non-manifold surface whose cause is an unwelded seam is
    // reported as the duplicate vertices (coincident vertices on a closed
    // surface are left to the intersection test: shells touching there);
    // an open one with nearly coincident vertices says so too.
    let topo = topology::build(points, triangles).map_err(|e| match duplicate_vertices(&raw, triangles) {
        Err(dup) => dup,
        // Open, and no vertex exactly doubled: name vertices nearly so.
        Ok(()) => near_duplicates(points, triangles, e),
    })?;
    intersect::check(points, triangles, &topo.tri_shell)?;
    let shells = nesting::classify(points, triangles, &topo.shells)?;
    let num_regions = shells.iter().map(|s| s.inside_region).max().unwrap_or(0);
    let features = features::compute(points, triangles, tri_refs, &topo.neighbours, opts);
    Ok(Surface {
        points: points.to_vec(),
        triangles: triangles.to_vec(),
        tri_refs: tri_refs.to_vec(),
        neighbours: topo.neighbours,
        tri_shell: topo.tri_shell,
        shell_tris: topo.shells,
        shells,
        num_regions,
        features,
    })
}

impl Surface {
    /// The input points (including any no triangle uses).
    pub fn points(&self) -> &[DVec3] {
        &self.points
    }

    /// The input triangles, 0-based.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Surface reference of each triangle.
    pub fn tri_refs(&self) -> &[i32] {
        &self.tri_refs
    }

    /// `neighbours()[t][i]`: the triangle across edge `i` = (`v[i]`, `v[i+1]`) of `t`.
    pub fn neighbours(&self) -> &[[u32; 3]] {
        &self.neighbours
    }

    /// Number of shells (edge-connected components).
    pub fn num_shells(&self) -> usize {
        self.shells.len()
    }

    /// Shell of each triangle. Shells are numbered in the order of their
    /// smallest triangle.
    pub fn tri_shell(&self) -> &[u32] {
        &self.tri_shell
    }

    /// The triangles of shell `s`, increasing.
    pub fn shell_triangles(&self, s: u32) -> &[u32] {
        &self.shell_tris[s as usize]
    }

    /// Nesting and classification of each shell.
    pub fn shells(&self) -> &[ShellInfo] {
        &self.shells
    }

    /// Number of regions with tetrahedra: each outer shell, inclusion and
    /// island bounds its own; the outer shells' are 1.. in shell order (the
    /// matrix is 1), then the inclusions' and islands' in shell order. 0
    /// ([`cvdt_tetmesh::EXTERIOR`]) is outside and in cavities.
    pub fn num_regions(&self) -> u32 {
        self.num_regions
    }

    /// `[behind, in front]`: the regions on the two sides of triangle `t`
    /// (behind its normal `(b - a) × (c - a)`, and in front of it).
    pub fn triangle_regions(&self, t: u32) -> [u32; 2] {
        let s = &self.shells[self.tri_shell[t as usize] as usize];
        [s.inside_region, s.outside_region]
    }

    /// Planar patch of each triangle (see the module docs of `features`).
    pub fn tri_planar_patch(&self) -> &[u32] {
        &self.features.planar_patch
    }

    /// Number of planar patches.
    pub fn num_planar_patches(&self) -> u32 {
        self.features.num_planar_patches
    }

    /// Smooth patch (component bounded by feature edges) of each triangle.
    pub fn tri_smooth_patch(&self) -> &[u32] {
        &self.features.smooth_patch
    }

    /// Number of smooth patches.
    pub fn num_smooth_patches(&self) -> u32 {
        self.features.num_smooth_patches
    }

    /// Feature edges as `[lo, hi]` vertex pairs, sorted.
    pub fn feature_edges(&self) -> &[[u32; 2]] {
        &self.features.feature_edges
    }

    /// Feature curves as vertex chains (closed loops repeat their first vertex).
    pub fn feature_curves(&self) -> &[Vec<u32>] {
        &self.features.feature_curves
    }

    /// Class of each vertex: `Fixed` (corner), `FeatureEdge`,
    /// `Surface(smooth patch)`, or `Interior` for a point no triangle uses.
    pub fn vert_kinds(&self) -> &[VertKind] {
        &self.features.vert_kinds
    }

    /// Vertices of class `Fixed` (corners), increasing.
    pub fn corners(&self) -> Vec<u32> {
        (0..self.points.len() as u32)
            .filter(|&v| self.features.vert_kinds[v as usize] == VertKind::Fixed)
            .collect()
    }
}
