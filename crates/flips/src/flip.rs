//! The three topological flips of Du–Wang 2003 §5 (after Joe 1995 and
//! Freitag–Ollivier-Gooch 1997): Flip2-3 (a face between two tetrahedra
//! replaced by the edge joining their apices), Flip3-2 (its inverse) and
//! Flip4-4 (an edge of an octahedron of four tetrahedra swapped to one of the
//! two other diagonals).
//!
//! A flip is first *planned* ([`plan_flip23`], [`plan_flip32`],
//! [`plan_flip44`]): the plan checks every rule and computes the worst
//! quality before and after, without touching the mesh. [`apply`] then
//! performs it. The convenience functions [`flip23`], [`flip32`] and
//! [`flip44`] do both, whatever the quality.
//!
//! **Legality** (the rules a plan enforces):
//! * every tetrahedron involved is live, finite (no [`VertId::INFINITE`]) and
//!   in one region, not [`EXTERIOR`];
//! * no removed face is constrained (2-3: the shared face; 3-2 and 4-4:
//!   every face around the removed edge, so a surface edge is never
//!   removed);
//! * every new tetrahedron is Positive under the exact `orient3d`. The new
//!   tetrahedra are built from the old ones so that they form a coherently
//!   oriented chain with the same boundary faces; all-positive then implies
//!   that they tile exactly the union of the old ones (degree argument), so
//!   region volumes and boundaries are unchanged.
//!
//! [`apply`] relinks the outer faces to the outside neighbours (with their
//! local face indices), copies the constraint bits of outer faces and the
//! region, and updates `vert_tet` of every vertex involved.

use crate::tet_quality;
use cvdt_predicates::{orient3d, Sign};
use cvdt_tetmesh::{TetFace, TetId, TetMesh, VertId, EXTERIOR, FACE_VERTS};

/// Which flip a plan performs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FlipKind {
    /// Two tetrahedra sharing a face → three around a new edge.
    TwoThree,
    /// Three tetrahedra around an edge → two sharing a new face.
    ThreeTwo,
    /// Four tetrahedra around an edge (an octahedron) → four around another diagonal.
    FourFour,
}

/// Why a flip is not legal.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum FlipError {
    /// A tetrahedron involved is deleted, or the edge is not in the tetrahedron.
    #[error("the tetrahedron is deleted or does not hold the face/edge")]
    NotInMesh,
    /// A tetrahedron involved touches the vertex at infinity.
    #[error("a tetrahedron involved is a hull tetrahedron")]
    Hull,
    /// A tetrahedron involved is exterior, or two are in different regions.
    #[error("the tetrahedra involved are exterior or in different regions")]
    Region,
    /// A face the flip would remove is constrained (or the edge is a surface edge).
    #[error("the flip would remove a constrained face or a surface edge")]
    Constrained,
    /// The edge does not have the number of tetrahedra the flip needs.
    #[error("the edge has {0} tetrahedra around it")]
    RingSize(usize),
    /// A new tetrahedron would not be positively oriented (exact `orient3d`).
    #[error("a new tetrahedron would be flat or inverted")]
    Geometry,
}

/// A legal flip, ready for [`apply`], with the worst quality before and after.
///
/// A plan is only valid for the mesh state it was made from: apply it before
/// any other change to the mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlipPlan {
    kind: FlipKind,
    old: [TetId; 4],
    n_old: usize,
    new: [[VertId; 4]; 4],
    n_new: usize,
    region: u32,
    old_min_q: f64,
    new_min_q: f64,
}

impl FlipPlan {
    /// Which flip.
    pub fn kind(&self) -> FlipKind {
        self.kind
    }

    /// The tetrahedra the flip removes.
    pub fn old_tets(&self) -> &[TetId] {
        &self.old[..self.n_old]
    }

    /// The vertices of the tetrahedra the flip creates (each positively oriented).
    pub fn new_tets(&self) -> &[[VertId; 4]] {
        &self.new[..self.n_new]
    }

    /// Worst quality Q of the removed tetrahedra.
    pub fn old_min_q(&self) -> f64 {
        self.old_min_q
    }

    /// Worst quality Q of the created tetrahedra.
    pub fn new_min_q(&self) -> f64 {
        self.new_min_q
    }

    /// True when the worst quality strictly rises by more than `min_gain`.
    pub fn improves(&self, min_gain: f64) -> bool {
        self.new_min_q > self.old_min_q + min_gain
    }
}

/// The tetrahedra a flip created ([`apply`] returns them in plan order).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NewTets {
    tets: [TetId; 4],
    len: usize,
}

impl NewTets {
    /// The new tetrahedra.
    pub fn as_slice(&self) -> &[TetId] {
        &self.tets[..self.len]
    }
}

