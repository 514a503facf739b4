//! Boundary treatment of candidate mass centres (Du–Wang 2003 §4.3).
//!
//! A candidate outside its vertex's region is deleted. A candidate closer
//! to the region's boundary than `boundary_distance · H(candidate)` is
//! projected onto the nearest boundary face (the closest point on the
//! triangles of the mesh boundary, found by a local breadth-first search
//! over the tetrahedra within that distance); `B`, the vertex of that face
//! nearest to the projection, decides. If `B` is fixed (the driver's
//! `movable` test: every vertex in the fixed-boundary mode, corners,
//! Steiner points, curved parts) the candidate is deleted. Otherwise the
//! decision [`NearBoundary::MoveBoundary`] goes back to the driver, which
//! moves `B` to the projection of the midpoint of `B` and the projection
//! and re-recovers the boundary ([`crate::surface_move`]).

use crate::cell::RegionSel;
use crate::umbrella::{Umbrella, Umbrellas};
use cvdt_predicates::{orient3d, Sign};
use cvdt_sizing::closest_point_on_triangle;
use cvdt_tetmesh::{TetMesh, VertId, VertKind};
use glam::DVec3;

/// What to do with a candidate near the boundary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NearBoundary {
    /// Far enough from the boundary: insert it.
    Keep,
    /// Delete the candidate: the nearest boundary vertex is fixed.
    Drop,
    /// Delete the candidate and move the (movable) boundary vertex `vertex`
    /// towards `projection` (§4.3 projection and merging).
    MoveBoundary {
        /// The boundary vertex `B`.
        vertex: VertId,
        /// The projection `P_N` of the candidate on the boundary.
        projection: DVec3,
    },
}

/// The §4.3 decision for a candidate `c` inside region `sel`: the nearest
/// point of the region's boundary within `radius` ([`BoundaryIndex`]), and
/// `B`, the vertex of that boundary face nearest to it. `movable(B)`
/// overrides the vertex kind when given.
pub(crate) fn decide(
    mesh: &TetMesh,
    index: &BoundaryIndex,
    c: DVec3,
    sel: RegionSel,
    radius: f64,
    movable: Option<&(dyn Fn(VertId) -> bool + Sync)>,
) -> NearBoundary {
    if radius <= 0.0 {
        return NearBoundary::Keep;
    }
    match index.nearest(c, sel, radius) {
        None => NearBoundary::Keep,
        Some((q, b)) if movable.is_some_and(|m| m(b)) => NearBoundary::MoveBoundary {
            vertex: b,
            projection: q,
        },
        Some(_) if movable.is_some() => NearBoundary::Drop,
        Some((q, b)) => match mesh.vert_kind(b) {
            VertKind::Fixed | VertKind::Interior => NearBoundary::Drop,
            VertKind::FeatureEdge | VertKind::Surface(_) => NearBoundary::MoveBoundary {
                vertex: b,
                projection: q,
            },
        },
    }
}

/// The faces between regions (and between the domain and the exterior) of
/// a mesh, bucketed in a uniform grid for distance queries. Constrained
/// insertion never changes these faces (cavities stop at constrained faces
/// and inherit their region), so the index of the stored boundary
/// tetrahedralization serves every Lloyd iteration.
#[derive(Debug, Clone)]
pub(crate) struct BoundaryIndex {
    tris: Vec<[DVec3; 3]>,
    /// Vertex ids of each triangle.
    verts: Vec<[VertId; 3]>,
    /// Regions on the two sides of each triangle.
    sides: Vec<(u32, u32)>,
    /// Plane of each triangle: equal ids mean exactly coplanar triangles
    /// (the converse may fail, which only costs a slower path).
    plane: Vec<u32>,
    /// The first triangle of each plane id.
    plane_rep: Vec<u32>,
    /// A ball around each triangle (centroid, largest vertex distance): a
    /// lower bound of the distance from any point, to skip far triangles.
    balls: Vec<(DVec3, f64)>,
    lo: DVec3,
    inv_cell: f64,
    dims: [usize; 3],
    /// CSR buckets: `cell_start[c]..cell_start[c + 1]` in `cell_tris`.
    cell_start: Vec<u32>,
    cell_tris: Vec<u32>,
    /// The first grid cell of each triangle's box, per axis.
    first_cell: Vec<[u8; 3]>,
    /// The last grid cell of each triangle's box, per axis.
    last_cell: Vec<[u8; 3]>,
    /// The bounding box of each triangle.
    boxes: Vec<(DVec3, DVec3)>,
    /// Per grid cell, the Chebyshev distance in cells to the nearest cell
    /// holding a triangle (capped at 255), so that a clearance search skips
    /// the empty rings around its point, or the whole search.
    empty_rings: Vec<u8>,
    /// The umbrella of every vertex on the domain's outer boundary.
    umbrellas: Umbrellas,
}

