//! Exact incremental 3D Delaunay tetrahedralization.
//!
//! Bowyer–Watson insertion (Bowyer 1981, Watson 1981) on [`TetMesh`], the
//! hull closed by the vertex at infinity, points inserted in BRIO order
//! (Amenta–Choi–Rote) with Hilbert-sorted rounds ([`sort`]), located by a
//! stochastic visibility walk (Devillers–Pion–Teillaud 2002) from the last
//! created tetrahedron. The conflict region is grown with an explicit stack
//! using the exact, symbolically perturbed in-sphere test of
//! `cvdt-predicates`, so that degenerate input (lattices, cospherical points)
//! gives a valid Delaunay tetrahedralization whose every decision is exact.
//!
//! Constrained insertion: a cavity never crosses a face marked constrained
//! in the mesh, so recovered surface triangles survive interior insertion
//! (the mesh is then constrained Delaunay: locally Delaunay across every
//! unconstrained face).
//!
//! Vertex removal ([`remove_vertex`], [`Delaunay::remove`]): the star of a
//! vertex replaced by the Delaunay tetrahedralization of its link, under the
//! same perturbation; with [`Delaunay::reinsert`] a vertex moves keeping its
//! id (Lloyd's relocation moves the few vertices whose move would invert a
//! tetrahedron this way).

mod insert;
mod remove;
pub mod sort;

pub use insert::{locate, Location};
pub use remove::{remove_vertex, RemoveError};

use cvdt_predicates::filter::orient3d;
use cvdt_predicates::{validate_points, CoordinateError, Sign};
use cvdt_tetmesh::{TetFace, TetId, TetMesh, VertId, VertKind, FACE_VERTS};
use glam::DVec3;

/// Why a tetrahedralization could not be built or a point not inserted.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Error {
    /// A coordinate is NaN, infinite or out of the exact range.
    #[error(transparent)]
    Coordinate(#[from] CoordinateError),
    /// Fewer than four distinct points.
    #[error("need at least 4 distinct points, got {distinct}")]
    TooFewPoints {
        /// Distinct points found.
        distinct: usize,
    },
    /// Every point lies on one line.
    #[error("all points are collinear: there is no tetrahedralization")]
    Collinear,
    /// Every point lies in one plane.
    #[error("all points are coplanar: there is no tetrahedralization")]
    Coplanar,
    /// The point's conflict region is cut by constrained faces so that no
    /// valid star exists (the point lies on a constrained face, or sees a
    /// constrained face of its cavity from behind): the mesh is unchanged.
    /// Split the face, move the point, or drop it.
    #[error(
        "point {point:?} cannot be inserted: constrained faces around tetrahedron {tet} block its cavity"
    )]
    Blocked {
        /// The point.
        point: [f64; 3],
        /// A tetrahedron with that face.
        tet: u32,
    },
}

/// What happened to the input points.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct InsertReport {
    /// Points inserted as vertices.
    pub inserted: usize,
    /// Points equal to an earlier point: `(input index, the vertex it equals)`.
    pub duplicates: Vec<(u32, VertId)>,
}

/// The result of [`Delaunay::insert`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Inserted {
    /// A new vertex.
    New(VertId),
    /// The point equals this existing vertex; nothing changed.
    Duplicate(VertId),
}

/// A test of a cavity before an insertion ([`Delaunay::insert_unless`]):
/// the mesh and the cavity's tetrahedra; true refuses the point.
pub type CavityFilter<'a> = &'a dyn Fn(&TetMesh, &[TetId]) -> bool;

