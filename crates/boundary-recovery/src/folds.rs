//! Folds of refined tilted patches, after region classification.
//!
//! [`crate::refine_surface`] puts new vertices on tilted planes (and on the
//! triangles of curved parts) that are off the plane by rounding. Where four
//! of them are nearly cocircular as well as nearly coplanar, the Delaunay
//! tetrahedralization can hold the flat tetrahedron `abcd` (volume about
//! 1e-17) whose two faces `abc` and `bcd` are surface faces and whose other
//! two faces `abd`, `acd` are the other triangulation of the same quad. On
//! the domain's side of the surface it is an element of quality about
//! 1e-16 that no flip removes (its edge `bc` has no other tetrahedron in the
//! domain).
//!
//! Such a tetrahedron is recognised combinatorially, not by a tolerance:
//! both of its constrained faces tile triangles of one flat patch of the
//! input ([`crate::refine_surface`]), so all four vertices lie on that
//! plane, and the tetrahedron is
//! flat however its rounding went. [`open_folds`] moves it to the exterior
//! across its two surface faces: its other two faces become the surface
//! there. The tetrahedra are unchanged, so a Delaunay mesh stays Delaunay;
//! the domain changes by the volume of the flat tetrahedron, and the
//! patch's surface by a change of diagonal in one plane.

use crate::recover::Recovered;
use cvdt_tetmesh::{TetId, VertId, EXTERIOR};
use std::collections::HashMap;

/// Move every tetrahedron of the domain that lies between two constrained
/// faces of one planar patch, with the exterior across both, to the
/// exterior, and make its two other faces the constrained ones
/// (`rec.subfaces` follows). `tri_patch[t]`: the flat patch of surface
/// triangle `t` ([`crate::RefinedSurface::tri_patch`]). Repeated until none is left (a flat tetrahedron may sit on
/// another). Returns the number of tetrahedra moved.
pub fn open_folds(rec: &mut Recovered, tri_patch: &[u32]) -> usize {
    // Which surface triangle each constrained face tiles, and its entry in
    // `subfaces`.
    let mut face_tri: HashMap<[VertId; 3], u32> = HashMap::new();
    for (t, faces) in rec.subfaces.iter().enumerate() {
        for f in faces {
            face_tri.insert(sorted(*f), t as u32);
        }
    }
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

/// The surface triangle and the two local faces of `t` when `t` is a fold:
/// a live tetrahedron of the domain with exactly two constrained faces, both
/// tiling triangles of one patch, the exterior across both.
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
    let mut patch = None;
    for k in [i, j] {
        if mesh.region(mesh.adj(t, k).tet()) != EXTERIOR {
            return None;
        }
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
