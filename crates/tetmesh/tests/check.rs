//! `TetMesh::check` on hand-built meshes: valid ones pass
//! `CheckOptions::delaunay()`, and a corrupted copy returns each
//! `InvariantError` variant, naming the first place found.

mod common;

use common::*;
use cvdt_predicates::{orient3d, Sign};
use cvdt_tetmesh::{CheckOptions, InvariantError, TetFace, TetId, TetMesh, VertId, FACE_VERTS};
use glam::DVec3;

fn t(i: u32) -> TetId {
    TetId(i)
}

/// Every hull tetrahedron: infinity once, and its finite face (by
/// `FACE_VERTS` of infinity's position) has the finite neighbour's apex on
/// its Negative side, i.e. the outside on its Positive side.
fn assert_hull_oriented(m: &TetMesh) {
    for h in m.live_tets().filter(|&h| m.is_hull(h)) {
        let verts = m.tet(h);
        let k = m.local_index(h, VertId::INFINITE).unwrap();
        assert_eq!(verts.iter().filter(|w| w.is_infinite()).count(), 1);
        let f = FACE_VERTS[k].map(|i| verts[i]);
        let n = m.adj(h, k);
        let apex = m.tet(n.tet())[n.local()];
        let s = orient3d(m.p(f[0]), m.p(f[1]), m.p(f[2]), m.p(apex));
        assert_eq!(s, Sign::Negative, "hull tet {h:?}");
    }
}

#[test]
fn single_tet_by_hand_is_valid() {
    let m = single_tet_by_hand();
    assert_eq!(m.check(CheckOptions::delaunay()), Ok(()));
    assert_eq!(m.num_live_tets(), 5);
    assert_eq!(m.finite_tets().count(), 1);
    assert_hull_oriented(&m);
}

/// The generic builder and `from_tets` reproduce the hand-written links.
#[test]
fn builders_agree_with_hand_built() {
    let hand = single_tet_by_hand();
    let built = close_hull(hand.points().to_vec(), &[[0, 1, 2, 3]], &[], false);
    assert_eq!(built.tet_records(), hand.tet_records());
    let regions: Vec<u32> = hand.live_tets().map(|t| hand.region(t)).collect();
    let read = TetMesh::from_tets(
        hand.points().to_vec(),
        &hand.tet_records().iter().map(|r| r.verts).collect::<Vec<_>>(),
        &regions,
    );
    assert_eq!(read.tet_records(), hand.tet_records());
    assert_eq!(read.check(CheckOptions::delaunay()), Ok(()));
}

#[test]
fn bipyramid_is_valid() {
    let m = bipyramid();
    assert_eq!(m.check(CheckOptions::delaunay()), Ok(()));
    assert_eq!(m.num_live_tets(), 8);
    assert_eq!(m.adj(t(0), 3), TetFace::new(t(1), 3));
    assert_hull_oriented(&m);
}

#[test]
fn open_mesh_passes_unless_closed_is_required() {
    let m = TetMesh::from_tets(
        single_tet_by_hand().points().to_vec(),
        &[[VertId(0), VertId(1), VertId(2), VertId(3)]],
        &[],
    );
    assert_eq!(m.check(CheckOptions::default()), Ok(()));
    assert_eq!(
        m.check(CheckOptions::closed()),
        Err(InvariantError::OpenFace { tet: 0, face: 0 })
    );
}

#[test]
fn dangling_vertex() {
    let mut m = single_tet_by_hand();
    m.set_tet(t(0), [VertId(0), VertId(1), VertId(2), VertId(7)]);
    assert_eq!(
        m.check(CheckOptions::closed()),
        Err(InvariantError::DanglingVertex {
            tet: 0,
            vert: 7,
            points: 4
        })
    );
}

#[test]
fn repeated_vertex() {
    let mut m = single_tet_by_hand();
    m.set_tet(t(0), [VertId(0), VertId(1), VertId(1), VertId(3)]);
    assert_eq!(
        m.check(CheckOptions::closed()),
        Err(InvariantError::RepeatedVertex {
            tet: 0,
            verts: [0, 1, 1, 3]
        })
    );
    let mut m = single_tet_by_hand();
    m.set_tet(t(0), [VertId(2), VertId::INFINITE, VertId(3), VertId::INFINITE]);
    assert_eq!(
        m.check(CheckOptions::closed()),
        Err(InvariantError::RepeatedVertex {
            tet: 0,
            verts: [2, u32::MAX, 3, u32::MAX]
        })
    );
}

#[test]
fn wrong_orientation() {
    let mut m = single_tet_by_hand();
    m.set_tet(t(0), [VertId(1), VertId(0), VertId(2), VertId(3)]);
    assert_eq!(
        m.check(CheckOptions::closed()),
        Err(InvariantError::Orientation {
            tet: 0,
            verts: [1, 0, 2, 3],
            sign: Sign::Negative
        })
    );
}

