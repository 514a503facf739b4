//! Each flip of Du–Wang 2003 §5 (Joe 1995; Freitag–Ollivier-Gooch 1997) on
//! hand-built configurations with integer coordinates: volume preserved
//! exactly, orientations positive, adjacency valid, constraint bits carried
//! over, worst Q improved when the plan says so.

mod common;

use common::*;
use cvdt_flips::{
    flip23, flip32, flip44, optimise, plan_edge_flip, plan_flip23, plan_flip32, FlipConfig, FlipError,
    FlipKind,
};
use cvdt_tetmesh::{CheckOptions, TetFace, TetId, TetMesh, VertId, EXTERIOR};
use glam::DVec3;

const A: VertId = VertId(3);
const B: VertId = VertId(4);

/// Triangle p, q, r in z = 0 and apices a above, b below at height `h`.
fn bipyramid(h: f64) -> TetMesh {
    domain_mesh(&[
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(12.0, 0.0, 0.0),
        DVec3::new(6.0, 10.0, 0.0),
        DVec3::new(6.0, 4.0, h),
        DVec3::new(5.0, 3.0, -h),
    ])
}

/// The face between the two finite tetrahedra of a two-tetrahedron mesh.
fn shared_face(mesh: &TetMesh) -> TetFace {
    for t in mesh.finite_tets() {
        for i in 0..4 {
            if !mesh.is_hull(mesh.adj(t, i).tet()) {
                return TetFace::new(t, i);
            }
        }
    }
    panic!("no interior face");
}

fn count(mesh: &TetMesh) -> usize {
    mesh.finite_tets().count()
}

/// Validity, exact volume, and the new tetrahedra.
fn check_after(mesh: &TetMesh, vol: f64, new: &[TetId]) {
    mesh.check(CheckOptions::closed()).expect("valid after flip");
    assert_eq!(six_domain_volume(mesh), vol, "volume changed");
    assert_new(mesh, new);
}

#[test]
fn flip32_then_flip23_round_trip_on_flat_bipyramid() {
    // Apices close to the plane: Delaunay gives three tetrahedra around ab.
    let mut mesh = bipyramid(2.0);
    assert_eq!(count(&mesh), 3);
    let vol = six_domain_volume(&mesh);
    let before = finite_tets(&mesh);
    let q3 = min_q(&mesh);
    let t = tet_with_edge(&mesh, A, B).unwrap();
    let plan = plan_flip32(&mesh, t, A, B).unwrap();
    assert_eq!(plan.kind(), FlipKind::ThreeTwo);
    assert!(
        !plan.improves(0.0),
        "flat pair is worse: {} vs {}",
        plan.new_min_q(),
        plan.old_min_q()
    );
    let new = flip32(&mut mesh, t, A, B).unwrap();
    check_after(&mesh, vol, &new);
    assert_eq!(count(&mesh), 2);
    assert!(tet_with_edge(&mesh, A, B).is_none());

    let face = shared_face(&mesh);
    let plan = plan_flip23(&mesh, face).unwrap();
    assert!(
        plan.improves(0.0),
        "2-3 improves: {} -> {}",
        plan.old_min_q(),
        plan.new_min_q()
    );
    let new = flip23(&mut mesh, face).unwrap();
    check_after(&mesh, vol, &new);
    assert_eq!(finite_tets(&mesh), before, "back to the same tetrahedra");
    assert!((min_q(&mesh) - q3).abs() < 1e-12);
}

#[test]
fn flip23_then_flip32_round_trip_on_tall_bipyramid() {
    // Apices far from the plane: Delaunay gives the two tetrahedra.
    let mut mesh = bipyramid(9.0);
    assert_eq!(count(&mesh), 2);
    let vol = six_domain_volume(&mesh);
    let q2 = min_q(&mesh);
    let face = shared_face(&mesh);
    assert!(!plan_flip23(&mesh, face).unwrap().improves(0.0));
    let new = flip23(&mut mesh, face).unwrap();
    check_after(&mesh, vol, &new);
    assert!(min_q(&mesh) < q2);
    // The optimiser finds the 3-2 flip back.
    let report = optimise(
        &mut mesh,
        &FlipConfig {
            bad_quality: 1.0,
            ..FlipConfig::default()
        },
    );
    assert_eq!((report.flips32, report.flips23, report.flips44), (1, 0, 0));
    mesh.check(CheckOptions::closed()).unwrap();
    assert_eq!(six_domain_volume(&mesh), vol);
    assert!((min_q(&mesh) - q2).abs() < 1e-12);
    assert!(report.min_q_after > report.min_q_before);
}