/// An incremental Delaunay tetrahedralization: the mesh plus the scratch
/// state of the insertion kernel (stamps, stacks), reused across insertions
/// so that the hot loop does not allocate.
#[derive(Clone, Debug)]
pub struct Delaunay {
    mesh: TetMesh,
    /// Per-tetrahedron mark of the current insertion (in the cavity, or
    /// tested outside), reset after each insertion.
    mark: Vec<u8>,
    /// Insertion counter, stamping the edge hash table.
    stamp: u32,
    last: TetId,
    cavity: Vec<TetId>,
    /// Cavity tetrahedra still to expand, each as the face it was entered
    /// through; a buffer with its own count (see `insert::find_cavity`).
    stack: Vec<TetFace>,
    /// Buffers of the cavity search, written at their own counts and copied
    /// to `cavity` and `boundary` at the end.
    search_bufs: (Vec<TetId>, Vec<TetFace>),
    boundary: Vec<TetFace>,
    new_tets: Vec<TetId>,
    star: Vec<insert::StarFace>,
    edge_table: Vec<(u32, u64, TetFace)>,
    /// Symbolic-perturbation key of each vertex when the mesh's vertex ids
    /// are a permutation of the caller's (empty: the id itself).
    keys: Vec<u32>,
    /// Some tetrahedron of the last cavity has a constrained face.
    cavity_constrained: bool,
    /// Bulk build: `vert_tet` is not maintained during insertion and is
    /// recomputed by one sweep at the end.
    bulk: bool,
    /// Accept a constrained cavity whose star is valid but not locally
    /// Delaunay ([`Delaunay::set_accept_non_delaunay`]).
    accept_non_delaunay: bool,
    /// Stars accepted that way; once non-zero every cavity is checked for a
    /// valid star.
    non_delaunay_stars: usize,
    /// The mesh is Delaunay across every face, constrained ones included
    /// ([`Delaunay::set_fully_delaunay`]).
    fully_delaunay: bool,
    /// The mesh need not be Delaunay ([`Delaunay::from_valid_mesh`]): every
    /// cavity is checked for a valid star.
    any_mesh: bool,
}

impl Delaunay {
    /// Start from a mesh that already is a (constrained) Delaunay
    /// tetrahedralization closed by the vertex at infinity, e.g. a stored
    /// boundary tetrahedralization. A mesh with no constrained face is
    /// Delaunay across every face: the promise of
    /// [`Delaunay::set_fully_delaunay`] is then made here.
    pub fn from_mesh(mesh: TetMesh) -> Delaunay {
        let last = mesh.live_tets().next().unwrap_or(TetId::NONE);
        let unconstrained = (0..mesh.num_tet_slots() as u32).all(|t| mesh.constraint_bits(TetId(t)) == 0);
        Delaunay {
            mark: vec![0; mesh.num_tet_slots()],
            mesh,
            stamp: 0,
            last,
            cavity: Vec::new(),
            stack: Vec::new(),
            search_bufs: (Vec::new(), Vec::new()),
            boundary: Vec::new(),
            new_tets: Vec::new(),
            star: Vec::new(),
            edge_table: vec![(0, 0, TetFace::NONE); 256],
            keys: Vec::new(),
            cavity_constrained: false,
            bulk: false,
            accept_non_delaunay: false,
            non_delaunay_stars: 0,
            fully_delaunay: unconstrained,
            any_mesh: false,
        }
    }

    /// Start from any valid mesh closed by the vertex at infinity, Delaunay
    /// or not (e.g. after quality flips and smoothing), to add a few points:
    /// each point's conflict region (the tetrahedra whose spheres hold it,
    /// reached from the one holding it without crossing a constrained face)
    /// is filled with its star only when that star is valid (every boundary
    /// face strictly visible from the point, no constrained face inside);
    /// otherwise the point is refused ([`Error::Blocked`]) and the mesh is
    /// unchanged. The stars are not checked for the Delaunay property
    /// (counted in [`Delaunay::non_delaunay_stars`] where they are not).
    pub fn from_valid_mesh(mesh: TetMesh) -> Delaunay {
        let mut d = Delaunay::from_mesh(mesh);
        d.fully_delaunay = false;
        d.accept_non_delaunay = true;
        d.any_mesh = true;
        d
    }

    /// Promise that the mesh is Delaunay across every face, constrained ones
    /// included (as [`is_fully_delaunay`] checks, e.g. a conforming Delaunay
    /// boundary tetrahedralization). Then a cavity that touches constrained
    /// faces but is not cut short by one (no tetrahedron across a
    /// constrained face of its boundary is in conflict) is the plain
    /// Bowyer–Watson cavity, whose star is valid and Delaunay, and it is
    /// filled without the star checks of constrained insertion; the first
    /// cavity that is cut short ends the promise. The mesh built is the one
    /// built without the promise, with less work (in Lloyd's rebuilds most
    /// cavities near the surface touch a constrained face and almost none
    /// is cut short). Without the promise the mesh may be only constrained
    /// Delaunay, and every cavity, constrained or not, has its new faces
    /// checked for the Delaunay property before it is filled (a vertex
    /// hidden behind a constraint from an outer tetrahedron may lie in its
    /// sphere). Default: made by [`Delaunay::from_mesh`] for a mesh with no
    /// constrained face, false otherwise. Debug builds check the promise.
    pub fn set_fully_delaunay(&mut self, on: bool) {
        debug_assert!(
            !on || is_fully_delaunay(&self.mesh),
            "the mesh is not Delaunay across every face"
        );
        self.fully_delaunay = on;
    }

