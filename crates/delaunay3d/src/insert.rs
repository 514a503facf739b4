//! Point location (stochastic visibility walk) and Bowyer–Watson insertion:
//! conflict region by an explicit stack with exact, symbolically perturbed
//! in-sphere tests; cavities stop at constrained faces and are shrunk until
//! star-shaped from the new point; the cavity is re-triangulated as a star,
//! reusing freed slots, with neighbours matched through a small stamped hash
//! table (no allocation per insertion once warm).

use crate::{CavityFilter, Delaunay, Error, Inserted};
use cvdt_predicates::filter::{
    insphere_filter, insphere_filter_flags_static, insphere_static_bound, orient3d, orient3d_filter,
    orient3d_static, orient3d_static_bound,
};
use cvdt_predicates::{hull_conflict_sos, insphere_sos, Indexed, Sign, P3};
use cvdt_tetmesh::{edge_key, TetFace, TetId, TetMesh, TetRecord, VertId, EXTERIOR, FACE_VERTS};
use glam::DVec3;

/// Where a point lies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Location {
    /// A finite tetrahedron whose closure contains the point.
    Inside(TetId),
    /// A hull tetrahedron whose finite face has the point strictly beyond it
    /// (the point is outside the convex hull).
    Outside(TetId),
}

impl Location {
    /// The tetrahedron, inside or outside.
    pub fn tet(self) -> TetId {
        match self {
            Location::Inside(t) | Location::Outside(t) => t,
        }
    }
}

/// Locate `p` by a visibility walk from `hint` (any live tetrahedron; a dead
/// or absent hint starts from the first live one). Each step crosses a face
/// that has `p` strictly on its far side, decided by exact `orient3d`; the
/// face tried first rotates with the step count (a deterministic form of
/// the stochastic walk, which guarantees termination). Expected cost:
/// O(n^(1/3)) steps from a random start, O(1) from a nearby hint.
pub fn locate(mesh: &TetMesh, p: DVec3, hint: TetId) -> Location {
    let pa = p.to_array();
    // The static bound of a box holding the mesh's points and `p` (which
    // may lie anywhere): the walk's orientations, the exact ones.
    let (lo, hi) = mesh.extent();
    let bound = orient3d_static_bound(lo.min(p).to_array(), hi.max(p).to_array());
    let orient3d = |a: &P3, b: &P3, c: &P3, d: &P3| orient3d_static(a, b, c, d, bound);
    let mut t = if hint != TetId::NONE && hint.idx() < mesh.num_tet_slots() && mesh.is_live(hint) {
        hint
    } else {
        match mesh.live_tets().next() {
            Some(t) => t,
            None => return Location::Outside(TetId::NONE),
        }
    };
    let mut prev = TetId::NONE;
    let mut steps: u32 = 0;
    let limit = 4 * mesh.num_tet_slots() as u32 + 64;
    'walk: loop {
        let v = mesh.tet(t);
        if let Some(k) = v.iter().position(|w| w.is_infinite()) {
            // Step from a hull tet to its finite neighbour unless p is beyond.
            let f = FACE_VERTS[k];
            if orient3d(mesh.p(v[f[0]]), mesh.p(v[f[1]]), mesh.p(v[f[2]]), &pa) == Sign::Positive {
                return Location::Outside(t);
            }
            prev = t;
            t = mesh.adj(t, k).tet();
            continue;
        }
        steps += 1;
        if steps > limit {
            break 'walk;
        }
        let start = (steps as usize) & 3;
        for s in 0..4 {
            let i = (start + s) & 3;
            let n = mesh.adj(t, i).tet();
            if n == prev {
                continue;
            }
            let f = FACE_VERTS[i];
            // Face i is counter-clockwise seen from vertex i: p beyond it
            // when the orientation with p is negative.
            if orient3d(mesh.p(v[f[0]]), mesh.p(v[f[1]]), mesh.p(v[f[2]]), &pa) == Sign::Negative {
                prev = t;
                t = n;
                continue 'walk;
            }
        }
        // The face back to `prev` was skipped: p cannot be beyond it (we
        // crossed it with p on this side), so t contains p.
        return Location::Inside(t);
    }
    // Unreachable for a valid mesh; scan as a last resort.
    for t in mesh.finite_tets() {
        let v = mesh.tet(t);
        let inside = (0..4).all(|i| {
            let f = FACE_VERTS[i];
            orient3d(mesh.p(v[f[0]]), mesh.p(v[f[1]]), mesh.p(v[f[2]]), &pa) != Sign::Negative
        });
        if inside {
            return Location::Inside(t);
        }
    }
    Location::Outside(mesh.live_tets().find(|&t| mesh.is_hull(t)).unwrap_or(TetId::NONE))
}