fn positive(mesh: &TetMesh, t: &[VertId; 4]) -> bool {
    orient3d(mesh.p(t[0]), mesh.p(t[1]), mesh.p(t[2]), mesh.p(t[3])) == Sign::Positive
}

/// Common checks of the tetrahedra a flip removes; returns their region.
fn check_old(mesh: &TetMesh, tets: &[TetId]) -> Result<u32, FlipError> {
    let region = mesh.region(tets[0]);
    for &t in tets {
        if t.idx() >= mesh.num_tet_slots() || !mesh.is_live(t) {
            return Err(FlipError::NotInMesh);
        }
        if mesh.is_hull(t) {
            return Err(FlipError::Hull);
        }
        let r = mesh.region(t);
        if r == EXTERIOR || r != region {
            return Err(FlipError::Region);
        }
    }
    Ok(region)
}

fn min_q(mesh: &TetMesh, tets: impl IntoIterator<Item = [VertId; 4]>) -> f64 {
    tets.into_iter()
        .map(|t| tet_quality(mesh, &t))
        .fold(f64::INFINITY, f64::min)
}

/// Plan the 2-3 flip of face `face` (face `face.local()` of `face.tet()`)
/// and the tetrahedron across it.
///
/// The new edge joins the two apices; it must cross the interior of the
/// shared face, which is exactly when the three new tetrahedra are Positive.
pub fn plan_flip23(mesh: &TetMesh, face: TetFace) -> Result<FlipPlan, FlipError> {
    let t = face.tet();
    let i = face.local();
    if t.idx() >= mesh.num_tet_slots() || !mesh.is_live(t) {
        return Err(FlipError::NotInMesh);
    }
    let n = mesh.adj(t, i);
    if n == TetFace::NONE {
        return Err(FlipError::NotInMesh);
    }
    let u = n.tet();
    let region = check_old(mesh, &[t, u])?;
    if mesh.is_constrained(t, i) {
        return Err(FlipError::Constrained);
    }
    let [p, q, r] = mesh.face_verts(t, i);
    let a = mesh.tet(t)[i];
    let b = mesh.tet(u)[n.local()];
    // [p, q, r, a] is positive; replacing one face vertex by b keeps the
    // coherent orientation.
    let new = [[p, q, b, a], [q, r, b, a], [r, p, b, a]];
    if !new.iter().all(|nt| positive(mesh, nt)) {
        return Err(FlipError::Geometry);
    }
    Ok(FlipPlan {
        kind: FlipKind::TwoThree,
        old: [t, u, TetId::NONE, TetId::NONE],
        n_old: 2,
        new: [new[0], new[1], new[2], [VertId::DEAD; 4]],
        n_new: 3,
        region,
        old_min_q: min_q(mesh, [mesh.tet(t), mesh.tet(u)]),
        new_min_q: min_q(mesh, new),
    })
}

/// The ring of tetrahedra around edge `(a, b)` of `t`, checked for the
/// edge rules; `N` is the ring size the flip needs. Returns the ring in
/// rotation order and the ring vertices `e[k]` shared by `ring[k]` and
/// `ring[k + 1]`.
fn edge_ring<const N: usize>(
    mesh: &TetMesh,
    t: TetId,
    a: VertId,
    b: VertId,
) -> Result<([TetId; N], [VertId; N], u32), FlipError> {
    if t.idx() >= mesh.num_tet_slots() || !mesh.is_live(t) || a == b {
        return Err(FlipError::NotInMesh);
    }
    let v = mesh.tet(t);
    if !v.contains(&a) || !v.contains(&b) {
        return Err(FlipError::NotInMesh);
    }
    // Walk the ring by hand (bounded by N + 1) to avoid allocation.
    let mut ring = [TetId::NONE; N];
    let mut shared = [VertId::DEAD; N];
    let mut cur = t;
    let Some(&first) = v.iter().find(|&&w| w != a && w != b) else {
        return Err(FlipError::NotInMesh);
    };
    let mut across = first;
    let mut len = 0;
    loop {
        if len == N {
            // Ring longer than N: count on to report it (bounded walk).
            return Err(FlipError::RingSize(N + 1));
        }
        ring[len] = cur;
        let cv = mesh.tet(cur);
        let k = cv.iter().position(|&w| w == across).ok_or(FlipError::NotInMesh)?;
        let keep = *cv
            .iter()
            .find(|&&w| w != a && w != b && w != across)
            .ok_or(FlipError::NotInMesh)?;
        // The face opposite `across` holds a, b, keep: it is a face around the edge.
        if mesh.is_constrained(cur, k) {
            return Err(FlipError::Constrained);
        }
        shared[len] = keep;
        len += 1;
        let nb = mesh.adj(cur, k);
        if nb == TetFace::NONE {
            return Err(FlipError::NotInMesh);
        }
        cur = nb.tet();
        if cur == t {
            break;
        }
        across = keep;
    }
    if len != N {
        return Err(FlipError::RingSize(len));
    }
    let region = check_old(mesh, &ring)?;
    Ok((ring, shared, region))
}