    /// Whether constrained insertion may accept a cavity whose star is
    /// valid (every boundary face strictly visible from the new point, no
    /// constrained face inside) but not locally Delaunay between two new
    /// tetrahedra. Default false: such a point is refused
    /// ([`Error::Blocked`]) and the mesh stays constrained Delaunay.
    ///
    /// Why: a 3D constrained Delaunay tetrahedralization need not exist. A
    /// region bounded by a slightly non-convex, nearly cospherical surface
    /// (a sphere mesh whose triangulation is not its convex hull) has a
    /// conflict region that is the whole region for every point inside, and
    /// the star of any such point is non-Delaunay at the reflex edges: in
    /// strict mode no point can ever be inserted there. Accepting these
    /// stars keeps the mesh a valid conforming triangulation; it is then no
    /// longer guaranteed Delaunay (count: [`Delaunay::non_delaunay_stars`]),
    /// and from then on every cavity, constrained or not, is checked to
    /// have a valid star before it is filled.
    pub fn set_accept_non_delaunay(&mut self, on: bool) {
        self.accept_non_delaunay = on;
    }

    /// Stars accepted although not locally Delaunay (see
    /// [`Delaunay::set_accept_non_delaunay`]); 0 means the mesh is still
    /// (constrained) Delaunay.
    pub fn non_delaunay_stars(&self) -> usize {
        self.non_delaunay_stars
    }

    /// Whether the promise of [`Delaunay::set_fully_delaunay`] still holds.
    pub fn is_known_fully_delaunay(&self) -> bool {
        self.fully_delaunay
    }

    /// The Delaunay tetrahedralization of `points`, which become vertices
    /// `0..n` in order (duplicates stay as isolated points with no
    /// tetrahedron, and are reported).
    ///
    /// Cost: expected O(n log n) for well-distributed points (BRIO + Hilbert
    /// order, walking location); one exact predicate per conflict test.
    pub fn from_points(points: &[DVec3]) -> Result<(TetMesh, InsertReport), Error> {
        validate(points)?;
        let order = sort::brio_order(points, BRIO_SEED);
        // Build over the points stored in insertion order, so that the
        // predicates read coordinates that are close in memory, each vertex
        // keeping its caller's id as its perturbation key; then relabel in
        // place. The result is the one the caller's ids would give.
        let sorted: Vec<DVec3> = order.iter().map(|&i| points[i as usize]).collect();
        let mut d = Delaunay::from_mesh(reserved_mesh(sorted));
        d.keys = order;
        d.bulk = true;
        let ident: Vec<u32> = (0..points.len() as u32).collect();
        let report = d.insert_existing(&ident)?;
        drop(ident);
        if !report.duplicates.is_empty() {
            // Duplicates stay isolated vertices, which the in-place relabel
            // cannot express: insert again in the caller's numbering.
            let order = std::mem::take(&mut d.keys);
            drop(d);
            let mut d = Delaunay::from_mesh(reserved_mesh(points.to_vec()));
            d.bulk = true;
            let report = d.insert_existing(&order)?;
            let mut mesh = d.into_mesh();
            sweep_vert_tets(&mut mesh);
            return Ok((mesh, report));
        }
        let keys = std::mem::take(&mut d.keys);
        let mut mesh = d.into_mesh();
        relabel(&mut mesh, &keys, points);
        Ok((mesh, report))
    }

    /// Insert the mesh's own points `order` (ids into `mesh.points()`), which
    /// are not yet in any tetrahedron. If the mesh is empty, the first
    /// non-degenerate four points start it.
    pub fn insert_existing(&mut self, order: &[u32]) -> Result<InsertReport, Error> {
        let mut report = InsertReport::default();
        let mut rest = order;
        if self.mesh.num_live_tets() == 0 {
            let used = self.bootstrap(order, &mut report)?;
            rest = &order[used..];
        }
        for &i in rest {
            if self.mesh.vert_tet(VertId(i)) != TetId::NONE {
                continue;
            }
            match self.insert_vertex(VertId(i), self.last)? {
                Inserted::New(_) => report.inserted += 1,
                Inserted::Duplicate(v) => report.duplicates.push((i, v)),
            }
        }
        report.duplicates.sort_unstable();
        Ok(report)
    }