impl BoundaryIndex {
    /// Index the region-changing faces of `mesh`.
    pub(crate) fn new(mesh: &TetMesh) -> BoundaryIndex {
        let mut tris = Vec::new();
        let mut verts = Vec::new();
        let mut sides = Vec::new();
        for t in mesh.finite_tets() {
            let r = mesh.region(t);
            for i in 0..4 {
                let n = mesh.adj(t, i).tet();
                let rn = mesh.region(n);
                if rn == r || (!mesh.is_hull(n) && n < t) {
                    continue;
                }
                let f = mesh.face_verts(t, i);
                tris.push(f.map(|v| mesh.point(v)));
                verts.push(f);
                sides.push((r, rn));
            }
        }
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        let mut extents = Vec::with_capacity(tris.len());
        for t in &tris {
            for p in t {
                lo = lo.min(*p);
                hi = hi.max(*p);
            }
            let (tlo, thi) = (t[0].min(t[1]).min(t[2]), t[0].max(t[1]).max(t[2]));
            extents.push((thi - tlo).max_element());
        }
        if tris.is_empty() {
            lo = DVec3::ZERO;
            hi = DVec3::ONE;
        }
        let ext = (hi - lo).max_element().max(f64::MIN_POSITIVE);
        // Cells a little larger than a typical triangle's box: the median
        // box's, not the mean's, which large triangles dominate where the
        // sizes vary (paper3_inclusions: the cube's faces against the
        // spheres' fine triangles; with the mean, a search near a sphere met
        // 38 triangles for every one in its box); and boxes, not areas
        // (twice the square root of the median area before): a fan of long
        // thin triangles had cells so small that each triangle filled
        // thousands of them, and its Lloyd took 4 s an iteration in the
        // clearance searches (0.1 s now).
        extents.sort_unstable_by(f64::total_cmp);
        let typical = extents.get(extents.len() / 2).copied().unwrap_or(0.0);
        let cell = (1.3 * typical).max(ext / 128.0);
        let inv_cell = 1.0 / cell;
        let dims = [0, 1, 2].map(|a| (((hi[a] - lo[a]) * inv_cell) as usize + 1).min(129));
        let cell_of = |p: DVec3| -> [usize; 3] {
            [0, 1, 2].map(|a| (((p[a] - lo[a]) * inv_cell).max(0.0) as usize).min(dims[a] - 1))
        };
        let ncell = dims[0] * dims[1] * dims[2];
        let mut pairs: Vec<(u32, u32)> = Vec::new();
        let mut first_cell = Vec::with_capacity(tris.len());
        let mut last_cell = Vec::with_capacity(tris.len());
        for (k, t) in tris.iter().enumerate() {
            let a = cell_of(t[0].min(t[1]).min(t[2]));
            first_cell.push(a.map(|i| i as u8));
            let b = cell_of(t[0].max(t[1]).max(t[2]));
            last_cell.push(b.map(|i| i as u8));
            for x in a[0]..=b[0] {
                for y in a[1]..=b[1] {
                    for z in a[2]..=b[2] {
                        pairs.push((((z * dims[1] + y) * dims[0] + x) as u32, k as u32));
                    }
                }
            }
        }
        pairs.sort_unstable();
        let mut cell_start = vec![0u32; ncell + 1];
        for &(c, _) in &pairs {
            cell_start[c as usize + 1] += 1;
        }
        for c in 0..ncell {
            cell_start[c + 1] += cell_start[c];
        }
        let cell_tris = pairs.into_iter().map(|(_, k)| k).collect();
        let empty_rings = empty_rings(&cell_start, dims);
        let (plane, plane_rep) = plane_ids(&tris);
        let tris_boxes = tris
            .iter()
            .map(|t| (t[0].min(t[1]).min(t[2]), t[0].max(t[1]).max(t[2])))
            .collect();
        let balls = tris
            .iter()
            .map(|t| {
                let c = (t[0] + t[1] + t[2]) / 3.0;
                let r = t.iter().map(|&p| (p - c).length()).fold(0.0, f64::max);
                (c, r)
            })
            .collect();
        let mut index = BoundaryIndex {
            tris,
            verts,
            sides,
            plane,
            plane_rep,
            balls,
            lo,
            inv_cell,
            dims,
            cell_start,
            cell_tris,
            first_cell,
            last_cell,
            boxes: tris_boxes,
            empty_rings,
            umbrellas: Umbrellas::default(),
        };
        index.umbrellas = Umbrellas::new(&index.tris, &index.verts, &index.sides, |v, z, reach| {
            index.clearance_from(z, RegionSel::Domain, reach, Some(v))
        });
        index
    }