/// Plan the 3-2 flip of edge `(a, b)` of tetrahedron `t`: the edge must
/// have exactly three tetrahedra around it, none of its faces constrained.
pub fn plan_flip32(mesh: &TetMesh, t: TetId, a: VertId, b: VertId) -> Result<FlipPlan, FlipError> {
    let (ring, e, region) = edge_ring::<3>(mesh, t, a, b)?;
    let (mut p, mut q) = (e[0], e[1]);
    let r = e[2];
    if orient3d(mesh.p(p), mesh.p(q), mesh.p(r), mesh.p(a)) == Sign::Negative {
        std::mem::swap(&mut p, &mut q);
    }
    // Opposite orientations of the triangle: the two form a coherent chain.
    let new = [[p, q, r, a], [q, p, r, b]];
    if !new.iter().all(|nt| positive(mesh, nt)) {
        return Err(FlipError::Geometry);
    }
    Ok(FlipPlan {
        kind: FlipKind::ThreeTwo,
        old: [ring[0], ring[1], ring[2], TetId::NONE],
        n_old: 3,
        new: [new[0], new[1], [VertId::DEAD; 4], [VertId::DEAD; 4]],
        n_new: 2,
        region,
        old_min_q: min_q(mesh, ring.map(|x| mesh.tet(x))),
        new_min_q: min_q(mesh, new),
    })
}

/// Plan the 4-4 flip of edge `(a, b)` of tetrahedron `t` to one of the two
/// other diagonals of the octahedron (`diagonal` 0 or 1; the diagonals are
/// numbered in the rotation order of the ring around the edge, which is
/// deterministic for a given mesh). The edge must have exactly four
/// tetrahedra around it, none of its faces constrained.
pub fn plan_flip44_diagonal(
    mesh: &TetMesh,
    t: TetId,
    a: VertId,
    b: VertId,
    diagonal: usize,
) -> Result<FlipPlan, FlipError> {
    let (ring, e, region) = edge_ring::<4>(mesh, t, a, b)?;
    let d = diagonal & 1;
    // The new edge (x, z) and the ring (a, e[d+1], b, e[d+3]) around it.
    let (mut x, mut z) = (e[d], e[d + 2]);
    let ys = [a, e[d + 1], b, e[(d + 3) % 4]];
    if orient3d(mesh.p(x), mesh.p(z), mesh.p(ys[0]), mesh.p(ys[1])) == Sign::Negative {
        std::mem::swap(&mut x, &mut z);
    }
    let new: [[VertId; 4]; 4] = std::array::from_fn(|k| [x, z, ys[k], ys[(k + 1) % 4]]);
    if !new.iter().all(|nt| positive(mesh, nt)) {
        return Err(FlipError::Geometry);
    }
    Ok(FlipPlan {
        kind: FlipKind::FourFour,
        old: ring,
        n_old: 4,
        new,
        n_new: 4,
        region,
        old_min_q: min_q(mesh, ring.map(|x| mesh.tet(x))),
        new_min_q: min_q(mesh, new),
    })
}

/// Plan the better (higher worst Q; diagonal 0 on a tie) of the two legal
/// 4-4 flips of edge `(a, b)` of `t`.
pub fn plan_flip44(mesh: &TetMesh, t: TetId, a: VertId, b: VertId) -> Result<FlipPlan, FlipError> {
    let p0 = plan_flip44_diagonal(mesh, t, a, b, 0);
    if matches!(p0, Err(e) if e != FlipError::Geometry) {
        return p0;
    }
    let p1 = plan_flip44_diagonal(mesh, t, a, b, 1);
    match (p0, p1) {
        (Ok(x), Ok(y)) => Ok(if y.new_min_q > x.new_min_q { y } else { x }),
        (Ok(x), Err(_)) => Ok(x),
        (Err(_), y) => y,
    }
}

/// Plan the edge flip of `(a, b)` of `t` the ring size calls for: 3-2 for
/// three tetrahedra, the better 4-4 for four.
pub fn plan_edge_flip(mesh: &TetMesh, t: TetId, a: VertId, b: VertId) -> Result<FlipPlan, FlipError> {
    match plan_flip32(mesh, t, a, b) {
        Err(FlipError::RingSize(4)) => plan_flip44(mesh, t, a, b),
        other => other,
    }
}