    /// Insert a new point near tetrahedron `hint` (any live tetrahedron,
    /// or [`TetId::NONE`] for the last created one). Respects constrained
    /// faces. Cost: a walk from the hint plus O(cavity size).
    pub fn insert(&mut self, p: DVec3, kind: VertKind, hint: TetId) -> Result<Inserted, Error> {
        validate_points(&[p.to_array()])?;
        let v = self.mesh.push_point(p, kind);
        let r = self.insert_vertex(v, hint);
        if !matches!(r, Ok(Inserted::New(_))) {
            self.mesh.pop_point();
        }
        r
    }

    /// Remove vertex `v` ([`remove_vertex`]): its star is replaced by the
    /// Delaunay tetrahedralization of its link; `v` stays in the point
    /// array in no tetrahedron, ready for [`Delaunay::reinsert`].
    pub fn remove(&mut self, v: VertId) -> Result<Vec<TetId>, RemoveError> {
        let made = remove_vertex(&mut self.mesh, v)?;
        self.grow_marks();
        if let Some(&t) = made.first() {
            self.last = t;
        }
        Ok(made)
    }

    /// Insert vertex `v` again, at its current point (set it with
    /// `mesh_mut().set_point` first), after [`Delaunay::remove`]: the same
    /// constrained insertion as [`Delaunay::insert`], keeping the id. On an
    /// error or a duplicate, `v` stays in no tetrahedron.
    pub fn reinsert(&mut self, v: VertId, hint: TetId) -> Result<Inserted, Error> {
        assert_eq!(
            self.mesh.vert_tet(v),
            TetId::NONE,
            "vertex {} is in the mesh",
            v.0
        );
        validate_points(&[self.mesh.point(v).to_array()])?;
        self.insert_vertex(v, hint)
    }

    /// [`Delaunay::insert`], except that a point whose cavity a constrained
    /// face cuts short (or has on both sides) is not inserted: `Ok(None)`,
    /// the mesh unchanged. So under the promise of
    /// [`Delaunay::set_fully_delaunay`] the mesh stays Delaunay across every
    /// face and every insertion skips the star checks; the deferred points
    /// can be inserted afterwards with [`Delaunay::insert`]. Without the
    /// promise every point whose cavity touches a constrained face is
    /// deferred.
    pub fn insert_unless_cut(
        &mut self,
        p: DVec3,
        kind: VertKind,
        hint: TetId,
    ) -> Result<Option<Inserted>, Error> {
        validate_points(&[p.to_array()])?;
        let v = self.mesh.push_point(p, kind);
        let r = self.insert_vertex_or_defer(v, hint, true, None);
        if !matches!(r, Ok(Some(Inserted::New(_)))) {
            self.mesh.pop_point();
        }
        r
    }

    /// [`Delaunay::insert`], except that the point is not inserted when
    /// `reject` refuses its cavity: `Ok(None)`, the mesh unchanged.
    /// `reject` sees the mesh before the insertion and the tetrahedra of
    /// the cavity (those in conflict with `p`, reachable from the one
    /// containing it without crossing a constrained face:
    /// [`TetMesh::conflict_region`]'s), before any other check. Their
    /// vertices are the neighbours `p` would have, so the nearest vertex
    /// of `p` is among them: the refinement's distance filter, at the cost
    /// of the cavity search the insertion makes anyway.
    ///
    /// [`TetMesh::conflict_region`]: cvdt_tetmesh::TetMesh::conflict_region
    pub fn insert_unless(
        &mut self,
        p: DVec3,
        kind: VertKind,
        hint: TetId,
        reject: CavityFilter<'_>,
    ) -> Result<Option<Inserted>, Error> {
        validate_points(&[p.to_array()])?;
        let v = self.mesh.push_point(p, kind);
        let r = self.insert_vertex_or_defer(v, hint, false, Some(reject));
        if !matches!(r, Ok(Some(Inserted::New(_)))) {
            self.mesh.pop_point();
        }
        r
    }

    /// Find the tetrahedron containing `p`, walking from `hint` (see [`locate`]).
    pub fn locate(&mut self, p: DVec3, hint: TetId) -> Location {
        let hint = if hint == TetId::NONE { self.last } else { hint };
        locate(&self.mesh, p, hint)
    }

