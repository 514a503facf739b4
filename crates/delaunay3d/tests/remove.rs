//! Vertex removal ([`cvdt_delaunay3d::remove_vertex`], `Delaunay::remove`
//! and `Delaunay::reinsert`) against an independent computation: the
//! kernel's tetrahedralization, from scratch, of the points that remain
//! (unique under the symbolic perturbation, which both keep by vertex id),
//! on random points and on a lattice (massively cospherical, so the
//! perturbation decides).

use cvdt_delaunay3d::{remove_vertex, Delaunay, Inserted, RemoveError};
use cvdt_test_support::{random_points, SplitMix64};
use cvdt_tetmesh::{CheckOptions, TetId, TetMesh, VertId};
use glam::DVec3;

/// Finite tetrahedra as sorted coordinate quadruples (vertex ids differ
/// between a mesh with removed vertices and one built without them).
fn tets_by_coordinates(mesh: &TetMesh) -> Vec<[[u64; 3]; 4]> {
    let mut v: Vec<[[u64; 3]; 4]> = mesh
        .finite_tets()
        .map(|t| {
            let mut q = mesh.tet(t).map(|w| mesh.point(w).to_array().map(f64::to_bits));
            q.sort_unstable();
            q
        })
        .collect();
    v.sort_unstable();
    v
}

/// The points of the vertices still in a tetrahedron, in id order (so the
/// perturbation order is the mesh's).
fn remaining(mesh: &TetMesh) -> Vec<DVec3> {
    (0..mesh.num_points())
        .map(|v| VertId(v as u32))
        .filter(|&v| mesh.vert_tet(v) != TetId::NONE)
        .map(|v| mesh.point(v))
        .collect()
}

/// Remove every `step`-th vertex that is not on the hull; after each batch
/// the mesh must be the Delaunay tetrahedralization of what remains.
fn remove_and_compare(points: &[DVec3], step: usize, at_least: usize) {
    let (mut mesh, _) = Delaunay::from_points(points).unwrap();
    let mut removed = 0;
    for v in (0..mesh.num_points()).step_by(step) {
        match remove_vertex(&mut mesh, VertId(v as u32)) {
            Ok(new) => {
                removed += 1;
                assert!(new.iter().all(|&t| mesh.is_live(t)));
            }
            Err(RemoveError::OnHull(_)) => {}
            Err(e) => panic!("vertex {v}: {e}"),
        }
        if removed % 10 == 1 {
            mesh.check(CheckOptions::delaunay())
                .expect("Delaunay after a removal");
        }
    }
    assert!(removed >= at_least, "only {removed} removed");
    mesh.check(CheckOptions::delaunay())
        .expect("Delaunay after the removals");
    let (fresh, _) = Delaunay::from_points(&remaining(&mesh)).unwrap();
    assert_eq!(tets_by_coordinates(&mesh), tets_by_coordinates(&fresh));
}

#[test]
fn removing_random_vertices_gives_the_delaunay_tetrahedralization_of_the_rest() {
    for seed in 1..=3 {
        remove_and_compare(&random_points(600, seed, DVec3::ZERO, DVec3::ONE), 3, 150);
    }
}

#[test]
fn removing_lattice_vertices_follows_the_symbolic_perturbation() {
    let n = 7;
    let mut pts = Vec::new();
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                pts.push(DVec3::new(i as f64, j as f64, k as f64));
            }
        }
    }
    // 5³ interior vertices, every other one removed.
    remove_and_compare(&pts, 2, 60);
}

#[test]
fn hull_and_missing_vertices_are_refused_and_the_mesh_is_unchanged() {
    let pts = random_points(200, 9, DVec3::ZERO, DVec3::ONE);
    let (mut mesh, _) = Delaunay::from_points(&pts).unwrap();
    let hull_vertex = mesh
        .live_tets()
        .filter(|&t| mesh.is_hull(t))
        .flat_map(|t| mesh.tet(t))
        .find(|w| !w.is_infinite())
        .unwrap();
    let before = tets_by_coordinates(&mesh);
    assert_eq!(
        remove_vertex(&mut mesh, hull_vertex),
        Err(RemoveError::OnHull(hull_vertex.0))
    );
    assert_eq!(tets_by_coordinates(&mesh), before);
    let inner = (0..pts.len() as u32)
        .map(VertId)
        .find(|&v| remove_vertex(&mut mesh, v).is_ok())
        .unwrap();
    assert_eq!(
        remove_vertex(&mut mesh, inner),
        Err(RemoveError::NotInMesh(inner.0))
    );
}

