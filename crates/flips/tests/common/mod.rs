//! Shared helpers of the flip tests: small meshes from `Delaunay::from_points`
//! with finite tetrahedra put in region 1, exact volume sums for integer
//! coordinates, constrained-face inventories.

#![allow(dead_code)]

use cvdt_delaunay3d::Delaunay;
use cvdt_flips::tet_quality;
use cvdt_tetmesh::{CheckOptions, TetId, TetMesh, VertId};
use glam::DVec3;

/// The Delaunay mesh of `points` with every finite tetrahedron in region 1.
pub fn domain_mesh(points: &[DVec3]) -> TetMesh {
    let (mut mesh, _) = Delaunay::from_points(points).expect("delaunay");
    let finite: Vec<TetId> = mesh.finite_tets().collect();
    for t in finite {
        mesh.set_region(t, 1);
    }
    mesh.check(CheckOptions::closed()).expect("valid start");
    mesh
}

/// Finite live tetrahedra as sorted vertex sets, sorted (for comparisons).
pub fn finite_tets(mesh: &TetMesh) -> Vec<[VertId; 4]> {
    let mut v: Vec<[VertId; 4]> = mesh
        .finite_tets()
        .map(|t| {
            let mut x = mesh.tet(t);
            x.sort_unstable();
            x
        })
        .collect();
    v.sort_unstable();
    v
}

/// Six times the volume of a tetrahedron; exact for small integer coordinates.
pub fn six_volume(mesh: &TetMesh, t: TetId) -> f64 {
    let [a, b, c, d] = mesh.tet(t).map(|v| mesh.point(v));
    (b - a).cross(c - a).dot(d - a)
}

/// Sum of six times the volumes of the domain tetrahedra.
pub fn six_domain_volume(mesh: &TetMesh) -> f64 {
    mesh.domain_tets().map(|t| six_volume(mesh, t)).sum()
}

/// Worst Q over domain tetrahedra.
pub fn min_q(mesh: &TetMesh) -> f64 {
    mesh.domain_tets()
        .map(|t| tet_quality(mesh, &mesh.tet(t)))
        .fold(1.0, f64::min)
}

/// Sorted vertex triples of the constrained faces (each once).
pub fn constrained_faces(mesh: &TetMesh) -> Vec<[VertId; 3]> {
    let mut out = Vec::new();
    for t in mesh.live_tets() {
        for i in 0..4 {
            if mesh.is_constrained(t, i) {
                let mut f = mesh.face_verts(t, i);
                f.sort_unstable();
                out.push(f);
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// Hull tetrahedra, sorted by vertices: flips never touch them.
pub fn hull_tets(mesh: &TetMesh) -> Vec<[VertId; 4]> {
    let mut v: Vec<[VertId; 4]> = mesh
        .live_tets()
        .filter(|&t| mesh.is_hull(t))
        .map(|t| {
            let mut x = mesh.tet(t);
            x.sort_unstable();
            x
        })
        .collect();
    v.sort_unstable();
    v
}

/// A live finite tetrahedron holding both `a` and `b`.
pub fn tet_with_edge(mesh: &TetMesh, a: VertId, b: VertId) -> Option<TetId> {
    mesh.finite_tets().find(|&t| {
        let v = mesh.tet(t);
        v.contains(&a) && v.contains(&b)
    })
}

/// Every new tetrahedron is live, positive and holds the right region.
pub fn assert_new(mesh: &TetMesh, tets: &[TetId]) {
    for &t in tets {
        assert!(mesh.is_live(t));
        let v = mesh.tet(t);
        let s = cvdt_predicates::orient3d(mesh.p(v[0]), mesh.p(v[1]), mesh.p(v[2]), mesh.p(v[3]));
        assert_eq!(s, cvdt_predicates::Sign::Positive);
        assert_eq!(mesh.region(t), 1);
    }
}

/// Mark `k` random faces between two finite tetrahedra constrained (the
/// mesh stays constrained Delaunay: a Delaunay mesh with marked faces).
pub fn constrain_some(mesh: &mut TetMesh, k: usize, rng: &mut cvdt_test_support::SplitMix64) {
    let mut done = 0;
    while done < k {
        let t = TetId((rng.next_u64() % mesh.num_tet_slots() as u64) as u32);
        let i = (rng.next_u64() % 4) as usize;
        if !mesh.is_live(t) || mesh.is_hull(t) || mesh.is_constrained(t, i) {
            continue;
        }
        if mesh.is_hull(mesh.adj(t, i).tet()) {
            continue;
        }
        mesh.set_constrained(t, i, true);
        done += 1;
    }
}

/// Finite tetrahedra as sorted coordinate quadruples, sorted (vertex ids
/// may differ between two meshes of the same points).
pub fn tets_by_coordinates(mesh: &TetMesh) -> Vec<[[u64; 3]; 4]> {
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