/// True when `p` (to become the vertex with perturbation key `index`) is in
/// conflict with `t`: the answer of [`TetMesh::conflict_point`] when every
/// vertex `w` is keyed by `keys[w]` (by `w` itself when `keys` is empty).
/// The filtered determinant decides almost every test; the exact,
/// symbolically perturbed predicate runs only when the filter abstains, so
/// the answer is always the exact one.
#[inline(always)]
pub(crate) fn conflict(mesh: &TetMesh, keys: &[u32], t: TetId, p: &P3, index: u64) -> bool {
    let bound = static_bound(mesh);
    conflict_in(mesh.tet_records(), mesh.points(), keys, t, p, index, bound)
}

/// The static in-sphere bound for tests among the mesh's points
/// ([`insphere_static_bound`] of [`TetMesh::extent`], which holds every
/// point, the one being inserted included).
#[inline]
fn static_bound(mesh: &TetMesh) -> f64 {
    let (lo, hi) = mesh.extent();
    insphere_static_bound(lo.to_array(), hi.to_array())
}

/// [`conflict`] on the mesh's records and points, which a loop can keep in
/// registers, with the static bound of [`static_bound`].
#[inline(always)]
fn conflict_in(
    recs: &[TetRecord],
    pts: &[DVec3],
    keys: &[u32],
    t: TetId,
    p: &P3,
    index: u64,
    bound: f64,
) -> bool {
    let v = recs[t.idx()].verts;
    // One comparison for all four vertices (the vertex at infinity is
    // u32::MAX, beyond every point), which also lets the compiler drop the
    // four bounds checks of the common case: a finite tetrahedron.
    let top = v[0].0.max(v[1].0).max(v[2].0).max(v[3].0) as usize;
    if top < pts.len() {
        let q = |w: VertId| -> &P3 { pts[w.idx()].as_ref() };
        // Branch on the filter's abstention only: the sign is returned as
        // a value (the cavity search uses it without branching).
        let (positive, decided) = insphere_filter_flags_static(q(v[0]), q(v[1]), q(v[2]), q(v[3]), p, bound);
        if decided {
            return positive;
        }
    }
    conflict_slow(pts, keys, v, p, index)
}

/// [`conflict`] where the filter abstains or the tetrahedron is a hull one:
/// out of line, so that the common path stays small.
#[cold]
#[inline(never)]
fn conflict_slow(pts: &[DVec3], keys: &[u32], v: [VertId; 4], p: &P3, index: u64) -> bool {
    let q = |w: VertId| -> &P3 { pts[w.idx()].as_ref() };
    let key = |w: VertId| -> u64 {
        if keys.is_empty() {
            u64::from(w.0)
        } else {
            u64::from(keys[w.idx()])
        }
    };
    let ix = |w: VertId| Indexed::new(q(w), key(w));
    let e = Indexed::new(p, index);
    let Some(k) = v.iter().position(|w| w.is_infinite()) else {
        return insphere_sos(ix(v[0]), ix(v[1]), ix(v[2]), ix(v[3]), e) == Sign::Positive;
    };
    // A hull tetrahedron: its finite face against p.
    let f = FACE_VERTS[k];
    let s = match orient3d_filter(q(v[f[0]]), q(v[f[1]]), q(v[f[2]]), p) {
        Some(s) => s,
        None => hull_conflict_sos(ix(v[f[0]]), ix(v[f[1]]), ix(v[f[2]]), e),
    };
    s == Sign::Positive
}

