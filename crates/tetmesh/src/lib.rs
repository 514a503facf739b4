//! The tetrahedral mesh every cvdt stage shares.
//!
//! Array storage: points, and per tetrahedron one 32-byte [`TetRecord`] with
//! its four vertices and four face-neighbours side by side (the neighbour
//! opposite local vertex *i* stored at *i* together with the neighbour's own
//! local index of the shared face, [`TetFace`]), so that the cavity search
//! finds both in one cache line; regions and constraint bits, read only
//! outside the bulk build, in arrays of their own. One vertex at infinity,
//! [`VertId::INFINITE`], closes the convex hull so that hull tetrahedra need
//! no special case.
//!
//! **Invariants** (verified by [`TetMesh::check`]):
//! * every live finite tetrahedron is positively oriented
//!   (`cvdt_predicates::orient3d` Positive);
//! * a hull tetrahedron holds [`VertId::INFINITE`] once, and its finite face,
//!   ordered by [`FACE_VERTS`], has the outside of the hull on its Positive side;
//! * adjacency is symmetric: `adj(t, i) = (n, j)` implies `adj(n, j) = (t, i)`
//!   and the two faces hold the same three vertices;
//! * constrained-face marks are symmetric across a face;
//! * `vert_tet(v)`, when set, is a live tetrahedron holding `v`.
//!
//! Topology never looks at coordinates except in [`TetMesh::check`], which
//! uses the exact predicates.

mod check;
mod navigation;

pub use check::{CheckOptions, InvariantError};

use bytemuck::{Pod, Zeroable};
use glam::DVec3;

/// A vertex id: an index into the mesh's points, or [`VertId::INFINITE`].
#[repr(transparent)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Pod, Zeroable, Default)]
pub struct VertId(pub u32);

impl VertId {
    /// The vertex at infinity that closes the convex hull.
    pub const INFINITE: VertId = VertId(u32::MAX);
    /// Marks the vertices of a deleted tetrahedron.
    pub const DEAD: VertId = VertId(u32::MAX - 1);

    /// As a `usize` index.
    #[inline]
    pub fn idx(self) -> usize {
        self.0 as usize
    }

    /// True for the vertex at infinity.
    #[inline]
    pub fn is_infinite(self) -> bool {
        self == VertId::INFINITE
    }
}

/// The undirected edge `ab` as one key: the smaller id in the high half, so
/// that keys sort as the pairs (smaller, larger) do and compare in one
/// instruction.
#[inline]
pub fn edge_key(a: VertId, b: VertId) -> u64 {
    (u64::from(a.0.min(b.0)) << 32) | u64::from(a.0.max(b.0))
}

/// A tetrahedron id: an index into the mesh's tetrahedra.
#[repr(transparent)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Pod, Zeroable, Default)]
pub struct TetId(pub u32);

impl TetId {
    /// No tetrahedron.
    pub const NONE: TetId = TetId(u32::MAX);

    /// As a `usize` index.
    #[inline]
    pub fn idx(self) -> usize {
        self.0 as usize
    }
}

/// A face of a tetrahedron, `tet * 4 + local`, packed in a `u32`: the face
/// opposite local vertex `local`.
#[repr(transparent)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Pod, Zeroable, Default)]
pub struct TetFace(pub u32);

impl TetFace {
    /// No face (an unset neighbour).
    pub const NONE: TetFace = TetFace(u32::MAX);

    /// The face opposite local vertex `local` of `tet`.
    #[inline]
    pub fn new(tet: TetId, local: usize) -> TetFace {
        debug_assert!(local < 4);
        TetFace(tet.0 * 4 + local as u32)
    }

    /// The tetrahedron.
    #[inline]
    pub fn tet(self) -> TetId {
        TetId(self.0 >> 2)
    }

    /// The local face index (0..4).
    #[inline]
    pub fn local(self) -> usize {
        (self.0 & 3) as usize
    }
}

/// Local vertex indices of the face opposite vertex *i*, ordered so that the
/// face is counter-clockwise seen from vertex *i*:
/// `orient3d(v[f[0]], v[f[1]], v[f[2]], v[i])` is Positive for a positively
/// oriented tetrahedron.
pub const FACE_VERTS: [[usize; 3]; 4] = [[2, 1, 3], [0, 2, 3], [1, 0, 3], [0, 1, 2]];