    /// The mesh.
    pub fn mesh(&self) -> &TetMesh {
        &self.mesh
    }

    /// Mutable access to the mesh, for stages that mark constraints or
    /// regions. Operations that change tetrahedra must keep the invariants.
    /// Ends the promise of [`Delaunay::set_fully_delaunay`] (renew it if
    /// only marks changed).
    pub fn mesh_mut(&mut self) -> &mut TetMesh {
        self.fully_delaunay = false;
        &mut self.mesh
    }

    /// The mesh, giving up the kernel state.
    pub fn into_mesh(self) -> TetMesh {
        self.mesh
    }

    /// The last tetrahedron created (a good walk start for a nearby point).
    pub fn last(&self) -> TetId {
        self.last
    }

    /// Build the first tetrahedron (and its four hull tetrahedra) from the
    /// first four affinely independent points of `order`; the points skipped
    /// on the way are inserted afterwards. Returns how many of `order` were
    /// consumed.
    fn bootstrap(&mut self, order: &[u32], report: &mut InsertReport) -> Result<usize, Error> {
        let pts = self.mesh.points();
        let p = |i: u32| pts[i as usize].to_array();
        let Some(&a) = order.first() else {
            return Err(Error::TooFewPoints { distinct: 0 });
        };
        let mut distinct = 1;
        let mut b = None;
        let mut c = None;
        let mut d = None;
        for (k, &i) in order.iter().enumerate().skip(1) {
            match (b, c) {
                (None, _) => {
                    if p(i) != p(a) {
                        b = Some(i);
                        distinct += 1;
                    }
                }
                (Some(bb), None) => {
                    if !cvdt_predicates::collinear3d(&p(a), &p(bb), &p(i)) {
                        c = Some(i);
                        distinct += 1;
                    } else if p(i) != p(a) && p(i) != p(bb) {
                        distinct += 1;
                    }
                }
                (Some(bb), Some(cc)) => {
                    if orient3d(&p(a), &p(bb), &p(cc), &p(i)) != Sign::Zero {
                        d = Some((k, i));
                        break;
                    }
                    distinct += 1;
                }
            }
        }
        let Some((kd, dd)) = d else {
            return Err(match (b, c) {
                _ if distinct < 4 => Error::TooFewPoints { distinct },
                (Some(_), None) => Error::Collinear,
                _ => Error::Coplanar,
            });
        };
        let (bb, cc) = (b.expect("set before d"), c.expect("set before d"));
        let (a, bb, cc, dd) = (VertId(a), VertId(bb), VertId(cc), VertId(dd));
        let mut t = [a, bb, cc, dd];
        if orient3d(self.mesh.p(a), self.mesh.p(bb), self.mesh.p(cc), self.mesh.p(dd)) == Sign::Negative {
            t.swap(0, 1);
        }
        let mesh = &mut self.mesh;
        let inner = mesh.alloc_tet(t);
        // Hull tetrahedron across face i: the inner tet with vertex i replaced
        // by infinity, with one transposition so that the infinite side of
        // the face is positive. Replacing v_i by a point beyond face i flips
        // the orientation; swapping two finite vertices restores it.
        let mut hull = [TetId::NONE; 4];
        for i in 0..4 {
            let mut h = t;
            h[i] = VertId::INFINITE;
            let f = FACE_VERTS[i];
            h.swap(f[0], f[1]);
            hull[i] = mesh.alloc_tet(h);
        }
        for i in 0..4 {
            let li = mesh
                .local_index(hull[i], VertId::INFINITE)
                .expect("hull tet holds infinity");
            mesh.link(TetFace::new(inner, i), TetFace::new(hull[i], li));
        }
        // Hull tets are adjacent to each other across faces containing infinity.
        link_by_faces(mesh, &hull);
        for v in t {
            mesh.set_vert_tet(v, inner);
        }
        self.last = inner;
        // Points skipped before d (duplicates or coplanar) are inserted later.
        let skipped: Vec<u32> = order[1..kd]
            .iter()
            .copied()
            .filter(|&i| VertId(i) != bb && VertId(i) != cc)
            .collect();
        report.inserted += 4;
        for i in skipped {
            match self.insert_vertex(VertId(i), self.last)? {
                Inserted::New(_) => report.inserted += 1,
                Inserted::Duplicate(v) => report.duplicates.push((i, v)),
            }
        }
        Ok(kd + 1)
    }
}