/// The local faces other than the index, increasing (index 4: all four):
/// the faces a cavity tetrahedron entered through that face looks across.
const FACES_BUT: [&[usize]; 5] = [&[1, 2, 3], &[0, 2, 3], &[0, 1, 3], &[0, 1, 2], &[0, 1, 2, 3]];

/// Mark of a tetrahedron in the current cavity.
const IN: u8 = 1;
/// Mark of a tetrahedron tested and found outside the current cavity.
const OUT: u8 = 2;

impl Delaunay {
    pub(crate) fn grow_marks(&mut self) {
        let n = self.mesh.num_tet_slots();
        if self.mark.len() < n {
            self.mark.resize(n.max(self.mark.len() * 2), 0);
        }
    }

    /// Insert vertex `v` (already in the mesh's points, in no tetrahedron).
    pub(crate) fn insert_vertex(&mut self, v: VertId, hint: TetId) -> Result<Inserted, Error> {
        Ok(self
            .insert_vertex_or_defer(v, hint, false, None)?
            .expect("not deferred"))
    }

    /// [`Delaunay::insert_vertex`]; with `defer`, a cavity that touches a
    /// constrained face and is not known to be the plain Bowyer–Watson
    /// cavity (see [`Delaunay::set_fully_delaunay`]) leaves the mesh as it
    /// is and gives `None`; so does a cavity `reject` refuses (asked before
    /// any other check, with the cavity's tetrahedra).
    pub(crate) fn insert_vertex_or_defer(
        &mut self,
        v: VertId,
        hint: TetId,
        defer: bool,
        reject: Option<CavityFilter<'_>>,
    ) -> Result<Option<Inserted>, Error> {
        let p = self.mesh.point(v);
        let hint = if hint == TetId::NONE { self.last } else { hint };
        let loc = locate(&self.mesh, p, hint);
        let t0 = loc.tet();
        if let Location::Inside(t) = loc {
            for w in self.mesh.tet(t) {
                if self.mesh.point(w) == p {
                    return Ok(Some(Inserted::Duplicate(w)));
                }
            }
        }
        self.next_stamp();
        self.find_cavity(t0, v, p);
        if reject.is_some_and(|r| r(&self.mesh, &self.cavity)) {
            self.clear_marks(false);
            return Ok(None);
        }
        let plain = self.cavity_constrained && self.fully_delaunay && !self.cavity_cut_short(v, p);
        if defer && self.cavity_constrained && !plain {
            self.clear_marks(false);
            return Ok(None);
        }
        // Which checks the star needs. A constrained cavity not known to be
        // the plain Bowyer–Watson one: valid and locally Delaunay. Once a
        // non-Delaunay star was accepted: valid, every cavity. A cavity that
        // touches no constraint in a mesh that may be only constrained
        // Delaunay: locally Delaunay between its new tetrahedra, as a vertex
        // of the cavity may lie in the sphere of an outer tetrahedron that a
        // constraint hides it from (see `star_is_delaunay`); its star is
        // valid by the Bowyer–Watson lemma, every face it crosses being
        // locally Delaunay.
        let constrained = self.cavity_constrained && !plain;
        let hidden = !self.fully_delaunay && self.non_delaunay_stars == 0;
        let checked = self.non_delaunay_stars > 0 || self.any_mesh;
        if constrained || checked || hidden {
            // A valid star first; then a locally Delaunay one (or, when
            // accepted, a count of the stars that are not).
            let mut ok = !(constrained || checked) || self.cavity_is_star_shaped(v, p);
            if ok && (self.cavity_constrained || hidden) && !self.star_is_delaunay(v, p) {
                ok = self.accept_non_delaunay;
                self.non_delaunay_stars += usize::from(ok);
            }
            if !ok {
                self.clear_marks(false);
                return Err(Error::Blocked {
                    point: p.to_array(),
                    tet: t0.0,
                });
            }
            // A cavity cut short by a constraint leaves a mesh that is only
            // constrained Delaunay.
            self.fully_delaunay &= !self.cavity_constrained;
        }
        self.fill_star(v);
        self.clear_marks(true);
        Ok(Some(Inserted::New(v)))
    }

    fn next_stamp(&mut self) {
        self.grow_marks();
        if self.stamp == u32::MAX {
            self.edge_table.iter_mut().for_each(|e| e.0 = 0);
            self.stamp = 0;
        }
        self.stamp += 1;
    }