/// What a vertex is constrained to, for optimisation stages.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum VertKind {
    /// Free to move anywhere inside its region.
    #[default]
    Interior,
    /// A surface vertex that never moves (a corner, or any vertex of a fixed boundary).
    Fixed,
    /// On a feature edge (sharp input dihedral angle); may slide along it.
    FeatureEdge,
    /// On the surface patch with this id; may slide within the patch.
    Surface(u32),
}

/// Region id of tetrahedra outside the domain (and of every hull tetrahedron).
pub const EXTERIOR: u32 = 0;

/// One tetrahedron slot: its four vertices and the four faces across from
/// them (see [`TetMesh::tet`] and [`TetMesh::adj`]).
#[repr(C, align(32))]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TetRecord {
    /// The vertices ([`VertId::DEAD`] in a deleted slot).
    pub verts: [VertId; 4],
    /// The neighbour across the face opposite each vertex.
    pub adj: [TetFace; 4],
}

/// The shared tetrahedral mesh. See the crate documentation for invariants.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TetMesh {
    points: Vec<DVec3>,
    vert_kind: Vec<VertKind>,
    vert_tet: Vec<TetId>,
    /// Vertices and neighbours of each tetrahedron slot, side by side: the
    /// Bowyer–Watson cavity search reads a neighbour's vertices (the
    /// in-sphere test) and then its neighbours, so one 32-byte record per
    /// tetrahedron costs one cache line where two arrays cost two.
    tets: Vec<TetRecord>,
    tet_region: Vec<u32>,
    /// Bit *i* set: face *i* is constrained (a recovered input triangle).
    tet_constraint: Vec<u8>,
    free: Vec<TetId>,
    /// A box holding every point (see [`TetMesh::extent`]).
    extent: Extent,
}

/// A box holding every point of a mesh: grown by every point added or
/// moved, never shrunk, so it may be larger than the points' bounding box.
/// A cached bound, not part of the mesh's value: it takes no part in
/// equality.
#[derive(Clone, Copy, Debug)]
struct Extent {
    lo: DVec3,
    hi: DVec3,
}

impl Default for Extent {
    fn default() -> Self {
        Extent {
            lo: DVec3::INFINITY,
            hi: DVec3::NEG_INFINITY,
        }
    }
}

impl PartialEq for Extent {
    fn eq(&self, _: &Extent) -> bool {
        true
    }
}

impl Extent {
    /// Grow to hold `p`. A NaN coordinate is left out (`f64::min` and
    /// `max` skip it): no floating-point test with it is ever certain.
    #[inline]
    fn hold(&mut self, p: DVec3) {
        self.lo = self.lo.min(p);
        self.hi = self.hi.max(p);
    }
}

impl TetMesh {
    /// An empty mesh.
    pub fn new() -> TetMesh {
        TetMesh::default()
    }

    /// An empty mesh over these points (every vertex [`VertKind::Interior`]).
    pub fn with_points(points: Vec<DVec3>) -> TetMesh {
        let n = points.len();
        let mut extent = Extent::default();
        for &p in &points {
            extent.hold(p);
        }
        TetMesh {
            points,
            vert_kind: vec![VertKind::Interior; n],
            vert_tet: vec![TetId::NONE; n],
            extent,
            ..TetMesh::default()
        }
    }

    // ---- vertices -------------------------------------------------------

    /// Number of finite vertices (points), live or not.
    #[inline]
    pub fn num_points(&self) -> usize {
        self.points.len()
    }

    /// All points.
    #[inline]
    pub fn points(&self) -> &[DVec3] {
        &self.points
    }

    /// The coordinates of a finite vertex.
    #[inline]
    pub fn point(&self, v: VertId) -> DVec3 {
        debug_assert!(!v.is_infinite());
        self.points[v.idx()]
    }

    /// The coordinates of a finite vertex as an array, for the predicates.
    #[inline]
    pub fn p(&self, v: VertId) -> &[f64; 3] {
        self.points[v.idx()].as_ref()
    }

    /// Add a point; returns its id. It is not yet in any tetrahedron.
    pub fn push_point(&mut self, p: DVec3, kind: VertKind) -> VertId {
        let v = VertId(self.points.len() as u32);
        self.extent.hold(p);
        self.points.push(p);
        self.vert_kind.push(kind);
        self.vert_tet.push(TetId::NONE);
        v
    }

