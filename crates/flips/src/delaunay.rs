//! Restoring the constrained Delaunay property by flips after vertices
//! moved (Lloyd's relocation step, as an alternative to rebuilding the
//! mesh by reinsertion).
//!
//! A face is *locally Delaunay* when the apex across it is outside the
//! circumsphere of the tetrahedron on this side: the same exact, symbolically
//! perturbed test as the Delaunay kernel ([`TetMesh::conflict`]). A
//! constrained face needs nothing. A mesh whose unconstrained faces are all
//! locally Delaunay is constrained Delaunay.
//!
//! [`restore_delaunay`] checks the faces of the given tetrahedra and flips
//! every locally non-Delaunay face that can be flipped (the classical flip
//! algorithm; Joe 1991, Edelsbrunner–Shah 1996):
//! * Flip2-3 when the segment joining the two apices crosses the face;
//! * otherwise Flip3-2 on an edge of the face with exactly three tetrahedra
//!   around it: its ring is the two tetrahedra and a third through both
//!   apices, the five points are in convex position, and since the
//!   configuration with the non-Delaunay face is the upper one of the two
//!   triangulations of those five points, the other one is the lower.
//!
//! Each such flip lowers the triangulation lifted to the paraboloid
//! (strictly, under the symbolic perturbation), so the algorithm
//! terminates. In 3D it can get stuck: a non-Delaunay face whose union is
//! not convex and whose reflex edge has more than three tetrahedra. The
//! caller then rebuilds. The flips never remove a constrained face or a
//! surface edge and never mix regions (see [`crate::flip`]); each is
//! decided by exact `orient3d`.

use crate::flip::{apply, plan_flip23, plan_flip32, FlipPlan};
use cvdt_predicates::Sign;
use cvdt_tetmesh::{TetFace, TetId, TetMesh, VertId, EXTERIOR};

/// What [`restore_delaunay`] did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct DelaunayRepair {
    /// Flip2-3 performed.
    pub flips23: usize,
    /// Flip3-2 performed.
    pub flips32: usize,
    /// Locally non-Delaunay, unconstrained faces left that no flip could
    /// remove, once each (empty: every face reached is locally Delaunay or
    /// constrained).
    pub stuck: Vec<TetFace>,
}

/// Flip the faces of `seeds` (and of every tetrahedron a flip creates) until
/// each is locally Delaunay, constrained, or cannot be flipped; faces
/// between domain tetrahedra only (hull and [`EXTERIOR`] tetrahedra are
/// left alone). Every tetrahedron must be positively oriented on entry; the
/// mesh stays valid throughout.
///
/// Cost: one exact in-sphere test per face reached (four per tetrahedron,
/// most decided by the floating-point filter) plus a constant per flip.
pub fn restore_delaunay(mesh: &mut TetMesh, seeds: impl IntoIterator<Item = TetId>) -> DelaunayRepair {
    let mut report = DelaunayRepair::default();
    let mut queued = vec![false; mesh.num_tet_slots()];
    let mut stack: Vec<TetId> = Vec::new();
    let push = |t: TetId, queued: &mut Vec<bool>, stack: &mut Vec<TetId>| {
        if t.idx() >= queued.len() {
            queued.resize(t.idx() + 1, false);
        }
        if !queued[t.idx()] {
            queued[t.idx()] = true;
            stack.push(t);
        }
    };
    for t in seeds {
        push(t, &mut queued, &mut stack);
    }
    // Seeds are pushed in the caller's order and popped last first; the
    // order only decides which of several valid flip sequences runs, and it
    // is deterministic.
    stack.reverse();
    let mut stuck: Vec<TetFace> = Vec::new();
    loop {
        while let Some(t) = stack.pop() {
            queued[t.idx()] = false;
            if !in_domain(mesh, t) {
                continue;
            }
            for i in 0..4 {
                // A face whose other tetrahedron is still queued is tested
                // when that one is popped (or, if a flip removes it first,
                // by the new tetrahedra that replace it): once per face.
                let n = mesh.adj(t, i).tet();
                if n != TetId::NONE && n.idx() < queued.len() && queued[n.idx()] {
                    continue;
                }
                if !non_delaunay(mesh, t, i) {
                    continue;
                }
                match plan(mesh, TetFace::new(t, i)) {
                    Some(p) => {
                        match p.kind() {
                            crate::FlipKind::TwoThree => report.flips23 += 1,
                            _ => report.flips32 += 1,
                        }
                        for &n in apply(mesh, &p).as_slice() {
                            push(n, &mut queued, &mut stack);
                        }
                        // `t` is gone.
                        break;
                    }
                    None => stuck.push(TetFace::new(t, i)),
                }
            }
        }
        // Faces that could not be flipped may have changed since: retry
        // the ones still there and still non-Delaunay.
        let mut left = Vec::new();
        for f in std::mem::take(&mut stuck) {
            let (t, i) = (f.tet(), f.local());
            if !in_domain(mesh, t) || !non_delaunay(mesh, t, i) {
                continue;
            }
            if let Some(p) = plan(mesh, f) {
                match p.kind() {
                    crate::FlipKind::TwoThree => report.flips23 += 1,
                    _ => report.flips32 += 1,
                }
                for &n in apply(mesh, &p).as_slice() {
                    push(n, &mut queued, &mut stack);
                }
            } else {
                left.push(f);
            }
        }
        if stack.is_empty() {
            // One entry per face (it may have been reached from both sides).
            left.sort_by_key(|f| face_key(mesh, *f));
            left.dedup_by_key(|f| face_key(mesh, *f));
            report.stuck = left;
            return report;
        }
        stuck = left;
    }
}

/// A face by its sorted vertices.
fn face_key(mesh: &TetMesh, f: TetFace) -> [VertId; 3] {
    let mut k = mesh.face_verts(f.tet(), f.local());
    k.sort_unstable();
    k
}

/// A live, finite tetrahedron of a region.
fn in_domain(mesh: &TetMesh, t: TetId) -> bool {
    mesh.is_live(t) && !mesh.is_hull(t) && mesh.region(t) != EXTERIOR
}

/// Is face `i` of the domain tetrahedron `t` unconstrained, between two
/// domain tetrahedra, and not locally Delaunay?
fn non_delaunay(mesh: &TetMesh, t: TetId, i: usize) -> bool {
    if mesh.is_constrained(t, i) {
        return false;
    }
    let n = mesh.adj(t, i);
    if n == TetFace::NONE || !in_domain(mesh, n.tet()) {
        return false;
    }
    let apex = mesh.tet(n.tet())[n.local()];
    mesh.conflict(t, apex) == Sign::Positive
}

/// The flip that removes the non-Delaunay face `f`: 2-3, or 3-2 on one of
/// its edges.
fn plan(mesh: &TetMesh, f: TetFace) -> Option<FlipPlan> {
    if let Ok(p) = plan_flip23(mesh, f) {
        return Some(p);
    }
    let [a, b, c] = mesh.face_verts(f.tet(), f.local());
    [(a, b), (b, c), (c, a)]
        .into_iter()
        .find_map(|(x, y)| plan_flip32(mesh, f.tet(), x, y).ok())
}
