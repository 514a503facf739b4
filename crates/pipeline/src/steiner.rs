//! Flat tetrahedra that the flips and the smoothing leave, split by a new
//! interior vertex.
//!
//! A tetrahedron whose four vertices are on the surface and nearly coplanar
//! cannot be fixed by moving interior vertices (it has none), and flips
//! cannot remove it when every flip around it is blocked by the surface.
//! The new-user trial's 10 x 1 x 0.05 slab at `--size 0.05` (one element
//! through the thickness) ended with one of volume 6.6e-20: two vertices
//! on the top face and two on the bottom one, in a vertical plane. A vertex
//! at its centroid, in the middle of the thickness, sees the faces around
//! it (the conflict region is filled only when its star is valid:
//! [`Delaunay::from_valid_mesh`]), and the smoothing then moves it.
//!
//! Each try is kept only when the new vertex's star is better than the
//! tetrahedron it replaces; otherwise the mesh is restored.

use cvdt_delaunay3d::{Delaunay, Inserted};
use cvdt_quality::quality;
use cvdt_tetmesh::{TetId, TetMesh, VertId, VertKind, EXTERIOR};
use glam::DVec3;

/// The tetrahedra of a region with `Q` below this are tried.
pub const FLAT_Q: f64 = 0.1;

/// And those of four surface vertices with a dihedral angle below this
/// (degrees). The new-user trial's L-bracket at `--size 0.1` kept one of
/// 7.9° (Q 0.125) across a convex edge: split, 17.8° and Q_min 0.370.
pub const SLIVER_DEG: f64 = 10.0;

/// At most this many tries (each costs a copy of the mesh).
const MAX_TRIES: usize = 200;

fn points(mesh: &TetMesh, t: TetId) -> [DVec3; 4] {
    mesh.tet(t).map(|v| mesh.point(v))
}

/// Split the domain tetrahedra with `Q` under [`FLAT_Q`] or four surface
/// vertices and an angle under [`SLIVER_DEG`], worst first, by a
/// vertex at their centroid, where the new vertex's star is valid and its
/// worst `Q` is above the tetrahedron's. Returns the vertices added.
pub fn split_flat(mesh: &mut TetMesh) -> usize {
    let mut bad: Vec<(f64, TetId)> = mesh
        .finite_tets()
        .filter(|&t| mesh.region(t) != EXTERIOR)
        .map(|t| (quality(&points(mesh, t)), t))
        .filter(|&(q, t)| q < FLAT_Q || surface_sliver(mesh, t))
        .collect();
    if bad.is_empty() {
        return 0;
    }
    bad.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1 .0.cmp(&b.1 .0)));
    // The tetrahedra by their vertices: the ids change as points go in.
    let wanted: Vec<[VertId; 4]> = bad.iter().take(MAX_TRIES).map(|&(_, t)| mesh.tet(t)).collect();
    let mut d = Delaunay::from_valid_mesh(std::mem::take(mesh));
    let mut added = 0;
    for verts in wanted {
        let Some(t) = find_tet(d.mesh(), verts) else {
            continue;
        };
        let p = points(d.mesh(), t);
        let q = quality(&p);
        let c = (p[0] + p[1] + p[2] + p[3]) / 4.0;
        let before = d.mesh().clone();
        let kept = match d.insert(c, VertKind::Interior, t) {
            Ok(Inserted::New(v)) => star_quality(d.mesh(), v) > q,
            _ => false,
        };
        if kept {
            added += 1;
        } else {
            d = Delaunay::from_valid_mesh(before);
        }
    }
    *mesh = d.into_mesh();
    added
}

/// The live tetrahedron with these vertices (in any order), if any.
fn find_tet(mesh: &TetMesh, verts: [VertId; 4]) -> Option<TetId> {
    let mut key = verts;
    key.sort_unstable();
    mesh.live_tets().find(|&t| {
        let mut k = mesh.tet(t);
        k.sort_unstable();
        k == key
    })
}

/// The worst `Q` of the tetrahedra around `v`.
fn star_quality(mesh: &TetMesh, v: VertId) -> f64 {
    mesh.live_tets()
        .filter(|&t| mesh.tet(t).contains(&v))
        .map(|t| quality(&points(mesh, t)))
        .fold(f64::INFINITY, f64::min)
}

/// All four vertices on the surface and a dihedral angle under
/// [`SLIVER_DEG`]: no interior vertex moves it (what `cvdt mesh` warns
/// about).
fn surface_sliver(mesh: &TetMesh, t: TetId) -> bool {
    let v = mesh.tet(t);
    if v.iter()
        .any(|&w| w.is_infinite() || mesh.vert_kind(w) == VertKind::Interior)
    {
        return false;
    }
    cvdt_quality::dihedral_range(&points(mesh, t)).0.to_degrees() < SLIVER_DEG
}