/// Constrained faces around a removed vertex's link stay constrained, and
/// a vertex on a constrained face is refused.
#[test]
fn constrained_link_faces_are_kept_and_vertices_on_them_refused() {
    let pts = random_points(400, 4, DVec3::ZERO, DVec3::ONE);
    let (mut mesh, _) = Delaunay::from_points(&pts).unwrap();
    let mut rng = SplitMix64::new(3);
    // Mark some faces between finite tetrahedra (the mesh stays Delaunay,
    // so constrained Delaunay).
    let mut marked = 0;
    while marked < 60 {
        let t = TetId((rng.next_u64() % mesh.num_tet_slots() as u64) as u32);
        let i = (rng.next_u64() % 4) as usize;
        if !mesh.is_live(t)
            || mesh.is_hull(t)
            || mesh.is_hull(mesh.adj(t, i).tet())
            || mesh.is_constrained(t, i)
        {
            continue;
        }
        mesh.set_constrained(t, i, true);
        marked += 1;
    }
    let faces = |m: &TetMesh| {
        let mut f: Vec<[VertId; 3]> = m
            .live_tets()
            .flat_map(|t| {
                (0..4)
                    .filter(move |&i| m.is_constrained(t, i))
                    .map(move |i| (t, i))
            })
            .map(|(t, i)| {
                let mut k = m.face_verts(t, i);
                k.sort_unstable();
                k
            })
            .collect();
        f.sort_unstable();
        f.dedup();
        f
    };
    let before = faces(&mesh);
    let (mut removed, mut refused) = (0, 0);
    for v in 0..pts.len() as u32 {
        let on_face = before.iter().any(|f| f.contains(&VertId(v)));
        match remove_vertex(&mut mesh, VertId(v)) {
            Ok(_) => {
                assert!(!on_face, "vertex {v} on a constrained face was removed");
                removed += 1;
            }
            Err(RemoveError::Constrained(_)) => {
                assert!(on_face);
                refused += 1;
            }
            Err(RemoveError::OnHull(_)) => {}
            Err(e) => panic!("vertex {v}: {e}"),
        }
    }
    assert!(
        removed > 100 && refused > 50,
        "{removed} removed, {refused} refused"
    );
    assert_eq!(faces(&mesh), before);
    mesh.check(CheckOptions::delaunay())
        .expect("Delaunay after the removals");
}

/// Moving vertices by removal and reinsertion (same ids) gives the
/// Delaunay tetrahedralization of the moved points.
#[test]
fn remove_move_and_reinsert_keeps_the_ids() {
    let pts = random_points(500, 21, DVec3::ZERO, DVec3::ONE);
    let (mesh, _) = Delaunay::from_points(&pts).unwrap();
    let mut d = Delaunay::from_mesh(mesh);
    let mut rng = SplitMix64::new(8);
    let mut moved = 0;
    for v in (0..pts.len() as u32).step_by(4).map(VertId) {
        if d.remove(v).is_err() {
            continue;
        }
        let p = d.mesh().point(v)
            + DVec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)) * 0.05;
        d.mesh_mut()
            .set_point(v, p.clamp(DVec3::splat(0.01), DVec3::splat(0.99)));
        assert_eq!(d.reinsert(v, TetId::NONE), Ok(Inserted::New(v)));
        moved += 1;
    }
    assert!(moved > 80);
    let mesh = d.into_mesh();
    mesh.check(CheckOptions::delaunay()).unwrap();
    let (fresh, _) = Delaunay::from_points(mesh.points()).unwrap();
    assert_eq!(tets_by_coordinates(&mesh), tets_by_coordinates(&fresh));
}