#[test]
fn flip23_needs_the_edge_through_the_face() {
    // b below the plane but outside the triangle pqr seen from a.
    let mesh = domain_mesh(&[
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(12.0, 0.0, 0.0),
        DVec3::new(6.0, 10.0, 0.0),
        DVec3::new(6.0, 4.0, 3.0),
        DVec3::new(20.0, 3.0, -3.0),
    ]);
    let faces: Vec<TetFace> = mesh
        .finite_tets()
        .flat_map(|t| (0..4).map(move |i| TetFace::new(t, i)))
        .filter(|f| !mesh.is_hull(mesh.adj(f.tet(), f.local()).tet()))
        .collect();
    assert!(!faces.is_empty());
    let mut rejected = 0;
    for f in faces {
        if plan_flip23(&mesh, f) == Err(FlipError::Geometry) {
            rejected += 1;
        }
    }
    assert!(rejected > 0, "some interior face has its apex edge outside it");
    // Hull faces are never flipped.
    let t = mesh.finite_tets().next().unwrap();
    let hull_face = (0..4).find(|&i| mesh.is_hull(mesh.adj(t, i).tet())).unwrap();
    assert_eq!(
        plan_flip23(&mesh, TetFace::new(t, hull_face)),
        Err(FlipError::Hull)
    );
    mesh.check(CheckOptions::closed()).unwrap();
}

#[test]
fn constrained_and_region_rules_are_enforced() {
    let mut mesh = bipyramid(9.0);
    let face = shared_face(&mesh);
    mesh.set_constrained(face.tet(), face.local(), true);
    assert_eq!(plan_flip23(&mesh, face), Err(FlipError::Constrained));
    mesh.set_constrained(face.tet(), face.local(), false);
    let other = mesh.adj(face.tet(), face.local()).tet();
    mesh.set_region(other, 2);
    assert_eq!(plan_flip23(&mesh, face), Err(FlipError::Region));
    mesh.set_region(other, EXTERIOR);
    assert_eq!(plan_flip23(&mesh, face), Err(FlipError::Region));
    mesh.set_region(other, 1);

    // A constrained face around ab forbids removing ab (a surface edge).
    let mut mesh = bipyramid(2.0);
    let t = tet_with_edge(&mesh, A, B).unwrap();
    let v = mesh.tet(t);
    let k = (0..4).find(|&k| v[k] != A && v[k] != B).unwrap();
    mesh.set_constrained(t, k, true);
    assert_eq!(plan_flip32(&mesh, t, A, B), Err(FlipError::Constrained));
    // An outer constrained face survives a flip with its bit on both sides.
    let mut mesh = bipyramid(2.0);
    let t = tet_with_edge(&mesh, A, B).unwrap();
    let outer = (0..4).find(|&i| mesh.is_hull(mesh.adj(t, i).tet())).unwrap();
    let mut f = mesh.face_verts(t, outer);
    f.sort_unstable();
    mesh.set_constrained(t, outer, true);
    let before = constrained_faces(&mesh);
    assert_eq!(before, vec![f]);
    flip32(&mut mesh, t, A, B).unwrap();
    mesh.check(CheckOptions::closed()).unwrap();
    assert_eq!(constrained_faces(&mesh), before);
}

/// An octahedron with integer half-axes 4, 5, 7 (vertices 0..6: -x, +x, -y, +y, -z, +z).
fn octahedron() -> TetMesh {
    domain_mesh(&[
        DVec3::new(-4.0, 0.0, 0.0),
        DVec3::new(4.0, 0.0, 0.0),
        DVec3::new(0.0, -5.0, 0.0),
        DVec3::new(0.0, 5.0, 0.0),
        DVec3::new(0.0, 0.0, -7.0),
        DVec3::new(0.0, 0.0, 7.0),
    ])
}

