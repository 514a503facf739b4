//! Export of a stage's mesh as plain arrays for `cvdt-io`: the domain's
//! tetrahedra (region id as reference), the boundary faces (surface id as
//! reference), only the vertices they use, renumbered in first-use order.

use cvdt_io::VolumeMesh;
use cvdt_tetmesh::{TetMesh, VertId, VertKind};
use std::collections::HashMap;

/// Surface id of each boundary face of `mesh` (faces between different
/// regions or between the domain and the exterior), looked up in
/// `face_refs` (sorted vertex triples); unknown faces get 0.
pub fn boundary_face_refs(mesh: &TetMesh, face_refs: &HashMap<[VertId; 3], i32>) -> Vec<([VertId; 3], i32)> {
    mesh.boundary_faces()
        .into_iter()
        .map(|f| {
            // Seen from the domain side: counter-clockwise from inside, so
            // reverse for an outward normal.
            let [a, b, c] = mesh.face(f);
            let mut k = [a, b, c];
            k.sort_unstable();
            ([a, c, b], face_refs.get(&k).copied().unwrap_or(0))
        })
        .collect()
}

/// The domain of `mesh` as a [`VolumeMesh`]. Point references: 0 for
/// interior vertices, 1 for boundary ones.
pub fn to_volume_mesh(mesh: &TetMesh, face_refs: &HashMap<[VertId; 3], i32>) -> VolumeMesh {
    let mut map: HashMap<VertId, u32> = HashMap::new();
    let mut out = VolumeMesh::default();
    let mut id = |v: VertId, out: &mut VolumeMesh| -> u32 {
        *map.entry(v).or_insert_with(|| {
            out.points.push(mesh.point(v));
            out.point_refs
                .push(i32::from(mesh.vert_kind(v) != VertKind::Interior));
            (out.points.len() - 1) as u32
        })
    };
    for t in mesh.domain_tets() {
        let v = mesh.tet(t);
        let ids = v.map(|w| id(w, &mut out));
        out.tets.push(ids);
        out.tet_refs.push(mesh.region(t) as i32);
    }
    for (f, r) in boundary_face_refs(mesh, face_refs) {
        let ids = f.map(|w| id(w, &mut out));
        out.triangles.push(ids);
        out.tri_refs.push(r);
    }
    out
}