    /// Remove the last point, which must be in no tetrahedron (undo of
    /// [`TetMesh::push_point`]).
    pub fn pop_point(&mut self) {
        debug_assert_eq!(self.vert_tet.last(), Some(&TetId::NONE));
        self.points.pop();
        self.vert_kind.pop();
        self.vert_tet.pop();
    }

    /// Move a vertex. The caller restores the orientation and Delaunay
    /// invariants (e.g. by checking every incident tetrahedron first).
    pub fn set_point(&mut self, v: VertId, p: DVec3) {
        self.extent.hold(p);
        self.points[v.idx()] = p;
    }

    /// A box `(lo, hi)` holding every point, for static error bounds: grown
    /// by every point added or moved, never shrunk (so possibly larger than
    /// the points' bounding box). NaN coordinates are left out; a mesh
    /// without points has an empty box (`lo > hi`).
    #[inline]
    pub fn extent(&self) -> (DVec3, DVec3) {
        (self.extent.lo, self.extent.hi)
    }

    /// The kind of a vertex.
    #[inline]
    pub fn vert_kind(&self, v: VertId) -> VertKind {
        self.vert_kind[v.idx()]
    }

    /// Set the kind of a vertex.
    pub fn set_vert_kind(&mut self, v: VertId, kind: VertKind) {
        self.vert_kind[v.idx()] = kind;
    }

    /// All vertex kinds, indexed by vertex.
    pub fn vert_kinds(&self) -> &[VertKind] {
        &self.vert_kind
    }

    /// A live tetrahedron holding `v`, or [`TetId::NONE`] if `v` is in none.
    #[inline]
    pub fn vert_tet(&self, v: VertId) -> TetId {
        self.vert_tet[v.idx()]
    }

    /// Record a tetrahedron holding `v`.
    #[inline]
    pub fn set_vert_tet(&mut self, v: VertId, t: TetId) {
        debug_assert!(self.tets[t.idx()].verts.contains(&v));
        self.vert_tet[v.idx()] = t;
    }

    /// Record that `v` is in no tetrahedron (a removed vertex).
    #[inline]
    pub fn clear_vert_tet(&mut self, v: VertId) {
        self.vert_tet[v.idx()] = TetId::NONE;
    }

    // ---- tetrahedra -------------------------------------------------------

    /// Number of tetrahedron slots, live and deleted.
    #[inline]
    pub fn num_tet_slots(&self) -> usize {
        self.tets.len()
    }

    /// Number of live tetrahedra (finite and hull).
    pub fn num_live_tets(&self) -> usize {
        self.tets.len() - self.free.len()
    }

    /// True if the slot holds a live tetrahedron.
    #[inline]
    pub fn is_live(&self, t: TetId) -> bool {
        self.tets[t.idx()].verts[0] != VertId::DEAD
    }

    /// True if the tetrahedron holds the vertex at infinity.
    #[inline]
    pub fn is_hull(&self, t: TetId) -> bool {
        self.tets[t.idx()].verts.contains(&VertId::INFINITE)
    }

    /// The four vertices.
    #[inline]
    pub fn tet(&self, t: TetId) -> [VertId; 4] {
        self.tets[t.idx()].verts
    }

    /// Every slot's vertices and neighbours, indexed by slot (deleted slots
    /// hold [`VertId::DEAD`] vertices).
    #[inline]
    pub fn tet_records(&self) -> &[TetRecord] {
        &self.tets
    }

    /// The neighbour across face `i`.
    #[inline]
    pub fn adj(&self, t: TetId, i: usize) -> TetFace {
        self.tets[t.idx()].adj[i]
    }

    /// The four neighbours, across the faces opposite vertices 0..4.
    #[inline]
    pub fn adjs(&self, t: TetId) -> [TetFace; 4] {
        self.tets[t.idx()].adj
    }

    /// Region id of a tetrahedron ([`EXTERIOR`] for hull and exterior ones).
    #[inline]
    pub fn region(&self, t: TetId) -> u32 {
        self.tet_region[t.idx()]
    }

    /// Set the region id.
    #[inline]
    pub fn set_region(&mut self, t: TetId, region: u32) {
        self.tet_region[t.idx()] = region;
    }