    /// Reset the marks of the last insertion, so that a byte per
    /// tetrahedron suffices: the cavity's (its slots may already hold new
    /// tetrahedra, which must be unmarked too) and those of the tetrahedra
    /// tested outside, each across a boundary face. `filled`: the star was
    /// built, and `fill_star` has reset the latter while it read the
    /// boundary's outside neighbours (then no longer across the old faces).
    fn clear_marks(&mut self, filled: bool) {
        let mark = &mut self.mark;
        for &t in &self.cavity {
            mark[t.idx()] = 0;
        }
        if !filled {
            for &bf in &self.boundary {
                mark[self.mesh.adj(bf.tet(), bf.local()).tet().idx()] = 0;
            }
        }
    }

    /// Grow the conflict region of `p` (to become vertex `v`) from `t0`.
    ///
    /// Depth first, from an explicit stack; a tetrahedron entered from a
    /// cavity tetrahedron skips the face it was entered through (its
    /// neighbour there is in the cavity). The outcome of a conflict test is
    /// as likely one way as the other, so it is used without branching: the
    /// tested tetrahedron is written to the next slot of both the lists it
    /// may join (the cavity and its stack, or the boundary), and only the
    /// counts of the one it joins advance (buffers with their own counts,
    /// copied to `cavity` and `boundary` at the end). The tetrahedra marked
    /// outside are not listed: each lies across a boundary face.
    fn find_cavity(&mut self, t0: TetId, v: VertId, p: DVec3) {
        let pa = p.to_array();
        let key = if self.keys.is_empty() {
            u64::from(v.0)
        } else {
            u64::from(self.keys[v.idx()])
        };
        let bulk = self.bulk;
        // Disjoint borrows, so that the loop keeps the arrays in registers.
        let Delaunay {
            mesh,
            mark,
            keys,
            cavity,
            stack,
            boundary,
            search_bufs: (cav, bnd),
            ..
        } = self;
        // The mesh is only read here: its records, its points and the
        // marks as local slices, whose addresses and lengths stay in
        // registers across the stores of the loop.
        let mesh: &TetMesh = mesh;
        let bound = static_bound(mesh);
        let recs = mesh.tet_records();
        let pts = mesh.points();
        let mark = &mut mark[..];
        let keys = &keys[..];
        let (mut ncav, mut nbnd, mut nstk) = (0usize, 0usize, 0usize);
        let mut constrained = 0u8;
        // Room for the four faces of one more cavity tetrahedron.
        fn room<T: Copy>(buf: &mut Vec<T>, n: usize, fill: T) {
            if buf.len() < n + 4 {
                buf.resize(2 * buf.len() + 64, fill);
            }
        }
        room(cav, 0, TetId::NONE);
        mark[t0.idx()] = IN;
        cav[0] = t0;
        ncav += 1;
        // The root has no entry face: FACES_BUT[4] is all four.
        let mut next = Some((t0, 4usize));
        while let Some((t, entry)) = next {
            room(cav, ncav, TetId::NONE);
            room(bnd, nbnd, TetFace::NONE);
            room(stack, nstk, TetFace::NONE);
            // As slices for the four faces: lengths in registers.
            let (cav_s, bnd_s, stk_s) = (&mut cav[..], &mut bnd[..], &mut stack[..]);
            // A bulk build has no constrained faces.
            let bits = if bulk { 0 } else { mesh.constraint_bits(t) };
            constrained |= bits;
            let adj = recs[t.idx()].adj;
            for &i in FACES_BUT[entry] {
                let n = adj[i];
                let nt = n.tet();
                let m = mark[nt.idx()];
                if m == IN {
                    continue;
                }
                if bits & (1 << i) != 0 || m == OUT {
                    bnd_s[nbnd] = TetFace::new(t, i);
                    nbnd += 1;
                    continue;
                }
                let inside = conflict_in(recs, pts, keys, nt, &pa, key, bound);
                mark[nt.idx()] = if inside { IN } else { OUT };
                cav_s[ncav] = nt;
                stk_s[nstk] = n;
                bnd_s[nbnd] = TetFace::new(t, i);
                ncav += usize::from(inside);
                nstk += usize::from(inside);
                nbnd += usize::from(!inside);
            }
            next = if nstk > 0 {
                nstk -= 1;
                Some((stack[nstk].tet(), stack[nstk].local()))
            } else {
                None
            };
        }
        cavity.clear();
        cavity.extend_from_slice(&cav[..ncav]);
        boundary.clear();
        boundary.extend_from_slice(&bnd[..nbnd]);
        self.cavity_constrained = constrained != 0;
    }