#[test]
fn flat_tet_is_not_positive() {
    let mut m = single_tet_by_hand();
    m.set_point(VertId(3), DVec3::new(0.3, 0.3, 0.0));
    assert_eq!(
        m.check(CheckOptions::closed()),
        Err(InvariantError::Orientation {
            tet: 0,
            verts: [0, 1, 2, 3],
            sign: Sign::Zero
        })
    );
}

#[test]
fn open_face() {
    let mut m = single_tet_by_hand();
    m.set_adj_one(t(0), 2, TetFace::NONE);
    assert_eq!(
        m.check(CheckOptions::closed()),
        Err(InvariantError::OpenFace { tet: 0, face: 2 })
    );
}

#[test]
fn dangling_neighbour() {
    let mut m = single_tet_by_hand();
    m.free_tet(t(1));
    assert_eq!(
        m.check(CheckOptions::closed()),
        Err(InvariantError::DanglingNeighbour {
            tet: 0,
            face: 0,
            other: 1
        })
    );
    let mut m = single_tet_by_hand();
    m.set_adj_one(t(0), 1, TetFace::new(t(99), 0));
    assert_eq!(
        m.check(CheckOptions::closed()),
        Err(InvariantError::DanglingNeighbour {
            tet: 0,
            face: 1,
            other: 99
        })
    );
}

#[test]
fn asymmetric_adjacency() {
    // One side points to hull tet 2 (which closes face 1), the other side
    // still points back to face 1.
    let mut m = single_tet_by_hand();
    m.set_adj_one(t(0), 0, TetFace::new(t(2), 3));
    assert_eq!(
        m.check(CheckOptions::closed()),
        Err(InvariantError::Asymmetric {
            tet: 0,
            face: 0,
            other: 2,
            other_face: 3
        })
    );
    // Symmetric links between faces with different vertices.
    let mut m = single_tet_by_hand();
    m.link(TetFace::new(t(0), 0), TetFace::new(t(2), 3));
    m.link(TetFace::new(t(0), 1), TetFace::new(t(1), 3));
    assert_eq!(
        m.check(CheckOptions::closed()),
        Err(InvariantError::Asymmetric {
            tet: 0,
            face: 0,
            other: 2,
            other_face: 3
        })
    );
}

#[test]
fn one_sided_constraint() {
    let mut m = single_tet_by_hand();
    m.set_constraint_bits(t(0), 0b0100);
    assert_eq!(
        m.check(CheckOptions::closed()),
        Err(InvariantError::ConstraintAsymmetric { tet: 0, face: 2 })
    );
    // Marking through set_constrained sets both sides.
    let mut m = single_tet_by_hand();
    m.set_constrained(t(0), 2, true);
    assert!(m.is_constrained(t(0), 2));
    assert!(m.is_constrained(t(3), 3));
    assert_eq!(m.constraint_bits(t(0)), 0b0100);
    assert_eq!(m.check(CheckOptions::delaunay()), Ok(()));
    m.set_constrained(t(3), 3, false);
    assert_eq!(m.constraint_bits(t(0)), 0);
    assert_eq!(m.constraint_bits(t(3)), 0);
}

#[test]
fn vert_tet_must_hold_the_vertex() {
    let mut m = single_tet_by_hand();
    let extra = m.alloc_tet([VertId(0), VertId(1), VertId(2), VertId(3)]);
    m.set_vert_tet(VertId(2), extra);
    m.free_tet(extra);
    assert_eq!(
        m.check(CheckOptions::closed()),
        Err(InvariantError::VertTet {
            vert: 2,
            tet: extra.0
        })
    );
    // A vertex in no tetrahedron at all is fine.
    let mut m = single_tet_by_hand();
    let w = m.push_point(DVec3::new(5.0, 5.0, 5.0), cvdt_tetmesh::VertKind::Interior);
    assert_eq!(m.vert_tet(w), TetId::NONE);
    assert_eq!(m.check(CheckOptions::delaunay()), Ok(()));
}

/// The apex `(2,2,1)` is inside the circumsphere of the lower tetrahedron
/// (centre `(5,5,-3.4)`, radius² 61.56): the shared face is not Delaunay.
#[test]
fn not_delaunay() {
    let m = two_tets([2.0, 2.0, 1.0], [2.0, 2.0, -10.0]);
    assert_eq!(m.check(CheckOptions::closed()), Ok(()));
    assert_eq!(
        m.check(CheckOptions::delaunay()),
        Err(InvariantError::NotDelaunay {
            tet: 0,
            face: 3,
            vert: 4
        })
    );
    assert_eq!(m.conflict(t(0), VertId(4)), Sign::Positive);
    assert_eq!(m.conflict(t(1), VertId(3)), Sign::Positive);
    // A constrained face is exempt from the Delaunay test.
    let mut m = m;
    m.set_constrained(t(0), 3, true);
    assert_eq!(m.check(CheckOptions::delaunay()), Ok(()));
}