fn diagonal_of(mesh: &TetMesh) -> (VertId, VertId) {
    for k in 0..3 {
        let (a, b) = (VertId(2 * k), VertId(2 * k + 1));
        if tet_with_edge(mesh, a, b).is_some() {
            return (a, b);
        }
    }
    panic!("no diagonal");
}

#[test]
fn flip44_visits_all_three_diagonals_of_an_octahedron() {
    let mut mesh = octahedron();
    assert_eq!(count(&mesh), 4);
    let vol = six_domain_volume(&mesh);
    assert_eq!(vol, 6.0 * 4.0 * 5.0 * 7.0 * 8.0 / 6.0);
    let mut q_of = [0.0; 3];
    let (a, b) = diagonal_of(&mesh);
    q_of[a.idx() / 2] = min_q(&mesh);
    for diagonal in 0..2 {
        let mut m = mesh.clone();
        let t = tet_with_edge(&m, a, b).unwrap();
        let new = flip44(&mut m, t, a, b, diagonal).unwrap();
        check_after(&m, vol, &new);
        assert_eq!(count(&m), 4);
        assert!(tet_with_edge(&m, a, b).is_none());
        let (c, d) = diagonal_of(&m);
        assert_ne!((c, d), (a, b));
        q_of[c.idx() / 2] = min_q(&m);
    }
    assert!(q_of.iter().all(|&q| q > 0.0));
    // Start from the worst diagonal: the edge-flip plan picks the best one.
    let worst = (0..3).min_by(|&i, &j| q_of[i].total_cmp(&q_of[j])).unwrap();
    let best = (0..3).max_by(|&i, &j| q_of[i].total_cmp(&q_of[j])).unwrap();
    let (a0, b0) = diagonal_of(&mesh);
    if a0.idx() / 2 != worst {
        let t = tet_with_edge(&mesh, a0, b0).unwrap();
        let d = (0..2)
            .find(|&d| {
                let mut m = mesh.clone();
                flip44(&mut m, t, a0, b0, d).unwrap();
                diagonal_of(&m).0.idx() / 2 == worst
            })
            .unwrap();
        flip44(&mut mesh, t, a0, b0, d).unwrap();
    }
    let (a, b) = diagonal_of(&mesh);
    assert_eq!(a.idx() / 2, worst);
    let t = tet_with_edge(&mesh, a, b).unwrap();
    let plan = plan_edge_flip(&mesh, t, a, b).unwrap();
    assert_eq!(plan.kind(), FlipKind::FourFour);
    assert!(plan.improves(0.0));
    assert!((plan.new_min_q() - q_of[best]).abs() < 1e-12);
    let report = optimise(
        &mut mesh,
        &FlipConfig {
            bad_quality: 1.0,
            ..FlipConfig::default()
        },
    );
    assert_eq!(report.flips44, 1);
    mesh.check(CheckOptions::closed()).unwrap();
    assert_eq!(six_domain_volume(&mesh), vol);
    assert_eq!(diagonal_of(&mesh).0.idx() / 2, best);
    assert!((min_q(&mesh) - q_of[best]).abs() < 1e-12);
}

#[test]
fn edge_flips_need_the_right_ring() {
    let mesh = octahedron();
    let (a, b) = diagonal_of(&mesh);
    let t = tet_with_edge(&mesh, a, b).unwrap();
    assert_eq!(plan_flip32(&mesh, t, a, b), Err(FlipError::RingSize(4)));
    // A hull edge of the octahedron: its ring holds hull tetrahedra.
    let v = mesh.tet(t);
    let c = *v.iter().find(|&&w| w != a && w != b).unwrap();
    assert_eq!(
        plan_edge_flip(&mesh, t, a, c).map(|p| p.kind()),
        Err(FlipError::Hull)
    );
}
