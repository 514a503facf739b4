//! Vertex removal: the star of a vertex replaced by the Delaunay
//! tetrahedralization of its link.
//!
//! After deleting `v`, the Delaunay tetrahedralization of the other points
//! differs only inside the star of `v` (the hole), and there it is made of
//! tetrahedra of the Delaunay tetrahedralization of the link vertices
//! alone: a tetrahedron filling the hole has an empty sphere with respect to
//! every point, so with respect to the link vertices too. So the hole is
//! filled with the part of that small tetrahedralization (built by the
//! kernel, [`crate::Delaunay::from_points`]) that lies inside the link
//! faces. The small set keeps the perturbation order of the mesh (its
//! points are taken in increasing vertex id), so the result is the one the
//! symbolically perturbed kernel gives for the remaining points.
//!
//! Constrained faces: `v` may not lie on one (its star is then in one
//! region); link faces may be constrained and stay so. Where the mesh is
//! only constrained Delaunay (a constrained link face that the Delaunay
//! tetrahedralization of the link does not have), the removal is refused
//! and the mesh is unchanged.

use crate::Delaunay;
use cvdt_predicates::{orient3d, Sign};
use cvdt_tetmesh::{TetFace, TetId, TetMesh, VertId, FACE_VERTS};
use glam::DVec3;

/// Why a vertex was not removed; the mesh is unchanged.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum RemoveError {
    /// The vertex is in no tetrahedron (already removed, or never inserted).
    #[error("vertex {0} is in no tetrahedron")]
    NotInMesh(u32),
    /// The vertex is on the hull (a hull tetrahedron has it).
    #[error("vertex {0} is on the hull")]
    OnHull(u32),
    /// A constrained face goes through the vertex, or its star spans
    /// several regions.
    #[error("vertex {0} is on a constrained face or between regions")]
    Constrained(u32),
    /// The Delaunay tetrahedralization of the link does not fill the hole
    /// (a constrained link face it lacks, or degenerate link points).
    #[error("the link of vertex {0} has no Delaunay filling")]
    NoFilling(u32),
}

/// One face of the hole's boundary: its vertices (ordered so that the hole
/// is on their positive side), the tetrahedron face across it, and whether
/// it is constrained.
#[derive(Clone, Copy, Debug)]
struct LinkFace {
    verts: [VertId; 3],
    outside: TetFace,
    constrained: bool,
}