/// Perform a planned flip: remove the old tetrahedra, create the new ones
/// (reusing the freed slots), link them to each other and to the outside
/// neighbours, copy constraint bits of outer faces and the region, and
/// update `vert_tet`. Returns the new tetrahedra in the order of
/// [`FlipPlan::new_tets`].
pub fn apply(mesh: &mut TetMesh, plan: &FlipPlan) -> NewTets {
    // Outer faces: (sorted vertices, outside neighbour, constrained).
    let mut outer = [([VertId::DEAD; 3], TetFace::NONE, false); 8];
    let mut n_outer = 0;
    let old = plan.old_tets();
    for &t in old {
        debug_assert!(mesh.is_live(t));
        for i in 0..4 {
            let nb = mesh.adj(t, i);
            if old.contains(&nb.tet()) {
                continue;
            }
            let mut f = mesh.face_verts(t, i);
            f.sort_unstable();
            outer[n_outer] = (f, nb, mesh.is_constrained(t, i));
            n_outer += 1;
        }
    }
    let expected_outer = if plan.kind == FlipKind::FourFour { 8 } else { 6 };
    debug_assert_eq!(n_outer, expected_outer);
    for &t in old {
        mesh.free_tet(t);
    }
    let mut made = NewTets {
        tets: [TetId::NONE; 4],
        len: plan.n_new,
    };
    for (k, &verts) in plan.new_tets().iter().enumerate() {
        let t = mesh.alloc_tet(verts);
        mesh.set_region(t, plan.region);
        made.tets[k] = t;
    }
    // Faces of new tetrahedra: outer ones link outside, inner ones pair up.
    let mut inner: [([VertId; 3], TetFace); 16] = [([VertId::DEAD; 3], TetFace::NONE); 16];
    let mut n_inner = 0;
    for k in 0..plan.n_new {
        let t = made.tets[k];
        let mut bits = 0u8;
        for i in 0..4 {
            let mut f = mesh.face_verts(t, i);
            f.sort_unstable();
            let here = TetFace::new(t, i);
            if let Some(o) = outer[..n_outer].iter().find(|o| o.0 == f) {
                if o.1 != TetFace::NONE {
                    mesh.link(here, o.1);
                } else {
                    mesh.set_adj_one(t, i, TetFace::NONE);
                }
                if o.2 {
                    bits |= 1 << i;
                }
            } else if let Some(pos) = inner[..n_inner].iter().position(|x| x.0 == f) {
                let other = inner[pos].1;
                mesh.link(here, other);
                inner[pos] = inner[n_inner - 1];
                n_inner -= 1;
            } else {
                inner[n_inner] = (f, here);
                n_inner += 1;
            }
        }
        mesh.set_constraint_bits(t, bits);
        for v in mesh.tet(t) {
            mesh.set_vert_tet(v, t);
        }
    }
    debug_assert_eq!(n_inner, 0, "new tetrahedra do not close up");
    made
}

/// Flip2-3 of face `face` if legal (whatever the quality); returns the three new tetrahedra.
pub fn flip23(mesh: &mut TetMesh, face: TetFace) -> Result<[TetId; 3], FlipError> {
    let plan = plan_flip23(mesh, face)?;
    let n = apply(mesh, &plan);
    Ok([n.tets[0], n.tets[1], n.tets[2]])
}

/// Flip3-2 of edge `(a, b)` of `t` if legal (whatever the quality); returns the two new tetrahedra.
pub fn flip32(mesh: &mut TetMesh, t: TetId, a: VertId, b: VertId) -> Result<[TetId; 2], FlipError> {
    let plan = plan_flip32(mesh, t, a, b)?;
    let n = apply(mesh, &plan);
    Ok([n.tets[0], n.tets[1]])
}

/// Flip4-4 of edge `(a, b)` of `t` to diagonal `diagonal` (0 or 1) if legal
/// (whatever the quality); returns the four new tetrahedra.
pub fn flip44(
    mesh: &mut TetMesh,
    t: TetId,
    a: VertId,
    b: VertId,
    diagonal: usize,
) -> Result<[TetId; 4], FlipError> {
    let plan = plan_flip44_diagonal(mesh, t, a, b, diagonal)?;
    Ok(apply(mesh, &plan).tets)
}

/// Local vertex pairs of the six edges of a tetrahedron.
pub const TET_EDGES: [[usize; 2]; 6] = [[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]];

// FACE_VERTS is the orientation convention the 2-3 construction relies on.
const _: () = assert!(FACE_VERTS[3][0] == 0 && FACE_VERTS[3][1] == 1 && FACE_VERTS[3][2] == 2);