    /// The umbrella of `v` for [`RegionSel::Domain`], when `v` lies on a
    /// face between the domain and the exterior ([`crate::umbrella`]).
    pub(crate) fn umbrella(&self, v: VertId) -> Option<Umbrella<'_>> {
        self.umbrellas.get(v)
    }

    /// The nearest point within `radius` of `z` on a face separating a region
    /// `sel` holds from one it does not, and the vertex of that face nearest
    /// to the point (ties to the smaller id).
    pub(crate) fn nearest(&self, z: DVec3, sel: RegionSel, radius: f64) -> Option<(DVec3, VertId)> {
        let mut best: Option<(f64, DVec3, u32)> = None;
        self.for_near(z - DVec3::splat(radius), z + DVec3::splat(radius), sel, |k| {
            let (q, _) = closest_point_on_triangle(z, self.tris[k]);
            let d = (q - z).length();
            if d < radius && !matches!(best, Some((bd, _, bk)) if (bd, bk) <= (d, k as u32)) {
                best = Some((d, q, k as u32));
            }
        });
        best.map(|(_, q, k)| {
            let (t, v) = (&self.tris[k as usize], &self.verts[k as usize]);
            let mut b = 0;
            for i in 1..3 {
                let (di, db) = ((t[i] - q).length_squared(), (t[b] - q).length_squared());
                if di < db || (di == db && v[i] < v[b]) {
                    b = i;
                }
            }
            (q, v[b])
        })
    }

    /// Call `f` once with every relevant triangle in the grid cells meeting
    /// the box, in the order of the cells (x outermost) where each is first
    /// met.
    fn for_near(&self, lo: DVec3, hi: DVec3, sel: RegionSel, mut f: impl FnMut(usize)) {
        if self.tris.is_empty() {
            return;
        }
        let cell = |x: f64, a: usize| -> usize {
            (((x - self.lo[a]) * self.inv_cell).max(0.0) as usize).min(self.dims[a] - 1)
        };
        let a = [0, 1, 2].map(|k| cell(lo[k], k));
        let b = [0, 1, 2].map(|k| cell(hi[k], k));
        for x in a[0]..=b[0] {
            for y in a[1]..=b[1] {
                for zc in a[2]..=b[2] {
                    let c = (zc * self.dims[1] + y) * self.dims[0] + x;
                    let range = self.cell_start[c] as usize..self.cell_start[c + 1] as usize;
                    for &k in &self.cell_tris[range] {
                        // A triangle spanning several cells is first met in
                        // the corner cell of its cells within the box.
                        let first = self.first_cell[k as usize];
                        if (x, y, zc)
                            != (
                                a[0].max(first[0] as usize),
                                a[1].max(first[1] as usize),
                                a[2].max(first[2] as usize),
                            )
                        {
                            continue;
                        }
                        let (r0, r1) = self.sides[k as usize];
                        if sel.holds(r0) != sel.holds(r1) {
                            f(k as usize);
                        }
                    }
                }
            }
        }
    }

    /// The distance from `z` to the nearest indexed face separating a
    /// region `sel` holds from one it does not, capped at `reach`. Exact up
    /// to floating-point rounding of the closest-point computation.
    pub(crate) fn clearance(&self, z: DVec3, sel: RegionSel, reach: f64) -> f64 {
        self.clearance_from(z, sel, reach, None)
    }

    /// [`BoundaryIndex::clearance`] leaving out the faces through `skip`.
    ///
    /// Where `reach` spans few grid cells, a search of the box `z ± reach`;
    /// where it spans many (large tetrahedra next to a surface kept coarse:
    /// their Lloyd cells reach far), the grid in rings of cells around
    /// `z`'s, nearest first, stopping once a ring is farther than the
    /// nearest face found, so that the cost follows the distance to the
    /// boundary, not `reach` (a fan of long thin triangles: 4 s per Lloyd
    /// iteration in the box searches). Both are the exact minimum over the
    /// same triangles, whatever the order of the visit.
    fn clearance_from(&self, z: DVec3, sel: RegionSel, reach: f64, skip: Option<VertId>) -> f64 {
        if reach.is_nan() || reach <= 0.0 {
            return 0.0;
        }
        if let Some(c) = self.cell_containing((z - self.lo) * self.inv_cell) {
            // Rings nearer than `empty` hold no triangle, so no ring search
            // (nor box search) finds a face nearer than `empty - 1.5` cells.
            let empty = self.empty_rings[(c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]] as usize;
            if (empty as f64 - 1.5) / self.inv_cell >= reach {
                return reach;
            }
            if reach * self.inv_cell > 3.0 {
                return self.clearance_in_rings(z, sel, reach, skip, c, empty);
            }
        }
        let mut best = reach;
        self.for_near(z - DVec3::splat(reach), z + DVec3::splat(reach), sel, |k| {
            self.closer(z, sel, skip, k, &mut best);
        });
        best
    }

    /// The ring search of [`BoundaryIndex::clearance_from`] from `z`'s cell
    /// `c`, from ring `first` (the rings inside it are empty).
    fn clearance_in_rings(
        &self,
        z: DVec3,
        sel: RegionSel,
        reach: f64,
        skip: Option<VertId>,
        c: [usize; 3],
        first: usize,
    ) -> f64 {
        let cell = 1.0 / self.inv_cell;
        let mut best = reach;
        let kmax = (0..3)
            .map(|a| c[a].max(self.dims[a] - 1 - c[a]))
            .max()
            .unwrap_or(0);
        for k in first..=kmax {
            // A cell of ring `k` is at least `k - 1` cells from `z` along
            // one axis; half a cell more covers the rounding of the cells of
            // `z` and of the triangles however far from the origin.
            if (k as f64 - 1.5) * cell >= best {
                break;
            }
            self.for_ring(c, k, |cell, at| {
                let range = self.cell_start[cell] as usize..self.cell_start[cell + 1] as usize;
                for &t in &self.cell_tris[range] {
                    // A triangle is visited once: in the cell of its box
                    // nearest to `c`, which is in the first ring it meets.
                    let (lo, hi) = (self.first_cell[t as usize], self.last_cell[t as usize]);
                    if (0..3).all(|a| c[a].clamp(lo[a] as usize, hi[a] as usize) == at[a]) {
                        self.closer(z, sel, skip, t as usize, &mut best);
                    }
                }
            });
        }
        best
    }

    /// Lower `best` to the distance from `z` to triangle `k` when that is
    /// smaller, `k` separates `sel` from the rest, and no vertex of `k` is
    /// `skip`.
    fn closer(&self, z: DVec3, sel: RegionSel, skip: Option<VertId>, k: usize, best: &mut f64) {
        let (r0, r1) = self.sides[k];
        if sel.holds(r0) == sel.holds(r1) || skip.is_some_and(|v| self.verts[k].contains(&v)) {
            return;
        }
        // Skip a triangle whose ball is farther than the best so far, with
        // a margin far above the rounding of either distance, so that the
        // minimum is the one the full search finds.
        // Compared squared (both sides are non-negative): no square root
        // for the triangles left out.
        let (c, r) = self.balls[k];
        let far = r + *best * (1.0 + 1e-9);
        if (c - z).length_squared() > far * far {
            return;
        }
        let (q, _) = closest_point_on_triangle(z, self.tris[k]);
        *best = best.min((q - z).length());
    }

    /// The grid cell of a point at `rel` (grid coordinates), when the
    /// point lies in the grid.
    fn cell_containing(&self, rel: DVec3) -> Option<[usize; 3]> {
        let mut c = [0; 3];
        for a in 0..3 {
            // Written so that a NaN fails.
            if !(rel[a] >= 0.0 && rel[a] < self.dims[a] as f64) {
                return None;
            }
            c[a] = (rel[a] as usize).min(self.dims[a] - 1);
        }
        Some(c)
    }

    /// Call `f` with the index and the coordinates of every grid cell at
    /// Chebyshev distance exactly `k` from cell `c`.
    fn for_ring(&self, c: [usize; 3], k: usize, mut f: impl FnMut(usize, [usize; 3])) {
        let range = |a: usize| c[a].saturating_sub(k)..=(c[a] + k).min(self.dims[a] - 1);
        let on_ring = |i: usize, a: usize| i + k == c[a] || i == c[a] + k;
        for zc in range(2) {
            let z_ring = on_ring(zc, 2);
            for y in range(1) {
                let base = (zc * self.dims[1] + y) * self.dims[0];
                if z_ring || on_ring(y, 1) {
                    for x in range(0) {
                        f(base + x, [x, y, zc]);
                    }
                } else {
                    // Only the two ends of the row are on the ring.
                    if c[0] >= k {
                        f(base + c[0] - k, [c[0] - k, y, zc]);
                    }
                    if k > 0 && c[0] + k < self.dims[0] {
                        f(base + c[0] + k, [c[0] + k, y, zc]);
                    }
                }
            }
        }
    }

    /// The thickness of the region at `z` across its nearest boundary face:
    /// the distance to the nearest boundary point `q1` plus the distance to
    /// the nearest point within 60° of straight ahead of `z` (seen from
    /// `q1`) on a face that faces back towards `z` within 60° — the opposite
    /// wall; faces meeting `q1`'s at a right-angled edge or corner of the
    /// domain, and faces of a step (facing the same way as `q1`'s), are
    /// left out (60°, not less: near the edges of a thin shell the
    /// direction from the nearest point is diagonal).
    /// Infinite when either is farther than `reach` (or `z` is on the
    /// boundary).
    pub(crate) fn thickness(&self, z: DVec3, sel: RegionSel, reach: f64) -> f64 {
        if reach.is_nan() || reach <= 0.0 {
            return f64::INFINITY;
        }
        let Some((q1, _)) = self.nearest(z, sel, reach) else {
            return f64::INFINITY;
        };
        let d1 = (z - q1).length();
        if d1 == 0.0 {
            return f64::INFINITY;
        }
        let n = (z - q1) / d1;
        let mut best = reach;
        self.for_near(z - DVec3::splat(reach), z + DVec3::splat(reach), sel, |k| {
            // The face's normal points into the region on its first side;
            // the opposite wall faces back towards `z`, and lies within 60°
            // of straight across.
            let t = self.tris[k];
            let mut inward = (t[1] - t[0]).cross(t[2] - t[0]);
            if !sel.holds(self.sides[k].0) {
                inward = -inward;
            }
            let len = inward.length();
            if len.is_nan() || len <= 0.0 || inward.dot(n) > -0.5 * len {
                return;
            }
            let (q, _) = closest_point_on_triangle(z, t);
            let d = (q - z).length();
            if d < best && (q - z).dot(n) >= 0.5 * d {
                best = d;
            }
        });
        if best >= reach {
            f64::INFINITY
        } else {
            d1 + best
        }
    }

    /// How the tetrahedron `s` meets the faces separating a region `sel`
    /// holds from one it does not (separating-axis test of each indexed
    /// triangle near `s`: the four face normals of `s`, the triangle normal
    /// and the 18 edge–edge cross products; touching counts as meeting and
    /// degenerate axes never separate, so the answer errs towards
    /// [`Crossing::Complex`]).
    pub(crate) fn crossing(&self, s: &[DVec3; 4], sel: RegionSel) -> Crossing {
        let lo = s[0].min(s[1]).min(s[2]).min(s[3]);
        let hi = s[0].max(s[1]).max(s[2]).max(s[3]);
        if !(lo.is_finite() && hi.is_finite()) || (hi - lo).max_element() * self.inv_cell > 16.0 {
            return Crossing::Complex;
        }
        let mut out = Crossing::None;
        self.for_near(lo, hi, sel, |k| self.cross(s, lo, hi, k, &mut out));
        out
    }

    /// [`BoundaryIndex::crossing`] among the faces `faces`, gathered by
    /// [`BoundaryIndex::faces_in_box`] (without `skip`) for a box holding
    /// `s`: the same faces meet `s`, so the answer is the same, but the
    /// grid is searched once for the six sub-tetrahedra of a cell in one
    /// tetrahedron instead of once for each.
    pub(crate) fn crossing_among(&self, s: &[DVec3; 4], faces: &[u32]) -> Crossing {
        let lo = s[0].min(s[1]).min(s[2]).min(s[3]);
        let hi = s[0].max(s[1]).max(s[2]).max(s[3]);
        if !(lo.is_finite() && hi.is_finite()) || (hi - lo).max_element() * self.inv_cell > 16.0 {
            return Crossing::Complex;
        }
        let mut out = Crossing::None;
        for &k in faces {
            self.cross(s, lo, hi, k as usize, &mut out);
        }
        out
    }

    /// One face `k` in [`BoundaryIndex::crossing`] of `s` (box `lo..hi`):
    /// `out` updated when the face meets `s`.
    #[inline]
    fn cross(&self, s: &[DVec3; 4], lo: DVec3, hi: DVec3, k: usize, out: &mut Crossing) {
        if *out == Crossing::Complex {
            return;
        }
        if matches!(*out, Crossing::Plane(_, id) if id == self.plane[k]) {
            // Same plane as a face already met: cannot change the answer.
            return;
        }
        let t = &self.tris[k];
        let (tlo, thi) = self.boxes[k];
        if tlo.cmpgt(hi).any() || thi.cmplt(lo).any() || !tet_meets_triangle(s, t) {
            return;
        }
        // A plane is reported by its first triangle, whatever the order
        // of the search (so the grid's cell size cannot change results).
        *out = match *out {
            Crossing::None => {
                let id = self.plane[k];
                Crossing::Plane(self.tris[self.plane_rep[id as usize] as usize], id)
            }
            _ => Crossing::Complex,
        };
    }

    /// Whether a face separating a region `sel` holds from one it does not,
    /// and not through the vertex `skip`, meets the interior of the
    /// tetrahedron `s` (faces that only touch it do not count, see
    /// [`tet_interior_meets_triangle`]); true, as the
    /// cautious answer, when `s` is too large for a grid search. When
    /// false, the interior of `s` (open and connected) holds no boundary
    /// point, so lies in the region or outside it, wholly. This is what
    /// decides the cells of boundary vertices: their sub-tetrahedra touch
    /// the boundary faces at the vertex, so [`BoundaryIndex::crossing`]
    /// finds several planes wherever the surface is curved.
    pub(crate) fn meets_interior(&self, s: &[DVec3; 4], sel: RegionSel, skip: Option<VertId>) -> bool {
        let lo = s[0].min(s[1]).min(s[2]).min(s[3]);
        let hi = s[0].max(s[1]).max(s[2]).max(s[3]);
        if !(lo.is_finite() && hi.is_finite()) || (hi - lo).max_element() * self.inv_cell > 16.0 {
            return true;
        }
        let mut meets = false;
        self.for_near(lo, hi, sel, |k| {
            if meets {
                return;
            }
            if skip.is_some_and(|v| self.verts[k].contains(&v)) {
                return;
            }
            let t = &self.tris[k];
            let tlo = t[0].min(t[1]).min(t[2]);
            let thi = t[0].max(t[1]).max(t[2]);
            // Boxes that only touch cannot hold an interior point of `s`.
            if tlo.cmpge(hi).any() || thi.cmple(lo).any() {
                return;
            }
            meets = tet_interior_meets_triangle(s, t);
        });
        meets
    }

    /// The faces separating a region `sel` holds from one it does not, not
    /// through the vertex `skip`, whose boxes overlap the box of `pts`, into
    /// `out`; false (and `out` empty) when that box is too large for a grid
    /// search.
    pub(crate) fn faces_in_box(
        &self,
        pts: &[DVec3],
        sel: RegionSel,
        skip: Option<VertId>,
        out: &mut Vec<u32>,
    ) -> bool {
        out.clear();
        let lo = pts.iter().fold(DVec3::splat(f64::INFINITY), |a, &p| a.min(p));
        let hi = pts.iter().fold(DVec3::splat(f64::NEG_INFINITY), |a, &p| a.max(p));
        if !(lo.is_finite() && hi.is_finite()) || (hi - lo).max_element() * self.inv_cell > 16.0 {
            return false;
        }
        self.for_near(lo, hi, sel, |k| {
            let (tlo, thi) = self.boxes[k];
            if tlo.cmple(hi).all() && thi.cmpge(lo).all() && !skip.is_some_and(|v| self.verts[k].contains(&v))
            {
                out.push(k as u32);
            }
        });
        true
    }

    /// Whether one of the faces `faces` meets the interior of the
    /// tetrahedron `s` ([`BoundaryIndex::meets_interior`]).
    pub(crate) fn faces_meet_interior(&self, s: &[DVec3; 4], faces: &[u32]) -> bool {
        let lo = s[0].min(s[1]).min(s[2]).min(s[3]);
        let hi = s[0].max(s[1]).max(s[2]).max(s[3]);
        faces.iter().any(|&k| {
            let (tlo, thi) = self.boxes[k as usize];
            // Boxes that only touch cannot hold an interior point of `s`.
            tlo.cmplt(hi).all()
                && thi.cmpgt(lo).all()
                && tet_interior_meets_triangle(s, &self.tris[k as usize])
        })
    }
}