    /// Whether a constraint cut the Bowyer–Watson cavity of `p` (to become
    /// vertex `v`) short: a constrained face has the cavity on both sides,
    /// or the tetrahedron across a constrained face of the cavity's
    /// boundary is in conflict with `p`.
    fn cavity_cut_short(&self, v: VertId, p: DVec3) -> bool {
        for &t in &self.cavity {
            let bits = self.mesh.constraint_bits(t);
            if bits != 0
                && (0..4).any(|i| bits & (1 << i) != 0 && self.mark[self.mesh.adj(t, i).tet().idx()] == IN)
            {
                return true;
            }
        }
        let pa = p.to_array();
        let key = if self.keys.is_empty() {
            u64::from(v.0)
        } else {
            u64::from(self.keys[v.idx()])
        };
        self.boundary.iter().any(|bf| {
            self.mesh.is_constrained(bf.tet(), bf.local())
                && conflict(
                    &self.mesh,
                    &self.keys,
                    self.mesh.adj(bf.tet(), bf.local()).tet(),
                    &pa,
                    key,
                )
        })
    }

    /// With constrained faces, the region reachable without crossing them
    /// may hold both sides of a constrained face, or have boundary faces
    /// that `p` does not strictly see (p behind or on a constrained face
    /// near a concave part of the surface). Such a cavity has no valid star
    /// and shrinking it would leave non-Delaunay faces or a pinched
    /// boundary, so the insertion is refused instead. Returns true when
    /// every finite boundary face is strictly visible, no constrained face
    /// is inside, and the hull tetrahedron beyond every boundary face
    /// through infinity is out of conflict with `p` (to become vertex `v`):
    /// a constrained face through infinity could otherwise stop the cavity
    /// short of hull tetrahedra that `p` sees, and the new hull would not
    /// be convex.
    fn cavity_is_star_shaped(&self, v: VertId, p: DVec3) -> bool {
        let pa = p.to_array();
        let key = if self.keys.is_empty() {
            u64::from(v.0)
        } else {
            u64::from(self.keys[v.idx()])
        };
        for &t in &self.cavity {
            for i in 0..4 {
                let n = self.mesh.adj(t, i).tet();
                if self.mark[n.idx()] == IN {
                    if self.mesh.is_constrained(t, i) {
                        return false;
                    }
                    continue;
                }
                let verts = self.mesh.tet(t);
                let f = FACE_VERTS[i];
                let fv = [verts[f[0]], verts[f[1]], verts[f[2]]];
                if fv.iter().any(|w| w.is_infinite()) {
                    // Only a constraint stops a cavity at a hull
                    // tetrahedron in conflict.
                    if self.mesh.is_constrained(t, i) && conflict(&self.mesh, &self.keys, n, &pa, key) {
                        return false;
                    }
                    continue;
                }
                if orient3d(self.mesh.p(fv[0]), self.mesh.p(fv[1]), self.mesh.p(fv[2]), &pa) != Sign::Positive
                {
                    return false;
                }
            }
        }
        true
    }

