//! Region classification (Du–Wang 2003 §2.1, after boundary recovery):
//! flood fill of the tetrahedra across unconstrained faces; each connected
//! component takes the region on its side of any input triangle bounding
//! it (behind or in front of the triangle's normal, as classified by the
//! surface validation), so the exterior and cavities get
//! [`cvdt_tetmesh::EXTERIOR`] and the matrix and every inclusion their own id.

use crate::recover::Recovered;
use crate::surface::Surface;
use cvdt_tetmesh::{TetFace, TetId, VertId, EXTERIOR};
use std::collections::HashMap;

/// Volumes and tetrahedron counts per region after classification.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RegionReport {
    /// `(region id, tetrahedra, volume)`, sorted by id.
    pub regions: Vec<(u32, usize, f64)>,
}

/// Assign a region id to every tetrahedron of the recovered mesh.
pub fn classify_regions(rec: &mut Recovered, surface: &Surface) -> RegionReport {
    // Which input triangle each constrained face belongs to, and its
    // orientation (the subface is stored oriented like the triangle).
    let mut face_tri: HashMap<[VertId; 3], (u32, [VertId; 3])> = HashMap::new();
    for (t, faces) in rec.subfaces.iter().enumerate() {
        for f in faces {
            let mut k = *f;
            k.sort_unstable();
            face_tri.insert(k, (t as u32, *f));
        }
    }
    let mesh = rec.delaunay.mesh_mut();
    let n = mesh.num_tet_slots();
    let mut comp = vec![u32::MAX; n];
    let mut comps: Vec<u32> = Vec::new(); // region per component
    let mut stack = Vec::new();
    for seed in 0..n as u32 {
        let seed = TetId(seed);
        if !mesh.is_live(seed) || comp[seed.idx()] != u32::MAX {
            continue;
        }
        let c = comps.len() as u32;
        let mut region = None;
        comp[seed.idx()] = c;
        stack.push(seed);
        while let Some(t) = stack.pop() {
            if mesh.is_hull(t) {
                region = Some(EXTERIOR);
            }
            for i in 0..4 {
                let nb = mesh.adj(t, i);
                if mesh.is_constrained(t, i) {
                    if region.is_none() {
                        let mut k = mesh.face_verts(t, i);
                        k.sort_unstable();
                        if let Some(&(tri, f)) = face_tri.get(&k) {
                            // Is t in front of the oriented triangle? Decided
                            // combinatorially, not by the sign of a rounded
                            // volume: `t` is positively oriented and its face
                            // `i` is counter-clockwise seen from its fourth
                            // vertex, so that vertex is in front of `f`
                            // exactly when `f` lists the face in the same
                            // cyclic order. (A flat tetrahedron between two
                            // faces of a rotated box's rectangle, volume 1e-17,
                            // can have a rounded volume of the wrong sign; the
                            // whole domain was then classified as exterior.)
                            let fv = mesh.face_verts(t, i);
                            let same = (0..3).any(|r| [fv[r], fv[(r + 1) % 3], fv[(r + 2) % 3]] == f);
                            let [behind, front] = sides(surface, tri);
                            region = Some(if same { front } else { behind });
                        }
                    }
                    continue;
                }
                let nt = nb.tet();
                if nb != TetFace::NONE && comp[nt.idx()] == u32::MAX {
                    comp[nt.idx()] = c;
                    stack.push(nt);
                }
            }
        }
        comps.push(region.unwrap_or(EXTERIOR));
    }
    let mut report: HashMap<u32, (usize, f64)> = HashMap::new();
    for t in 0..n as u32 {
        let t = TetId(t);
        if !mesh.is_live(t) {
            continue;
        }
        let r = comps[comp[t.idx()] as usize];
        mesh.set_region(t, r);
        if r != EXTERIOR {
            let e = report.entry(r).or_default();
            e.0 += 1;
            e.1 += mesh.volume(t);
        }
    }
    let mut regions: Vec<(u32, usize, f64)> = report.into_iter().map(|(r, (c, v))| (r, c, v)).collect();
    regions.sort_by_key(|r| r.0);
    RegionReport { regions }
}

/// `[behind, in front]` of input triangle `tri`'s normal. A cavity shell's
/// normals point into the cavity, so the material is behind them.
fn sides(surface: &Surface, tri: u32) -> [u32; 2] {
    let shell = &surface.shells()[surface.tri_shell()[tri as usize] as usize];
    if shell.kind == crate::surface::ShellKind::Cavity {
        [shell.outside_region, shell.inside_region]
    } else {
        [shell.inside_region, shell.outside_region]
    }
}