/// Per cell of a grid of `dims` cells with the CSR bucket starts
/// `cell_start`, the Chebyshev distance in cells to the nearest non-empty
/// cell, capped at 255 (all 255 for an empty grid): a breadth-first search
/// over the 26 neighbours from every non-empty cell at once, each step one
/// ring further.
fn empty_rings(cell_start: &[u32], dims: [usize; 3]) -> Vec<u8> {
    let n = dims[0] * dims[1] * dims[2];
    let mut dist = vec![u8::MAX; n];
    let mut front: Vec<usize> = (0..n).filter(|&c| cell_start[c + 1] > cell_start[c]).collect();
    for &c in &front {
        dist[c] = 0;
    }
    let mut next = Vec::new();
    let mut d = 0u8;
    while !front.is_empty() && d < u8::MAX - 1 {
        d += 1;
        next.clear();
        for &c in &front {
            let (x, y, z) = (c % dims[0], (c / dims[0]) % dims[1], c / (dims[0] * dims[1]));
            for zc in z.saturating_sub(1)..=(z + 1).min(dims[2] - 1) {
                for yc in y.saturating_sub(1)..=(y + 1).min(dims[1] - 1) {
                    for xc in x.saturating_sub(1)..=(x + 1).min(dims[0] - 1) {
                        let m = (zc * dims[1] + yc) * dims[0] + xc;
                        if dist[m] == u8::MAX {
                            dist[m] = d;
                            next.push(m);
                        }
                    }
                }
            }
        }
        std::mem::swap(&mut front, &mut next);
    }
    dist
}

