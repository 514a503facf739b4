//! Folds of refined tilted patches, after region classification.
//!
//! [`crate::refine_surface`] puts new vertices on tilted planes (and on the
//! triangles of curved parts) that are off the plane by rounding. The
//! Delaunay tetrahedralization of the surface points can then hold flat
//! tetrahedra `abcd` (volume about 1e-17 of `H^3`) whose faces `abc` and
//! `bcd` are surface faces of one patch and whose other two faces `abd`,
//! `acd` are the other triangulation of the same quad.
//!
//! Such a tetrahedron is recognised combinatorially, not by a tolerance:
//! both of its constrained faces tile triangles of one flat patch of the
//! input ([`crate::refine_surface`]), so all four vertices lie on that
//! plane, and the tetrahedron is flat however its rounding went.
//!
//! Where `d` is outside the circle of `abc` (the patch's 2D triangulation
//! is Delaunay across `bc`), the circumsphere of such a tetrahedron is huge
//! and on the side of the surface the tetrahedron lies on, so the interior
//! points inserted there later replace it. Four cocircular new vertices
//! (the rows of an evenly split triangle make isosceles trapezoids) would
//! leave the side to rounding; [`crate::refine_surface`] shifts new
//! vertices on tilted patches by `1e-6` of their spacing so that none are.
//! What is left is moved out by [`open_folds`] where the exterior is across
//! the tetrahedron's surface faces (a tetrahedron whose sphere bulges
//! outwards from the domain stays otherwise: an element of quality about
//! 1e-16 that no flip removes, its edge `bc` having no other tetrahedron in
//! the domain). Its other two faces become the surface there. The
//! tetrahedra are unchanged, so a Delaunay mesh stays Delaunay; the domain
//! changes by the volume of the flat tetrahedron, and the patch's surface
//! by a change of diagonal in one plane. A fold between two regions would
//! stay a flat element of the other region: it is left, and
//! [`count_folds`] counts what remains once the interior points are in
//! (the pipeline's `surface_folds_left`; 0 on 14 boxes holding a rotated
//! box or an icosahedron, at two sizes each).

use crate::recover::Recovered;
use cvdt_tetmesh::{TetId, TetMesh, VertId, EXTERIOR};
use std::collections::HashMap;

/// The surface triangle of every constrained face in `rec.subfaces`, by its
/// sorted vertices.
fn face_triangles(rec: &Recovered) -> HashMap<[VertId; 3], u32> {
    let mut face_tri = HashMap::new();
    for (t, faces) in rec.subfaces.iter().enumerate() {
        for f in faces {
            face_tri.insert(sorted(*f), t as u32);
        }
    }
    face_tri
}

/// The flat patch of every constrained face of `rec` (`tri_patch[t]`: the
/// patch of surface triangle `t`), by its sorted vertices: what
/// [`count_folds`] needs once the interior points are in.
pub fn face_patches(rec: &Recovered, tri_patch: &[u32]) -> HashMap<[VertId; 3], u32> {
    face_triangles(rec)
        .into_iter()
        .filter_map(|(f, t)| tri_patch.get(t as usize).map(|&p| (f, p)))
        .collect()
}

/// The tetrahedra of a region of `mesh` with exactly two constrained
/// faces, both of one flat patch (`face_patch`, from [`face_patches`]):
/// flat tetrahedra left in the domain.
pub fn count_folds(mesh: &TetMesh, face_patch: &HashMap<[VertId; 3], u32>) -> usize {
    mesh.domain_tets()
        .filter(|&t| {
            let faces: Vec<usize> = (0..4).filter(|&i| mesh.is_constrained(t, i)).collect();
            let patch = |k: usize| face_patch.get(&sorted(mesh.face_verts(t, k)));
            matches!(faces[..], [i, j] if patch(i).is_some() && patch(i) == patch(j))
        })
        .count()
}