    /// A cavity cut short by constrained faces (whose outer tetrahedra may
    /// still be in conflict) can give a star that is not locally Delaunay
    /// across a face between two new tetrahedra next to a constrained
    /// boundary face — a 3D constrained Delaunay tetrahedralization need not
    /// exist — and once the mesh is only constrained Delaunay, a cavity
    /// tetrahedron's sphere may hold vertices hidden behind constraints.
    /// That holds for the outer tetrahedra of a cavity that touches no
    /// constraint too: a vertex of the cavity inside the sphere of an outer
    /// tetrahedron, hidden from it by a constraint further away, may see
    /// the new tetrahedron on that face (found with dense random
    /// constraints and with points inserted beyond constrained hull faces).
    /// So when the cavity touches a constrained face, or the mesh may be
    /// only constrained Delaunay, test every face
    /// between two new tetrahedra before changing anything: for every pair
    /// of boundary faces sharing an edge, the apex of each must lie outside
    /// the sphere of the other's new tetrahedron (exact, perturbed as the
    /// rest of the kernel). Faces towards the outside are Delaunay by the
    /// Bowyer–Watson lemma (the outer tetrahedron is not in conflict and
    /// `p` strictly sees the face).
    fn star_is_delaunay(&mut self, v: VertId, p: DVec3) -> bool {
        let pa = p.to_array();
        let index = if self.keys.is_empty() {
            u64::from(v.0)
        } else {
            u64::from(self.keys[v.idx()])
        };
        // Pairs of finite boundary faces sharing an edge, matched through
        // the edge hash table of `fill_star` under a stamp of their own
        // (and a fresh one left for `fill_star`): the boundary of a valid
        // star is a sphere, so every edge is met twice, or once beside a
        // face through infinity.
        self.next_stamp();
        let need = ((self.boundary.len() * 3).next_power_of_two() * 2).max(64);
        if self.edge_table.len() < need {
            self.edge_table.resize(need, (0, 0, TetFace::NONE));
        }
        let mut table = std::mem::take(&mut self.edge_table);
        let mask = table.len() - 1;
        let stamp = self.stamp;
        let mut ok = true;
        'faces: for (k, &fb) in self.boundary.iter().enumerate() {
            let f = self.mesh.face_verts(fb.tet(), fb.local());
            if f.iter().any(|w| w.is_infinite()) {
                continue;
            }
            for (a, b) in [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])] {
                let key = edge_key(a, b);
                let mut h = (key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 32) as usize & mask;
                loop {
                    let slot = &mut table[h];
                    if slot.0 != stamp {
                        // The table's face slot holds the boundary index.
                        *slot = (stamp, key, TetFace(k as u32));
                        break;
                    }
                    if slot.1 == key {
                        // Two faces of one cavity tetrahedron T need no
                        // test: the sphere through p and one face holds,
                        // on T's side, only points inside T's sphere (p
                        // is), so not T's fourth vertex.
                        let fa = self.boundary[slot.2 .0 as usize];
                        if fa.tet() != fb.tet() && !self.pair_is_delaunay(fa, fb, &pa, index) {
                            ok = false;
                            break 'faces;
                        }
                        break;
                    }
                    h = (h + 1) & mask;
                }
            }
        }
        self.edge_table = table;
        self.next_stamp();
        ok
    }

    /// For two cavity boundary faces sharing an edge: the apex of the
    /// second lies outside the sphere of the first's new tetrahedron
    /// (filtered, then exact and perturbed). Only for a valid star: the two
    /// new tetrahedra then lie on either side of their shared face, and the
    /// test is the same (the same five-point determinant) with the roles
    /// swapped, so one suffices.
    fn pair_is_delaunay(&self, fa: TetFace, fb: TetFace, pa: &P3, index: u64) -> bool {
        let key = |w: VertId| -> u64 {
            if self.keys.is_empty() {
                u64::from(w.0)
            } else {
                u64::from(self.keys[w.idx()])
            }
        };
        let va = self.mesh.face_verts(fa.tet(), fa.local());
        let vb = self.mesh.face_verts(fb.tet(), fb.local());
        // The apex of fb: its vertex not on the shared edge.
        let apex = *vb.iter().find(|w| !va.contains(w)).expect("apex");
        let (tet, i) = (self.mesh.tet(fa.tet()), fa.local());
        let pts: [&[f64; 3]; 4] = std::array::from_fn(|k| if k == i { pa } else { self.mesh.p(tet[k]) });
        let e = self.mesh.p(apex);
        let s = match insphere_filter(pts[0], pts[1], pts[2], pts[3], e) {
            Some(s) => s,
            None => {
                let ix: [u64; 4] = std::array::from_fn(|k| if k == i { index } else { key(tet[k]) });
                insphere_sos(
                    Indexed::new(pts[0], ix[0]),
                    Indexed::new(pts[1], ix[1]),
                    Indexed::new(pts[2], ix[2]),
                    Indexed::new(pts[3], ix[3]),
                    Indexed::new(e, key(apex)),
                )
            }
        };
        s != Sign::Positive
    }

    /// Replace the cavity by the star of `v` over its boundary faces.
    fn fill_star(&mut self, v: VertId) {
        // Snapshot each boundary face (new tet's vertices, outside
        // neighbour, constraint bit, region) before the cavity slots are
        // recycled for the new tetrahedra. A bulk build has neither regions
        // nor constraints, so it does not read them (two arrays, two cache
        // misses per cavity tetrahedron less).
        self.star.clear();
        let bulk = self.bulk;
        for &bf in &self.boundary {
            let (t, i) = (bf.tet(), bf.local());
            // Lane by lane, not `verts[i] = v` after a copy: a store at a
            // variable index followed by a 16-byte reload of the array
            // defeats store forwarding (about 15% of this function's time).
            let old = self.mesh.tet(t);
            let verts: [VertId; 4] = std::array::from_fn(|k| if k == i { v } else { old[k] });
            let outside = self.mesh.adj(t, i);
            // The outside neighbour's mark (out, or none across a
            // constraint), reset here (see `clear_marks`).
            self.mark[outside.tet().idx()] = 0;
            self.star.push(StarFace {
                verts,
                local: i as u8,
                constrained: !bulk && self.mesh.is_constrained(t, i),
                outside,
                region: if bulk { EXTERIOR } else { self.mesh.region(t) },
            });
        }
        let nb = self.star.len();
        // The new tetrahedra take the cavity's slots in the order that
        // freeing the cavity and allocating from the free list (last in,
        // first out) would give them, written in place: new tet k < T gets
        // cavity[T - 1 - k]; the rest come from the free list; a cavity
        // with more tetrahedra than the star frees its first T - nb.
        let nc = self.cavity.len();
        for &t in &self.cavity[..nc.saturating_sub(nb)] {
            self.mesh.free_tet(t);
        }
        self.new_tets.clear();
        // Hash table linking new tets across faces through v: the key is the
        // sorted edge opposite v in the shared face; every key occurs twice.
        let need = ((nb * 3).next_power_of_two() * 2).max(64);
        if self.edge_table.len() < need {
            self.edge_table.resize(need, (0, 0, TetFace::NONE));
        }
        let stamp = self.stamp;
        // Disjoint borrows, so that the loop keeps the arrays in registers;
        // the table sliced to a power of two so that masked indices need no
        // bounds check.
        let Delaunay {
            mesh,
            star,
            cavity,
            new_tets,
            edge_table,
            ..
        } = self;
        debug_assert!(edge_table.len().is_power_of_two());
        let table = &mut edge_table[..];
        for (k, sf) in star.iter().enumerate() {
            let i = sf.local as usize;
            let nt = if k < nc {
                // Every face of the reused slot is linked below (the
                // outside one here, the others through the edge table).
                let t = cavity[nc - 1 - k];
                mesh.set_tet(t, sf.verts);
                if !bulk {
                    mesh.set_constraint_bits(t, 0);
                }
                t
            } else {
                mesh.alloc_tet(sf.verts)
            };
            if !bulk {
                mesh.set_region(nt, sf.region);
            }
            new_tets.push(nt);
            mesh.link(TetFace::new(nt, i), sf.outside);
            if sf.constrained {
                mesh.set_constrained(nt, i, true);
            }
            // The three faces through v, with the edge indices constant.
            let verts = &sf.verts;
            match i {
                0 => link_star_faces::<0>(mesh, table, stamp, nt, verts),
                1 => link_star_faces::<1>(mesh, table, stamp, nt, verts),
                2 => link_star_faces::<2>(mesh, table, stamp, nt, verts),
                _ => link_star_faces::<3>(mesh, table, stamp, nt, verts),
            }
        }
        for &nt in self.new_tets.iter().filter(|_| !self.bulk) {
            for w in self.mesh.tet(nt) {
                if !w.is_infinite() {
                    self.mesh.set_vert_tet(w, nt);
                }
            }
        }
        self.grow_marks();
        if let Some(&t) = self.new_tets.iter().find(|&&t| !self.mesh.is_hull(t)) {
            self.last = t;
        } else if let Some(&t) = self.new_tets.first() {
            self.last = t;
        }
    }
}