/// How a tetrahedron meets a region's boundary ([`BoundaryIndex::crossing`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Crossing {
    /// It meets no boundary face: a connected set holding a point of the
    /// region and no boundary point lies in the region.
    None,
    /// Every boundary face it meets lies in the plane of this triangle
    /// (same plane id, decided exactly when the index was built). Then the tetrahedron minus the plane has at most
    /// two parts, each without boundary points: the part on the side of a
    /// region point lies in the region, the other outside it.
    Plane([DVec3; 3], u32),
    /// Anything else.
    Complex,
}

/// Group exactly coplanar triangles: candidates share a rounded
/// normalised plane key, and join a group only if all three vertices are
/// exactly (`orient3d` Zero) on the group's first triangle. Also the
/// first triangle of each group.
fn plane_ids(tris: &[[DVec3; 3]]) -> (Vec<u32>, Vec<u32>) {
    use std::collections::HashMap;
    let mut groups: HashMap<[i64; 4], Vec<u32>> = HashMap::new();
    let mut reps: Vec<usize> = Vec::new();
    let mut ids = Vec::with_capacity(tris.len());
    for (k, t) in tris.iter().enumerate() {
        let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero();
        // Orientation-free key: the sign makes the first non-zero component positive.
        let n = if n.x < 0.0 || (n.x == 0.0 && (n.y < 0.0 || (n.y == 0.0 && n.z < 0.0))) {
            -n
        } else {
            n
        };
        let q = |x: f64| (x * 1e6).round() as i64;
        let key = [q(n.x), q(n.y), q(n.z), q(n.dot(t[0]))];
        let list = groups.entry(key).or_default();
        let found = list.iter().copied().find(|&g| {
            let r = &tris[reps[g as usize]];
            let (a, b, c) = (r[0].to_array(), r[1].to_array(), r[2].to_array());
            t.iter()
                .all(|p| orient3d(&a, &b, &c, &p.to_array()) == Sign::Zero)
        });
        let id = match found {
            Some(g) => g,
            None => {
                reps.push(k);
                let g = reps.len() as u32 - 1;
                list.push(g);
                g
            }
        };
        ids.push(id);
    }
    let reps = reps.into_iter().map(|k| k as u32).collect();
    (ids, reps)
}