/// The lower apex `(12,12,-1)` lies beyond the hull face `(10,0,0),
/// (0,10,0), top`: the bipyramid is not convex, though the shared face is
/// locally Delaunay.
#[test]
fn not_convex() {
    let m = two_tets([2.0, 2.0, 10.0], [12.0, 12.0, -1.0]);
    assert_eq!(m.check(CheckOptions::closed()), Ok(()));
    assert_eq!(m.conflict(t(0), VertId(4)), Sign::Negative);
    let err = m.check(CheckOptions::delaunay()).unwrap_err();
    let InvariantError::NotConvex { tet, vert } = err else {
        panic!("expected NotConvex, got {err:?}")
    };
    assert!(m.is_hull(TetId(tet)));
    assert!(vert == 3 || vert == 4, "{err:?}");
    assert_eq!(m.conflict(TetId(tet), VertId(vert)), Sign::Positive);
}

/// A hull tetrahedron whose finite face is turned inside out (two finite
/// vertices swapped): its faces are seen with the same orientation from both
/// sides, which the combinatorial check reports as a fold.
#[test]
fn inverted_hull_tet() {
    let mut m = single_tet_by_hand();
    let h = t(1);
    let (a0, a1) = (m.adj(h, 0), m.adj(h, 1));
    m.set_tet(h, [VertId(2), VertId(1), VertId(3), VertId::INFINITE]);
    m.link(TetFace::new(h, 0), a1);
    m.link(TetFace::new(h, 1), a0);
    let err = m.check(CheckOptions::closed()).unwrap_err();
    assert!(matches!(err, InvariantError::Fold { .. }), "{err:?}");
}

/// Five points: a cocircular square base `z = 0` and an apex. Both
/// diagonals split the pyramid into positive tetrahedra, both exactly
/// cospherical across the diagonal face; under the symbolic perturbation
/// exactly one of the two meshes is Delaunay, for every labelling of the
/// points (the perturbation follows the vertex ids).
#[test]
fn cocircular_pyramid_has_exactly_one_delaunay_split() {
    let geo = [
        [0.0, 0.0, 0.0],
        [4.0, 0.0, 0.0],
        [4.0, 4.0, 0.0],
        [0.0, 4.0, 0.0],
        [2.0, 2.0, 3.0],
    ];
    let splits: [[[usize; 4]; 2]; 2] = [[[0, 1, 2, 4], [0, 2, 3, 4]], [[0, 1, 3, 4], [1, 2, 3, 4]]];
    let mut labels = [0u32, 1, 2, 3, 4];
    let mut count = 0;
    permute(&mut labels, 0, &mut |lab| {
        // Geometric point g gets vertex id lab[g].
        let mut p = vec![DVec3::ZERO; 5];
        for g in 0..5 {
            p[lab[g] as usize] = DVec3::from(geo[g]);
        }
        let mut ok = 0;
        for split in &splits {
            let mut tets: Vec<[u32; 4]> = split.iter().map(|s| s.map(|g| lab[g])).collect();
            orient_all(&p, &mut tets);
            let m = close_hull(p.clone(), &tets, &[], false);
            assert_eq!(m.check(CheckOptions::closed()), Ok(()));
            if m.check(CheckOptions::delaunay()).is_ok() {
                ok += 1;
            }
        }
        assert_eq!(ok, 1, "labels {lab:?}");
        count += 1;
    });
    assert_eq!(count, 120);
}

fn permute(a: &mut [u32; 5], k: usize, f: &mut dyn FnMut(&[u32; 5])) {
    if k == a.len() {
        f(a);
        return;
    }
    for i in k..a.len() {
        a.swap(k, i);
        permute(a, k + 1, f);
        a.swap(k, i);
    }
}

#[test]
fn edge_star_is_valid() {
    for n in [3, 4, 6, 9] {
        let m = edge_star(n, &[], false);
        assert_eq!(m.check(CheckOptions::delaunay()), Ok(()), "n = {n}");
        assert_eq!(m.finite_tets().count(), n);
        assert_eq!(m.num_live_tets(), 3 * n);
        assert_hull_oriented(&m);
    }
}

/// Two tetrahedra on the same side of their shared face (a fold) are
/// caught by the combinatorial check, not only by the Delaunay pass.
#[test]
fn fold_is_caught() {
    let pts = vec![
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(0.0, 1.0, 0.0),
        DVec3::new(0.2, 0.2, 1.0),
        DVec3::new(0.3, 0.3, 2.0),
    ];
    let mut m = TetMesh::with_points(pts);
    let a = m.alloc_tet([VertId(0), VertId(1), VertId(2), VertId(3)]);
    let b = m.alloc_tet([VertId(0), VertId(1), VertId(2), VertId(4)]);
    m.link(TetFace::new(a, 3), TetFace::new(b, 3));
    let err = m.check(CheckOptions::default()).unwrap_err();
    assert_eq!(
        err,
        InvariantError::Fold {
            tet: a.0,
            face: 3,
            other: b.0
        }
    );
}