    /// True if face `i` of `t` is constrained.
    #[inline]
    pub fn is_constrained(&self, t: TetId, i: usize) -> bool {
        self.tet_constraint[t.idx()] & (1 << i) != 0
    }

    /// The constraint bits of a tetrahedron (bit *i*: face *i*).
    #[inline]
    pub fn constraint_bits(&self, t: TetId) -> u8 {
        self.tet_constraint[t.idx()]
    }

    /// Mark or unmark face `i` of `t` as constrained, on both sides.
    pub fn set_constrained(&mut self, t: TetId, i: usize, on: bool) {
        let n = self.tets[t.idx()].adj[i];
        for (k, (tt, ii)) in [(t, i), (n.tet(), n.local())].into_iter().enumerate() {
            if k == 1 && n == TetFace::NONE {
                continue;
            }
            let bits = &mut self.tet_constraint[tt.idx()];
            if on {
                *bits |= 1 << ii;
            } else {
                *bits &= !(1 << ii);
            }
        }
    }

    /// Set the constraint bits of one tetrahedron only (used when building
    /// a tetrahedron whose neighbours are linked afterwards).
    #[inline]
    pub fn set_constraint_bits(&mut self, t: TetId, bits: u8) {
        self.tet_constraint[t.idx()] = bits;
    }

    /// The three vertices of face `i` of `t`, counter-clockwise seen from
    /// vertex `i`.
    #[inline]
    pub fn face_verts(&self, t: TetId, i: usize) -> [VertId; 3] {
        let v = &self.tets[t.idx()].verts;
        let f = &FACE_VERTS[i];
        [v[f[0]], v[f[1]], v[f[2]]]
    }

    /// Local index of `v` in `t`, if present.
    #[inline]
    pub fn local_index(&self, t: TetId, v: VertId) -> Option<usize> {
        self.tets[t.idx()].verts.iter().position(|&w| w == v)
    }

    /// Create a tetrahedron, reusing a deleted slot when one is free.
    /// Neighbours are unset ([`TetFace::NONE`]); region and constraints zero.
    pub fn alloc_tet(&mut self, verts: [VertId; 4]) -> TetId {
        if let Some(t) = self.free.pop() {
            let i = t.idx();
            self.tets[i] = TetRecord {
                verts,
                adj: [TetFace::NONE; 4],
            };
            self.tet_region[i] = EXTERIOR;
            self.tet_constraint[i] = 0;
            t
        } else {
            let t = TetId(self.tets.len() as u32);
            self.tets.push(TetRecord {
                verts,
                adj: [TetFace::NONE; 4],
            });
            self.tet_region.push(EXTERIOR);
            self.tet_constraint.push(0);
            t
        }
    }

    /// Overwrite the vertices of a live tetrahedron (for flips that reuse slots).
    #[inline]
    pub fn set_tet(&mut self, t: TetId, verts: [VertId; 4]) {
        self.tets[t.idx()].verts = verts;
    }

    /// Delete a tetrahedron; its slot goes to the free list.
    pub fn free_tet(&mut self, t: TetId) {
        debug_assert!(self.is_live(t));
        self.tets[t.idx()].verts = [VertId::DEAD; 4];
        self.free.push(t);
    }

    /// Set one side of an adjacency: the neighbour across face `i` of `t`.
    #[inline]
    pub fn set_adj_one(&mut self, t: TetId, i: usize, n: TetFace) {
        self.tets[t.idx()].adj[i] = n;
    }

    /// Link face `a` and face `b` as neighbours (both sides).
    #[inline]
    pub fn link(&mut self, a: TetFace, b: TetFace) {
        self.tets[a.tet().idx()].adj[a.local()] = b;
        self.tets[b.tet().idx()].adj[b.local()] = a;
    }

    /// Reserve room for `tets` more tetrahedra.
    pub fn reserve_tets(&mut self, tets: usize) {
        self.tets.reserve(tets);
        self.tet_region.reserve(tets);
        self.tet_constraint.reserve(tets);
    }