/// Separating-axis test between a tetrahedron and a triangle (closed sets).
fn tet_meets_triangle(s: &[DVec3; 4], t: &[DVec3; 3]) -> bool {
    !separated_by_an_axis(s, t, |_, a, b| a < b)
}

/// Relative slack of [`tet_interior_meets_triangle`]: well above the
/// rounding of the constructions (a circumcentre within twice the largest
/// coordinate of its simplex's vertices is off its plane by a few ulps of
/// that coordinate) and of the projections.
const TOUCH_SLACK: f64 = 1e-13;

/// Whether the triangle `t` meets the interior of the tetrahedron `s`:
/// separating-axis test for sets that may touch (the candidate axes, face
/// normals and edge–edge cross products, are the facet normals of the
/// Minkowski difference, so one of them separates whenever the interior
/// misses the triangle), up to [`TOUCH_SLACK`] times the largest
/// coordinate. Touching along a shared vertex, edge or plane does not
/// count; degenerate axes never separate.
fn tet_interior_meets_triangle(s: &[DVec3; 4], t: &[DVec3; 3]) -> bool {
    let m = s
        .iter()
        .chain(t)
        .map(|p| p.abs().max_element())
        .fold(0.0, f64::max);
    let slack = TOUCH_SLACK * m;
    !separated_by_an_axis(s, t, |axis, a, b| a <= b + slack * axis.length())
}