/// Move every tetrahedron of the domain that lies between two constrained
/// faces of one planar patch, with the exterior across both, to the
/// exterior, and make its two other faces the constrained ones
/// (`rec.subfaces` follows). `tri_patch[t]`: the flat patch of surface
/// triangle `t` ([`crate::RefinedSurface::tri_patch`]). Repeated until
/// none is left (a flat tetrahedron may sit on another). Returns the
/// number of tetrahedra moved.
pub fn open_folds(rec: &mut Recovered, tri_patch: &[u32]) -> usize {
    let mut face_tri = face_triangles(rec);
    let mut moved = 0;
    loop {
        let mut changed = false;
        let n = rec.delaunay.mesh().num_tet_slots() as u32;
        for t in (0..n).map(TetId) {
            if let Some((tri, faces)) = fold(rec, &face_tri, tri_patch, t) {
                open(rec, &mut face_tri, t, tri, faces);
                moved += 1;
                changed = true;
            }
        }
        if !changed {
            return moved;
        }
    }
}

/// The surface triangle and the two local faces of `t` when `t` is a fold
/// to open: a live tetrahedron of the domain with exactly two constrained
/// faces, both tiling triangles of one patch, the exterior across both
/// (between two regions the fold would stay a flat element of the other
/// one: it is left to the interior points, module docs).
fn fold(
    rec: &Recovered,
    face_tri: &HashMap<[VertId; 3], u32>,
    tri_patch: &[u32],
    t: TetId,
) -> Option<(u32, [usize; 2])> {
    let mesh = rec.delaunay.mesh();
    if !mesh.is_live(t) || mesh.is_hull(t) || mesh.region(t) == EXTERIOR {
        return None;
    }
    let faces: Vec<usize> = (0..4).filter(|&i| mesh.is_constrained(t, i)).collect();
    let [i, j] = faces[..] else {
        return None;
    };
    if [i, j]
        .iter()
        .any(|&k| mesh.region(mesh.adj(t, k).tet()) != EXTERIOR)
    {
        return None;
    }
    let mut patch = None;
    for k in [i, j] {
        let tri = *face_tri.get(&sorted(mesh.face_verts(t, k)))?;
        let p = *tri_patch.get(tri as usize)?;
        if patch.is_some_and(|(_, q)| q != p) {
            return None;
        }
        patch = Some((tri, p));
    }
    patch.map(|(tri, _)| (tri, [i, j]))
}

/// Move fold `t` (constrained faces `faces`, tiling triangles of the patch
/// of surface triangle `tri`) to the exterior.
fn open(
    rec: &mut Recovered,
    face_tri: &mut HashMap<[VertId; 3], u32>,
    t: TetId,
    tri: u32,
    faces: [usize; 2],
) {
    let mesh = rec.delaunay.mesh_mut();
    // The patch's orientation, from one of the old faces (stored oriented
    // like its triangle): the new faces are nearly coplanar with it, so the
    // sign of the dot product of normals is far from rounding.
    let old: Vec<[VertId; 3]> = faces
        .iter()
        .map(|&k| {
            let key = sorted(mesh.face_verts(t, k));
            let tri = face_tri[&key];
            *rec.subfaces[tri as usize]
                .iter()
                .find(|f| sorted(**f) == key)
                .expect("a constrained face is a subface")
        })
        .collect();
    let normal = |mesh: &cvdt_tetmesh::TetMesh, f: [VertId; 3]| {
        let [a, b, c] = f.map(|v| mesh.point(v));
        (b - a).cross(c - a)
    };
    let n = normal(mesh, old[0]);
    mesh.set_region(t, EXTERIOR);
    for k in 0..4 {
        let on = !faces.contains(&k);
        mesh.set_constrained(t, k, on);
        let across = mesh.adj(t, k);
        mesh.set_constrained(across.tet(), across.local(), on);
    }
    for f in &old {
        let key = sorted(*f);
        let owner = face_tri.remove(&key).expect("a constrained face is a subface");
        rec.subfaces[owner as usize].retain(|g| sorted(*g) != key);
    }
    for k in (0..4).filter(|k| !faces.contains(k)) {
        let [a, b, c] = mesh.face_verts(t, k);
        let f = if normal(mesh, [a, b, c]).dot(n) >= 0.0 {
            [a, b, c]
        } else {
            [a, c, b]
        };
        face_tri.insert(sorted(f), tri);
        rec.subfaces[tri as usize].push(f);
    }
}

fn sorted(mut f: [VertId; 3]) -> [VertId; 3] {
    f.sort_unstable();
    f
}
