//! Export of a stage's mesh as plain arrays for `cvdt-io`: the domain's
//! tetrahedra (region id as reference), the boundary faces (surface id as
//! reference), only the vertices they use, renumbered in first-use order.

use cvdt_io::VolumeMesh;
use cvdt_tetmesh::{TetFace, TetMesh, VertId, VertKind, EXTERIOR};
use glam::DVec3;
use std::collections::HashMap;

/// Surface id of each boundary face of `mesh` (faces between different
/// regions or between the domain and the exterior), looked up in
/// `face_refs` (sorted vertex triples); unknown faces get 0.
///
/// Faces on the exterior point outwards. The faces between two regions
/// (an inclusion's shell) point out of the region they enclose, as in the
/// input surfaces, so an output read back as a surface gives the same
/// regions: they used to point out of the region with the smaller id (the
/// matrix, into the inclusion), which made every inclusion a cavity when
/// the mesh was meshed again.
pub fn boundary_face_refs(mesh: &TetMesh, face_refs: &HashMap<[VertId; 3], i32>) -> Vec<([VertId; 3], i32)> {
    let faces = mesh.boundary_faces();
    // Per pair of regions, the volume enclosed by their faces as oriented
    // out of the smaller id's side (reported from that side), about one of
    // their points: positive when that region is the enclosed one.
    let beyond = |f: TetFace| {
        let n = mesh.adj(f.tet(), f.local());
        if n == TetFace::NONE {
            EXTERIOR
        } else {
            mesh.region(n.tet())
        }
    };
    let mut enclosed: HashMap<(u32, u32), (DVec3, f64)> = HashMap::new();
    for &f in &faces {
        let rn = beyond(f);
        if rn == EXTERIOR {
            continue;
        }
        let [a, b, c] = mesh.face(f).map(|v| mesh.point(v));
        let e = enclosed.entry((mesh.region(f.tet()), rn)).or_insert((a, 0.0));
        let o = e.0;
        e.1 += (a - o).dot((c - o).cross(b - o));
    }
    faces
        .into_iter()
        .map(|f| {
            // Seen from the domain side: counter-clockwise from inside, so
            // reverse for an outward normal.
            let [a, b, c] = mesh.face(f);
            let mut k = [a, b, c];
            k.sort_unstable();
            let r = face_refs.get(&k).copied().unwrap_or(0);
            let rn = beyond(f);
            let inner_is_beyond = rn != EXTERIOR
                && enclosed
                    .get(&(mesh.region(f.tet()), rn))
                    .is_some_and(|&(_, v)| v < 0.0);
            if inner_is_beyond {
                ([a, b, c], r)
            } else {
                ([a, c, b], r)
            }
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