/// Whether one of the separating-axis candidates of `s` and `t` separates
/// them: `below(axis, hi, lo)` decides whether the interval ending at `hi`
/// lies below the one starting at `lo`. A zero or non-finite axis never
/// separates.
fn separated_by_an_axis(s: &[DVec3; 4], t: &[DVec3; 3], below: impl Fn(DVec3, f64, f64) -> bool) -> bool {
    let separated = |axis: DVec3| -> bool {
        if axis == DVec3::ZERO || !axis.is_finite() {
            return false;
        }
        let (mut a0, mut a1) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in s {
            let d = axis.dot(*p);
            a0 = a0.min(d);
            a1 = a1.max(d);
        }
        let (mut b0, mut b1) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in t {
            let d = axis.dot(*p);
            b0 = b0.min(d);
            b1 = b1.max(d);
        }
        below(axis, a1, b0) || below(axis, b1, a0)
    };
    let te = [
        s[1] - s[0],
        s[2] - s[0],
        s[3] - s[0],
        s[2] - s[1],
        s[3] - s[1],
        s[3] - s[2],
    ];
    let tr = [t[1] - t[0], t[2] - t[1], t[0] - t[2]];
    if separated(tr[0].cross(tr[1])) {
        return true;
    }
    // Face normals of the tetrahedron.
    for n in [
        te[0].cross(te[1]),
        te[0].cross(te[2]),
        te[1].cross(te[2]),
        te[3].cross(te[4]),
    ] {
        if separated(n) {
            return true;
        }
    }
    te.iter().any(|e| tr.iter().any(|f| separated(e.cross(*f))))
}

#[cfg(test)]
mod tests {
    use super::*;
    use cvdt_delaunay3d::Delaunay;
    use cvdt_test_support::box_mesh;
    use cvdt_tetmesh::EXTERIOR;

    /// The Delaunay mesh of a box's surface grid: finite tetrahedra region
    /// 1, hull faces constrained.
    fn box_index(hi: DVec3) -> BoundaryIndex {
        let (points, _) = box_mesh(DVec3::ZERO, hi, 4);
        let (mut mesh, _) = Delaunay::from_points(&points).unwrap();
        let tets: Vec<_> = mesh.live_tets().collect();
        for &t in &tets {
            mesh.set_region(t, if mesh.is_hull(t) { EXTERIOR } else { 1 });
        }
        BoundaryIndex::new(&mesh)
    }

    /// The clearance is the minimum over every triangle, by brute force,
    /// capped at `reach`: at points inside, on and outside a flat box, for
    /// reaches short and long of the nearest face.
    #[test]
    fn clearance_is_the_distance_to_the_nearest_face_capped_at_reach() {
        let sel = RegionSel::One(1);
        let index = box_index(DVec3::new(1.0, 0.7, 0.1));
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut unit = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for i in 0..2000 {
            let z = DVec3::new(1.4 * unit() - 0.2, 1.1 * unit() - 0.2, 0.5 * unit() - 0.2);
            let reach = [0.01, 0.05, 0.3, 2.0][i % 4];
            let brute = (0..index.tris.len())
                .map(|k| (closest_point_on_triangle(z, index.tris[k]).0 - z).length())
                .fold(reach, f64::min);
            assert_eq!(index.clearance(z, sel, reach), brute, "at {z} with reach {reach}");
        }
    }