    /// Ids of live tetrahedra.
    pub fn live_tets(&self) -> impl Iterator<Item = TetId> + '_ {
        (0..self.tets.len() as u32)
            .map(TetId)
            .filter(move |&t| self.is_live(t))
    }

    /// Ids of live finite tetrahedra (not touching infinity).
    pub fn finite_tets(&self) -> impl Iterator<Item = TetId> + '_ {
        self.live_tets().filter(move |&t| !self.is_hull(t))
    }

    /// Ids of live tetrahedra inside the domain (region not [`EXTERIOR`]).
    pub fn domain_tets(&self) -> impl Iterator<Item = TetId> + '_ {
        self.live_tets()
            .filter(move |&t| self.tet_region[t.idx()] != EXTERIOR)
    }

    /// Compact the storage: drop deleted slots, renumbering tetrahedra.
    /// Vertex ids are unchanged.
    pub fn compact(&mut self) {
        if self.free.is_empty() {
            return;
        }
        let n = self.tets.len();
        let mut new_id = vec![TetId::NONE; n];
        let mut next = 0u32;
        for (i, r) in self.tets.iter().enumerate() {
            if r.verts[0] != VertId::DEAD {
                new_id[i] = TetId(next);
                next += 1;
            }
        }
        let mut w = 0;
        for i in 0..n {
            if new_id[i] == TetId::NONE {
                continue;
            }
            let mut rec = self.tets[i];
            for a in &mut rec.adj {
                if *a != TetFace::NONE {
                    *a = TetFace::new(new_id[a.tet().idx()], a.local());
                }
            }
            self.tets[w] = rec;
            self.tet_region[w] = self.tet_region[i];
            self.tet_constraint[w] = self.tet_constraint[i];
            w += 1;
        }
        self.tets.truncate(w);
        self.tet_region.truncate(w);
        self.tet_constraint.truncate(w);
        for t in &mut self.vert_tet {
            if *t != TetId::NONE {
                *t = new_id[t.idx()];
            }
        }
        self.free.clear();
    }

    /// Signed volume of a finite tetrahedron (floating point; positive for a
    /// valid mesh).
    pub fn volume(&self, t: TetId) -> f64 {
        let [a, b, c, d] = self.tet(t).map(|v| self.point(v));
        (b - a).cross(c - a).dot(d - a) / 6.0
    }

    /// Bytes of heap memory held by the mesh arrays (capacity, not length).
    pub fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        self.points.capacity() * size_of::<DVec3>()
            + self.vert_kind.capacity() * size_of::<VertKind>()
            + self.vert_tet.capacity() * size_of::<TetId>()
            + self.tets.capacity() * size_of::<TetRecord>()
            + self.tet_region.capacity() * size_of::<u32>()
            + self.tet_constraint.capacity()
            + self.free.capacity() * size_of::<TetId>()
    }

    /// Reassemble a mesh from raw arrays (e.g. read from a file), computing
    /// the face adjacency by matching faces. Tetrahedra must be positively
    /// oriented. Faces without a partner get no neighbour
    /// ([`TetFace::NONE`]): such a mesh has no hull closure and is only
    /// suitable for measurement, not for the Delaunay stages.
    pub fn from_tets(points: Vec<DVec3>, tets: &[[VertId; 4]], regions: &[u32]) -> TetMesh {
        let mut mesh = TetMesh::with_points(points);
        mesh.reserve_tets(tets.len());
        for (k, &t) in tets.iter().enumerate() {
            let id = mesh.alloc_tet(t);
            let hull = t.contains(&VertId::INFINITE);
            let default = if hull { EXTERIOR } else { 1 };
            mesh.set_region(
                id,
                if hull {
                    EXTERIOR
                } else {
                    regions.get(k).copied().unwrap_or(default)
                },
            );
            for &v in &t {
                // Out-of-range ids are left for `check()` to report.
                if !v.is_infinite() && v.idx() < mesh.vert_tet.len() {
                    mesh.vert_tet[v.idx()] = id;
                }
            }
        }
        let mut faces: Vec<([VertId; 3], TetFace)> = Vec::with_capacity(tets.len() * 4);
        for t in 0..tets.len() {
            for i in 0..4 {
                let mut f = mesh.face_verts(TetId(t as u32), i);
                f.sort_unstable();
                faces.push((f, TetFace::new(TetId(t as u32), i)));
            }
        }
        faces.sort_unstable();
        let mut k = 0;
        while k < faces.len() {
            if k + 1 < faces.len() && faces[k].0 == faces[k + 1].0 {
                mesh.link(faces[k].1, faces[k + 1].1);
                k += 2;
            } else {
                k += 1;
            }
        }
        mesh
    }
}