/// Remove `v` from `mesh`: its star is replaced by the Delaunay
/// tetrahedralization of its link (same region, link faces keeping their
/// neighbours and constraint marks). `v` stays in the point array, in no
/// tetrahedron (`vert_tet` is [`TetId::NONE`]), so that it can be inserted
/// again, e.g. at a new position. Returns the new tetrahedra.
///
/// Cost: O(k log k) for a link of k vertices (a small kernel run) plus
/// O(star).
pub fn remove_vertex(mesh: &mut TetMesh, v: VertId) -> Result<Vec<TetId>, RemoveError> {
    let mut star = Vec::new();
    mesh.tets_around_vertex(v, &mut star);
    if star.is_empty() {
        return Err(RemoveError::NotInMesh(v.0));
    }
    let region = mesh.region(star[0]);
    if star.iter().any(|&t| mesh.is_hull(t)) {
        return Err(RemoveError::OnHull(v.0));
    }
    let mut link = Vec::with_capacity(star.len());
    for &t in &star {
        if mesh.region(t) != region {
            return Err(RemoveError::Constrained(v.0));
        }
        let i = mesh.local_index(t, v).expect("star tetrahedron holds v");
        for j in 0..4 {
            if j != i && mesh.is_constrained(t, j) {
                return Err(RemoveError::Constrained(v.0));
            }
        }
        // FACE_VERTS[i] is counter-clockwise seen from vertex i: v, inside
        // the hole, is on its positive side.
        let f = FACE_VERTS[i].map(|k| mesh.tet(t)[k]);
        link.push(LinkFace {
            verts: f,
            outside: mesh.adj(t, i),
            constrained: mesh.is_constrained(t, i),
        });
    }
    // The link vertices in increasing id: local index order = perturbation
    // order of the mesh.
    let mut ids: Vec<VertId> = link.iter().flat_map(|f| f.verts).collect();
    ids.sort_unstable();
    ids.dedup();
    let local = |w: VertId| ids.binary_search(&w).expect("link vertex") as u32;
    let points: Vec<DVec3> = ids.iter().map(|&w| mesh.point(w)).collect();
    let Ok((small, report)) = Delaunay::from_points(&points) else {
        return Err(RemoveError::NoFilling(v.0));
    };
    if !report.duplicates.is_empty() {
        return Err(RemoveError::NoFilling(v.0));
    }
    // Each link face's tetrahedron in the small mesh on the hole's side;
    // then every tetrahedron reachable from those without crossing a link
    // face. Reaching a hull tetrahedron means the link faces do not close
    // the hole in the small mesh.
    let mut by_face: std::collections::HashMap<[u32; 3], TetFace> =
        std::collections::HashMap::with_capacity(small.num_tet_slots() * 2);
    for t in small.live_tets() {
        for i in 0..4 {
            let f = small.face_verts(t, i).map(|w| w.0);
            if f.contains(&u32::MAX) {
                continue;
            }
            // Only the side facing vertex i: face i with t on its positive side.
            by_face.insert(oriented(f), TetFace::new(t, i));
        }
    }
    let mut inside: Vec<TetId> = Vec::new();
    let mut seen = vec![false; small.num_tet_slots()];
    let mut link_of = vec![usize::MAX; small.num_tet_slots() * 4];
    for (k, lf) in link.iter().enumerate() {
        let f = lf.verts.map(local);
        // The small tetrahedron with this face and the hole on the same
        // (positive) side: its face in the same orientation.
        let Some(&tf) = by_face.get(&oriented(f)) else {
            return Err(RemoveError::NoFilling(v.0));
        };
        if small.is_hull(tf.tet()) {
            return Err(RemoveError::NoFilling(v.0));
        }
        link_of[tf.tet().idx() * 4 + tf.local()] = k;
        if !seen[tf.tet().idx()] {
            seen[tf.tet().idx()] = true;
            inside.push(tf.tet());
        }
    }
    let mut head = 0;
    while head < inside.len() {
        let t = inside[head];
        head += 1;
        for i in 0..4 {
            if link_of[t.idx() * 4 + i] != usize::MAX {
                continue;
            }
            let n = small.adj(t, i).tet();
            if small.is_hull(n) {
                return Err(RemoveError::NoFilling(v.0));
            }
            if !seen[n.idx()] {
                seen[n.idx()] = true;
                inside.push(n);
            }
        }
    }
    // The filling's boundary is the link: every other face of it led to a
    // tetrahedron added to it.
    debug_assert_eq!(
        inside
            .iter()
            .map(|&t| (0..4).filter(|&i| link_of[t.idx() * 4 + i] != usize::MAX).count())
            .sum::<usize>(),
        link.len()
    );
    // Every new tetrahedron positive in the mesh's exact orientation (it is
    // in the small kernel's, on the same coordinates).
    let global = |w: VertId| ids[w.idx()];
    for &t in &inside {
        let q = small.tet(t).map(global);
        debug_assert_eq!(
            orient3d(mesh.p(q[0]), mesh.p(q[1]), mesh.p(q[2]), mesh.p(q[3])),
            Sign::Positive
        );
    }
    // Splice: free the star, allocate the filling, link it.
    for &t in &star {
        mesh.free_tet(t);
    }
    let mut slot = vec![TetId::NONE; small.num_tet_slots()];
    for &t in &inside {
        let q = small.tet(t).map(global);
        let nt = mesh.alloc_tet(q);
        mesh.set_region(nt, region);
        slot[t.idx()] = nt;
    }
    for &t in &inside {
        let nt = slot[t.idx()];
        let mut bits = 0u8;
        for i in 0..4 {
            let k = link_of[t.idx() * 4 + i];
            if k != usize::MAX {
                let lf = link[k];
                mesh.link(TetFace::new(nt, i), lf.outside);
                if lf.constrained {
                    bits |= 1 << i;
                }
            } else {
                let n = small.adj(t, i);
                mesh.set_adj_one(nt, i, TetFace::new(slot[n.tet().idx()], n.local()));
            }
        }
        mesh.set_constraint_bits(nt, bits);
        for w in mesh.tet(nt) {
            mesh.set_vert_tet(w, nt);
        }
    }
    mesh.clear_vert_tet(v);
    Ok(inside.iter().map(|t| slot[t.idx()]).collect())
}

/// A face as a key that keeps its orientation: the rotation of `f` that
/// starts with its smallest vertex (a rotation keeps the orientation, a
/// swap would not).
fn oriented(f: [u32; 3]) -> [u32; 3] {
    let m = (0..3).min_by_key(|&k| f[k]).expect("three vertices");
    [f[m], f[(m + 1) % 3], f[(m + 2) % 3]]
}