    /// Inside a cube whose surface triangles are small, points far from
    /// the faces have empty rings around them: the clearance skips them,
    /// or the whole search, and still equals the brute-force minimum.
    #[test]
    fn clearance_past_empty_rings_is_the_distance_to_the_nearest_face() {
        let sel = RegionSel::One(1);
        let (points, _) = box_mesh(DVec3::ZERO, DVec3::ONE, 16);
        let (mut mesh, _) = Delaunay::from_points(&points).unwrap();
        let tets: Vec<_> = mesh.live_tets().collect();
        for &t in &tets {
            mesh.set_region(t, if mesh.is_hull(t) { EXTERIOR } else { 1 });
        }
        let index = BoundaryIndex::new(&mesh);
        let (mut skipped, mut rings) = (0, 0);
        for (i, z) in cvdt_test_support::random_points(1000, 9, DVec3::splat(0.02), DVec3::splat(0.98))
            .into_iter()
            .enumerate()
        {
            let reach = [0.05, 0.15, 0.3, 0.6][i % 4];
            let c = index.cell_containing((z - index.lo) * index.inv_cell).unwrap();
            let empty = index.empty_rings[(c[2] * index.dims[1] + c[1]) * index.dims[0] + c[0]] as f64;
            if (empty - 1.5) / index.inv_cell >= reach {
                skipped += 1;
            } else if empty > 1.0 {
                rings += 1;
            }
            let brute = (0..index.tris.len())
                .map(|k| (closest_point_on_triangle(z, index.tris[k]).0 - z).length())
                .fold(reach, f64::min);
            assert_eq!(index.clearance(z, sel, reach), brute, "at {z} with reach {reach}");
        }
        assert!(skipped > 50 && rings > 50, "{skipped} {rings}");
    }

    /// Crossing among the faces gathered for a box holding a tetrahedron is
    /// crossing by the grid: random small tetrahedra around a flat box's
    /// faces, edges and corners, gathered for a box twice their size.
    #[test]
    fn crossing_among_gathered_faces_is_crossing() {
        let sel = RegionSel::One(1);
        let index = box_index(DVec3::new(1.0, 0.7, 0.1));
        let pts = cvdt_test_support::random_points(4000, 5, DVec3::splat(-0.1), DVec3::new(1.1, 0.8, 0.2));
        let mut faces = Vec::new();
        let mut kinds = [0; 3];
        for c in pts.chunks_exact(5) {
            let s = [
                c[0],
                c[0] + 0.1 * (c[1] - c[0]),
                c[0] + 0.1 * (c[2] - c[0]),
                c[0] + 0.1 * (c[3] - c[0]),
            ];
            let around = [c[0] - 0.2 * (c[4] - c[0]), s[0], s[1], s[2], s[3]];
            assert!(index.faces_in_box(&around, sel, None, &mut faces));
            let (a, b) = (index.crossing_among(&s, &faces), index.crossing(&s, sel));
            assert_eq!(a, b, "{s:?}");
            kinds[match b {
                Crossing::None => 0,
                Crossing::Plane(..) => 1,
                Crossing::Complex => 2,
            }] += 1;
        }
        assert!(kinds.iter().all(|&k| k > 10), "{kinds:?}");
    }

    #[test]
    fn thickness_of_a_slab_is_its_width_and_corners_do_not_count() {
        let sel = RegionSel::One(1);
        let slab = box_index(DVec3::new(1.0, 1.0, 0.05));
        for z in [0.01, 0.025, 0.04] {
            let t = slab.thickness(DVec3::new(0.4, 0.55, z), sel, 1.0);
            assert!((t - 0.05).abs() < 1e-12, "at height {z}: {t}");
        }
        // Near an edge of the unit cube the nearest faces meet at the edge:
        // the thickness is across the cube, and beyond `reach` infinite.
        let cube = box_index(DVec3::ONE);
        let p = DVec3::new(0.02, 0.03, 0.5);
        let t = cube.thickness(p, sel, 2.0);
        assert!((t - 1.0).abs() < 1e-12, "{t}");
        assert_eq!(cube.thickness(p, sel, 0.5), f64::INFINITY);
    }

    /// A step is not a wall: over a floor at z = 0 next to a raised floor at
    /// z = 0.2 (region 2 below it), the thickness is up to the ceiling at
    /// z = 1, not to the raised floor, which faces the same way.
    #[test]
    fn a_step_beside_the_nearest_face_is_not_the_opposite_wall() {
        let n = 10;
        let points: Vec<DVec3> = (0..=n)
            .flat_map(|i| {
                (0..=n).flat_map(move |j| {
                    (0..=n).map(move |k| DVec3::new(i as f64, j as f64, k as f64) / n as f64)
                })
            })
            .collect();
        let (mut mesh, _) = Delaunay::from_points(&points).unwrap();
        let tets: Vec<_> = mesh.live_tets().collect();
        for &t in &tets {
            let region = if mesh.is_hull(t) {
                EXTERIOR
            } else {
                let c = mesh.tet(t).iter().map(|&v| mesh.point(v)).sum::<DVec3>() / 4.0;
                if c.x > 0.5 && c.z < 0.2 {
                    2
                } else {
                    1
                }
            };
            mesh.set_region(t, region);
        }
        let index = BoundaryIndex::new(&mesh);
        let t = index.thickness(DVec3::new(0.4, 0.5, 0.06), RegionSel::One(1), 2.0);
        assert!((t - 1.0).abs() < 1e-12, "{t}");
    }
}