/// A cavity boundary face, saved before the cavity is freed.
#[derive(Clone, Copy, Debug)]
pub(crate) struct StarFace {
    verts: [VertId; 4],
    local: u8,
    constrained: bool,
    outside: TetFace,
    region: u32,
}

/// Link the faces through `v` (local vertex `I`) of new tetrahedron `nt`
/// through the edge hash table (`table.len()` a power of two): the key is
/// the sorted edge opposite `v` in the face; the first face with a key
/// waits in the table, the second links both.
#[inline(always)]
fn link_star_faces<const I: usize>(
    mesh: &mut TetMesh,
    table: &mut [(u32, u64, TetFace)],
    stamp: u32,
    nt: TetId,
    verts: &[VertId; 4],
) {
    let mask = table.len() - 1;
    for (j, &(l0, l1)) in OTHER_TWO[I].iter().enumerate() {
        if j == I {
            continue;
        }
        // Face j of the new tet holds v and the other two vertices.
        let key = edge_key(verts[l0], verts[l1]);
        let mut h = (key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 32) as usize & mask;
        loop {
            let slot = &mut table[h];
            if slot.0 != stamp {
                *slot = (stamp, key, TetFace::new(nt, j));
                break;
            }
            if slot.1 == key {
                mesh.link(TetFace::new(nt, j), slot.2);
                break;
            }
            h = (h + 1) & mask;
        }
    }
}