/// Seed of the BRIO shuffle of [`Delaunay::from_points`].
const BRIO_SEED: u64 = 0xC0FFEE;

/// A mesh over `points` with room for their tetrahedralization: about 6.76
/// finite tetrahedra per uniformly spread point (6.748 at 10^6, 6.755 at
/// 4·10^6) plus the hull, so that the arrays do not double (and hold twice
/// the memory) near the end.
fn reserved_mesh(points: Vec<DVec3>) -> TetMesh {
    let n = points.len();
    let mut mesh = TetMesh::with_points(points);
    mesh.reserve_tets(n / 20 * 137 + 1024);
    mesh
}

/// Rename vertex `k` of a mesh built over `points` permuted by `keys`
/// (vertex `k` at `points[keys[k]]`) to `keys[k]`, in place. Every vertex
/// must be in a tetrahedron.
fn relabel(mesh: &mut TetMesh, keys: &[u32], points: &[DVec3]) {
    let map = |w: VertId| {
        if w.is_infinite() {
            w
        } else {
            VertId(keys[w.idx()])
        }
    };
    for (i, &p) in points.iter().enumerate() {
        mesh.set_point(VertId(i as u32), p);
    }
    // Relabel and set `vert_tet` in the same pass over the tetrahedra, in
    // the order of `sweep_vert_tets` (the last one holding a vertex wins).
    for t in 0..mesh.num_tet_slots() as u32 {
        let t = TetId(t);
        if mesh.is_live(t) {
            let v = mesh.tet(t).map(map);
            mesh.set_tet(t, v);
            for w in v {
                if !w.is_infinite() {
                    mesh.set_vert_tet(w, t);
                }
            }
        }
    }
}

/// Set `vert_tet` of every vertex in a tetrahedron, in one pass over the
/// tetrahedra (the last one holding it wins).
fn sweep_vert_tets(mesh: &mut TetMesh) {
    for t in 0..mesh.num_tet_slots() as u32 {
        let t = TetId(t);
        if mesh.is_live(t) {
            for w in mesh.tet(t) {
                if !w.is_infinite() {
                    mesh.set_vert_tet(w, t);
                }
            }
        }
    }
}

/// Validate coordinates without copying the whole point set at once.
fn validate(points: &[DVec3]) -> Result<(), Error> {
    let mut buf = Vec::with_capacity(4096.min(points.len()));
    for (k, chunk) in points.chunks(4096).enumerate() {
        buf.clear();
        buf.extend(chunk.iter().map(|p| p.to_array()));
        validate_points(&buf).map_err(|e| offset_error(e, k * 4096))?;
    }
    Ok(())
}

/// Shift the point index of a chunk's coordinate error to the whole set.
fn offset_error(e: CoordinateError, offset: usize) -> CoordinateError {
    match e {
        CoordinateError::NotFinite { point, axis, value } => CoordinateError::NotFinite {
            point: point + offset,
            axis,
            value,
        },
        CoordinateError::OutOfRange { point, axis, value } => CoordinateError::OutOfRange {
            point: point + offset,
            axis,
            value,
        },
    }
}

/// Link the faces of a small set of tetrahedra that share vertex triples
/// (quadratic; only for tiny sets).
fn link_by_faces(mesh: &mut TetMesh, tets: &[TetId]) {
    for (x, &s) in tets.iter().enumerate() {
        for &t in &tets[x + 1..] {
            for i in 0..4 {
                let mut fi = mesh.face_verts(s, i);
                fi.sort_unstable();
                for j in 0..4 {
                    let mut fj = mesh.face_verts(t, j);
                    fj.sort_unstable();
                    if fi == fj {
                        mesh.link(TetFace::new(s, i), TetFace::new(t, j));
                    }
                }
            }
        }
    }
}

/// Whether every interior face of `mesh`, constrained or not, is locally
/// Delaunay (exact, with the kernel's perturbation by vertex id), i.e. the
/// mesh is the Delaunay tetrahedralization of its points: the condition of
/// [`Delaunay::set_fully_delaunay`]. Cost: one exact conflict test per face.
pub fn is_fully_delaunay(mesh: &TetMesh) -> bool {
    mesh.live_tets().all(|t| {
        (0..4).all(|i| {
            let n = mesh.adj(t, i);
            if n == TetFace::NONE {
                return true;
            }
            let w = mesh.tet(n.tet())[n.local()];
            w.is_infinite() || mesh.conflict(t, w) != Sign::Positive
        })
    })
}
