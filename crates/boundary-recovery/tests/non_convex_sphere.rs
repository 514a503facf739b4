//! Regions where no constrained Delaunay insertion is possible: a sphere
//! mesh whose vertices lie on one sphere but whose triangulation is not its
//! convex hull (a few reflex edges). Every point inside conflicts with
//! every tetrahedron of the region (their spheres are the sphere), so the
//! cavity is the whole region and its star is not locally Delaunay at the
//! reflex edges: strict insertion refuses every point. With
//! `Delaunay::set_accept_non_delaunay` the points go in, the mesh stays a
//! valid triangulation (exact checker: orientation, adjacency, closure), the
//! surface stays constrained and the volume is unchanged.

use cvdt_boundary_recovery::surface::validate_surface;
use cvdt_boundary_recovery::{classify_regions, recover, RecoveryOptions};
use cvdt_delaunay3d::{Delaunay, Inserted};
use cvdt_tetmesh::{CheckOptions, TetId, TetMesh, VertKind};
use glam::DVec3;
use std::collections::HashMap;

fn domain_volume(mesh: &TetMesh) -> f64 {
    mesh.domain_tets().map(|t| mesh.volume(t)).sum()
}

/// Constrained tetrahedron faces (each surface triangle twice).
fn constrained(m: &TetMesh) -> usize {
    m.live_tets()
        .map(|t| (0..4).filter(|&i| m.is_constrained(t, i)).count())
        .sum()
}

/// The nine inclusion spheres of the paper's Example 3 fixture (Gmsh
/// meshes, vertices on the spheres to rounding), each recovered alone:
/// strict insertion of its centre is refused for some of them, and with
/// accepted non-Delaunay stars every centre goes in, the mesh valid, the
/// surface kept and the volume unchanged.
#[test]
fn paper3_inclusions_that_refuse_every_point() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/paper3_inclusions.mesh");
    let s = cvdt_io::read_surface(&path).unwrap();
    let mut ids: Vec<i32> = s.tri_refs.clone();
    ids.sort_unstable();
    ids.dedup();
    let mut refused = 0;
    let mut spheres = 0;
    for id in ids {
        let tris: Vec<[u32; 3]> = (0..s.triangles.len())
            .filter(|&t| s.tri_refs[t] == id)
            .map(|t| s.triangles[t])
            .collect();
        // Compact the vertices of this surface.
        let mut map = HashMap::new();
        let mut pts = Vec::new();
        let tris: Vec<[u32; 3]> = tris
            .iter()
            .map(|t| {
                t.map(|v| {
                    *map.entry(v).or_insert_with(|| {
                        pts.push(s.points[v as usize]);
                        pts.len() as u32 - 1
                    })
                })
            })
            .collect();
        let lo = pts.iter().fold(DVec3::INFINITY, |a, &p| a.min(p));
        let hi = pts.iter().fold(DVec3::NEG_INFINITY, |a, &p| a.max(p));
        if (hi - lo).max_element() > 0.5 {
            continue; // the unit cell's faces, not a sphere
        }
        spheres += 1;
        let centre = 0.5 * (lo + hi);
        let refs = vec![1; tris.len()];
        let surface = validate_surface(&pts, &tris, &refs, &Default::default()).unwrap();
        let mut rec = recover(&surface, &RecoveryOptions::default()).unwrap();
        classify_regions(&mut rec, &surface);
        let boundary = rec.delaunay.mesh().clone();
        let volume = domain_volume(&boundary);
        let mut strict = Delaunay::from_mesh(boundary.clone());
        if strict.insert(centre, VertKind::Interior, TetId::NONE).is_err() {
            refused += 1;
        }
        let mut d = Delaunay::from_mesh(boundary.clone());
        d.set_accept_non_delaunay(true);
        assert!(matches!(
            d.insert(centre, VertKind::Interior, TetId::NONE),
            Ok(Inserted::New(_))
        ));
        // More points after it (every later cavity is checked for a valid
        // star once a non-Delaunay one was accepted).
        let r = 0.5 * (hi - lo).max_element();
        for k in 0..30 {
            let t = k as f64 * 0.77;
            let u = DVec3::new(t.sin(), (1.3 * t).cos(), (0.7 * t).sin());
            let _ = d.insert(centre + u * (0.5 * r), VertKind::Interior, TetId::NONE);
        }
        let mesh = d.into_mesh();
        mesh.check(CheckOptions::closed()).unwrap();
        assert!((domain_volume(&mesh) - volume).abs() < 1e-12 * volume);
        assert_eq!(constrained(&mesh), constrained(&boundary));
    }
    assert_eq!(spheres, 9);
    assert!(refused > 0, "strict insertion never refused");
    eprintln!("{refused} of 9 spheres refuse their centre in strict mode");
}