/// For local vertex `i` (the new point) and face `j != i`: the two local
/// vertices other than `i` and `j`.
const OTHER_TWO: [[(usize, usize); 4]; 4] = {
    let mut t = [[(0, 0); 4]; 4];
    let mut i = 0;
    while i < 4 {
        let mut j = 0;
        while j < 4 {
            let mut a = 4;
            let mut b = 4;
            let mut l = 0;
            while l < 4 {
                if l != i && l != j {
                    if a == 4 {
                        a = l;
                    } else {
                        b = l;
                    }
                }
                l += 1;
            }
            if i != j {
                t[i][j] = (a, b);
            }
            j += 1;
        }
        i += 1;
    }
    t
};

#[cfg(test)]
mod tests {
    use super::*;
    use cvdt_test_support::random_points;
    use cvdt_tetmesh::VertKind;

    /// Every mark is reset after each insertion, whether the star was
    /// built, the point was a duplicate, or a constrained cavity was
    /// refused or deferred (the marks of tetrahedra tested outside are
    /// reset through the boundary faces, not from a list).
    #[test]
    fn marks_are_reset_after_every_insertion() {
        let pts = random_points(400, 5, DVec3::ZERO, DVec3::ONE);
        let (mut mesh, _) = Delaunay::from_points(&pts[..200]).expect("mesh");
        let tets: Vec<TetId> = mesh.live_tets().collect();
        for (k, &t) in tets.iter().enumerate() {
            if !mesh.is_hull(t) {
                mesh.set_region(t, 1 + (k % 3) as u32);
                if k % 7 == 0 && !mesh.is_hull(mesh.adj(t, 0).tet()) {
                    mesh.set_constrained(t, 0, true);
                }
            }
        }
        let mut d = Delaunay::from_mesh(mesh);
        let (mut refused, mut deferred) = (0, 0);
        for (k, &p) in pts[200..].iter().enumerate() {
            if k % 3 == 0 {
                deferred += usize::from(matches!(
                    d.insert_unless_cut(p, VertKind::Interior, TetId::NONE),
                    Ok(None)
                ));
            } else {
                refused += usize::from(d.insert(p, VertKind::Interior, TetId::NONE).is_err());
            }
            // A duplicate too.
            let _ = d.insert(pts[k], VertKind::Interior, TetId::NONE);
            assert!(d.mark.iter().all(|&m| m == 0), "a mark left after point {k}");
        }
        assert!(
            refused > 0 && deferred > 0,
            "{refused} refused, {deferred} deferred"
        );
    }
}
