//! Boundary treatment of candidate mass centres (Du–Wang 2003 §4.3).
//!
//! A candidate outside its vertex's region is deleted. A candidate closer
//! to the region's boundary than `boundary_distance · H(candidate)` is
//! projected onto the nearest boundary face (the closest point on the
//! triangles of the mesh boundary, found by a local breadth-first search
//! over the tetrahedra within that distance); `B`, the vertex of that face
//! nearest to the projection, decides. If `B` is
//! [`VertKind::Fixed`] (every surface vertex in the fixed-boundary mode) the
//! candidate is deleted. Otherwise the paper moves `B` to the projection of
//! the midpoint of `B` and the projection; that needs the boundary
//! tetrahedralization to be re-recovered, which this crate does not own, so
//! the decision [`NearBoundary::MoveBoundary`] is returned to the driver,
//! which currently deletes the candidate and counts it separately (the
//! extension point for the projection/merge mode).

use cvdt_sizing::closest_point_on_triangle;
use cvdt_tetmesh::{TetId, TetMesh, VertId, VertKind};
use glam::DVec3;

/// Largest number of tetrahedra the near-boundary search visits.
const MAX_SEARCH: usize = 512;

/// What to do with a candidate near the boundary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NearBoundary {
    /// Far enough from the boundary: insert it.
    Keep,
    /// Delete the candidate: the nearest boundary vertex is fixed.
    Drop,
    /// Delete the candidate and move the (movable) boundary vertex `vertex`
    /// towards `projection` (§4.3 projection and merging; not applied yet).
    MoveBoundary {
        /// The boundary vertex `B`.
        vertex: VertId,
        /// The projection `P_N` of the candidate on the boundary.
        projection: DVec3,
    },
}

/// The nearest boundary face point within `radius` of `c` (located in
/// `start`), and the face vertex nearest to it. Boundary faces are those of
/// [`TetMesh::is_boundary_face`].
pub(crate) fn nearest_boundary(
    mesh: &TetMesh,
    c: DVec3,
    start: TetId,
    radius: f64,
    visited: &mut Vec<TetId>,
) -> Option<(f64, DVec3, VertId)> {
    visited.clear();
    visited.push(start);
    let mut best: Option<(f64, DVec3, VertId)> = None;
    let mut k = 0;
    while k < visited.len() && visited.len() < MAX_SEARCH {
        let t = visited[k];
        k += 1;
        if mesh.is_hull(t) {
            continue;
        }
        for i in 0..4 {
            let f = mesh.face_verts(t, i);
            let tri = f.map(|v| mesh.point(v));
            let (q, _) = closest_point_on_triangle(c, tri);
            let d = (q - c).length();
            if d >= radius {
                continue;
            }
            if mesh.is_boundary_face(t, i) {
                if !matches!(best, Some((bd, _, _)) if bd <= d) {
                    let b = *f
                        .iter()
                        .min_by(|a, b| {
                            let da = (mesh.point(**a) - q).length_squared();
                            let db = (mesh.point(**b) - q).length_squared();
                            da.total_cmp(&db).then(a.cmp(b))
                        })
                        .unwrap_or(&f[0]);
                    best = Some((d, q, b));
                }
            } else {
                let n = mesh.adj(t, i).tet();
                if !visited.contains(&n) {
                    visited.push(n);
                }
            }
        }
    }
    best
}

/// The §4.3 decision for a candidate inside its region.
pub(crate) fn decide(
    mesh: &TetMesh,
    c: DVec3,
    start: TetId,
    radius: f64,
    visited: &mut Vec<TetId>,
) -> NearBoundary {
    if radius <= 0.0 {
        return NearBoundary::Keep;
    }
    match nearest_boundary(mesh, c, start, radius, visited) {
        None => NearBoundary::Keep,
        Some((_, q, b)) => match mesh.vert_kind(b) {
            VertKind::Fixed | VertKind::Interior => NearBoundary::Drop,
            VertKind::FeatureEdge | VertKind::Surface(_) => NearBoundary::MoveBoundary {
                vertex: b,
                projection: q,
            },
        },
    }
}
