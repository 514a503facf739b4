//! Navigation on hand-built meshes, against brute force over all live
//! tetrahedra: `tets_around_vertex`, `vertex_neighbours`, `edge_ring`
//! (ordered, closed), `boundary_faces` / `region_boundary_faces` /
//! `is_boundary_face`, and `compact` (renumbering keeps the mesh).

mod common;

use common::*;
use cvdt_predicates::{orient3d, Sign};
use cvdt_tetmesh::{CheckOptions, TetFace, TetId, TetMesh, VertId, EXTERIOR};

fn brute_around(m: &TetMesh, w: VertId) -> Vec<TetId> {
    m.live_tets().filter(|&t| m.tet(t).contains(&w)).collect()
}

fn brute_edge(m: &TetMesh, a: VertId, b: VertId) -> Vec<TetId> {
    m.live_tets()
        .filter(|&t| m.tet(t).contains(&a) && m.tet(t).contains(&b))
        .collect()
}

fn sorted_ids(mut v: Vec<TetId>) -> Vec<TetId> {
    v.sort_unstable();
    v
}

fn meshes() -> Vec<TetMesh> {
    vec![
        single_tet_by_hand(),
        bipyramid(),
        edge_star(3, &[], false),
        edge_star(5, &[], false),
        edge_star(8, &[], false),
    ]
}

#[test]
fn tets_around_vertex_matches_brute_force() {
    let mut out = Vec::new();
    let mut nb = Vec::new();
    for m in meshes() {
        for w in 0..m.num_points() as u32 {
            let w = VertId(w);
            m.tets_around_vertex(w, &mut out);
            let n = out.len();
            assert_eq!(sorted_ids(out.clone()), brute_around(&m, w));
            assert_eq!(
                out.iter().collect::<std::collections::HashSet<_>>().len(),
                n,
                "duplicates"
            );
            assert_eq!(out[0], m.vert_tet(w));
            m.vertex_neighbours(w, &mut out, &mut nb);
            let mut expect: Vec<VertId> = brute_around(&m, w)
                .iter()
                .flat_map(|&t| m.tet(t))
                .filter(|&u| u != w && !u.is_infinite())
                .collect();
            expect.sort_unstable();
            expect.dedup();
            assert_eq!(nb, expect);
        }
    }
}

#[test]
fn single_tet_vertex_star() {
    let m = single_tet_by_hand();
    let mut out = Vec::new();
    m.tets_around_vertex(VertId(0), &mut out);
    // The finite tet and the three hull tets closing faces 1, 2, 3.
    assert_eq!(sorted_ids(out), vec![TetId(0), TetId(2), TetId(3), TetId(4)]);
    // A vertex in no tetrahedron has an empty star.
    let mut m = m;
    let w = m.push_point(glam::DVec3::splat(9.0), cvdt_tetmesh::VertKind::Fixed);
    let mut out = vec![TetId(7)];
    m.tets_around_vertex(w, &mut out);
    assert!(out.is_empty());
}

/// Check one ring: closed, each tetrahedron once, exactly the tetrahedra
/// holding the edge, and consecutive ones (cyclically) share a face that
/// holds the edge.
fn check_ring(m: &TetMesh, a: VertId, b: VertId, ring: &[TetId]) {
    assert_eq!(sorted_ids(ring.to_vec()), brute_edge(m, a, b), "edge {a:?} {b:?}");
    for k in 0..ring.len() {
        let (t, u) = (ring[k], ring[(k + 1) % ring.len()]);
        let shared = (0..4).find(|&i| m.adj(t, i).tet() == u && m.tet(t)[i] != a && m.tet(t)[i] != b);
        assert!(
            shared.is_some(),
            "{t:?} and {u:?} are not neighbours across a face holding the edge"
        );
    }
}

#[test]
fn edge_ring_is_ordered_and_closed() {
    let mut ring = Vec::new();
    for m in meshes() {
        for t in m.live_tets() {
            let vs = m.tet(t);
            for i in 0..4 {
                for j in i + 1..4 {
                    let (a, b) = (vs[i], vs[j]);
                    assert!(m.edge_ring(t, a, b, &mut ring), "open ring at {a:?} {b:?}");
                    assert_eq!(ring[0], t);
                    check_ring(&m, a, b, &ring);
                }
            }
        }
    }
}

/// The central edge of an n-star has the n finite tetrahedra around it; from
/// any start the cyclic order is the same (same rotation sense up to the
/// direction chosen at the start).
#[test]
fn edge_star_central_ring() {
    let n = 7;
    let m = edge_star(n, &[], false);
    let mut ring = Vec::new();
    assert!(m.edge_ring(TetId(0), VertId(0), VertId(1), &mut ring));
    assert_eq!(ring.len(), n);
    assert!(ring.iter().all(|&t| !m.is_hull(t)));
    let reference = ring.clone();
    for s in 0..n as u32 {
        assert!(m.edge_ring(TetId(s), VertId(1), VertId(0), &mut ring));
        let k = reference.iter().position(|&t| t == ring[0]).unwrap();
        let fwd: Vec<TetId> = (0..n).map(|j| reference[(k + j) % n]).collect();
        let bwd: Vec<TetId> = (0..n).map(|j| reference[(k + n - j) % n]).collect();
        assert!(ring == fwd || ring == bwd, "{ring:?} vs {reference:?}");
    }
    // An edge from the apex to a ring vertex: two finite and two hull tets.
    assert!(m.edge_ring(
        TetId(0),
        VertId(0),
        m.tet(TetId(0)).into_iter().find(|w| w.0 >= 2).unwrap(),
        &mut ring
    ));
    assert_eq!(ring.len(), 4);
    assert_eq!(ring.iter().filter(|&&t| m.is_hull(t)).count(), 2);
}

#[test]
fn edge_ring_reports_open_rings() {
    let hand = single_tet_by_hand();
    let m = TetMesh::from_tets(
        hand.points().to_vec(),
        &[[VertId(0), VertId(1), VertId(2), VertId(3)]],
        &[],
    );
    let mut ring = Vec::new();
    assert!(!m.edge_ring(TetId(0), VertId(0), VertId(1), &mut ring));
    assert_eq!(ring, vec![TetId(0)]);
}

/// Every face listed is on a region boundary, seen from inside region `r`
/// (the opposite vertex on the Positive side of the face as ordered).
fn assert_faces_from_inside(m: &TetMesh, faces: &[TetFace]) {
    for &f in faces {
        assert!(m.is_boundary_face(f.tet(), f.local()));
        let [a, b, c] = m.face(f);
        let apex = m.tet(f.tet())[f.local()];
        assert_eq!(orient3d(m.p(a), m.p(b), m.p(c), m.p(apex)), Sign::Positive);
        assert_eq!(m.face(f), m.face_verts(f.tet(), f.local()));
    }
}

#[test]
fn boundary_faces_of_one_region() {
    let n = 6;
    let m = edge_star(n, &[], false);
    let b = m.boundary_faces();
    // The 2n hull faces, each once, from the finite side.
    assert_eq!(b.len(), 2 * n);
    assert!(b
        .iter()
        .all(|f| !m.is_hull(f.tet()) && m.is_hull(m.adj(f.tet(), f.local()).tet())));
    assert_faces_from_inside(&m, &b);
    let mut r1 = m.region_boundary_faces(1);
    let mut b2 = b.clone();
    r1.sort_unstable();
    b2.sort_unstable();
    assert_eq!(r1, b2);
    assert!(m.region_boundary_faces(5).is_empty());
    // The exterior's boundary: the hull tets' finite faces.
    let ext = m.region_boundary_faces(EXTERIOR);
    assert_eq!(ext.len(), 2 * n);
    assert!(ext.iter().all(|f| m.is_hull(f.tet())));
}

#[test]
fn boundary_faces_between_regions() {
    let n = 6;
    // Tets 0..3 in region 1, 3..6 in region 2: two interior faces between them.
    let regions = [1, 1, 1, 2, 2, 2];
    let m = edge_star(n, &regions, false);
    assert_eq!(m.check(CheckOptions::delaunay()), Ok(()));
    let b = m.boundary_faces();
    assert_eq!(b.len(), 2 * n + 2);
    let inner: Vec<&TetFace> = b
        .iter()
        .filter(|f| !m.is_hull(m.adj(f.tet(), f.local()).tet()))
        .collect();
    assert_eq!(inner.len(), 2);
    // Seen from the smaller region id.
    assert!(inner
        .iter()
        .all(|f| m.region(f.tet()) == 1 && m.region(m.adj(f.tet(), f.local()).tet()) == 2));
    assert_faces_from_inside(&m, &b);
    assert_eq!(m.region_boundary_faces(1).len(), n + 2);
    assert_eq!(m.region_boundary_faces(2).len(), n + 2);
    assert_faces_from_inside(&m, &m.region_boundary_faces(2));
    // A constrained face inside one region is a boundary face but separates
    // no regions.
    let mut m = edge_star(n, &[], false);
    let inner_face = (0..4).find(|&i| !m.is_hull(m.adj(TetId(0), i).tet())).unwrap();
    assert!(!m.is_boundary_face(TetId(0), inner_face));
    m.set_constrained(TetId(0), inner_face, true);
    assert!(m.is_boundary_face(TetId(0), inner_face));
    let nb = m.adj(TetId(0), inner_face);
    assert!(m.is_boundary_face(nb.tet(), nb.local()));
    assert_eq!(m.boundary_faces().len(), 2 * n);
    assert_eq!(m.check(CheckOptions::delaunay()), Ok(()));
}

#[test]
fn compact_removes_holes_and_keeps_the_mesh() {
    for n in [3, 5, 8] {
        let plain = edge_star(n, &[], false);
        let mut padded = edge_star(n, &[], true);
        assert_eq!(padded.num_tet_slots(), 2 * plain.num_tet_slots());
        assert_eq!(padded.num_live_tets(), plain.num_live_tets());
        assert_eq!(padded.check(CheckOptions::delaunay()), Ok(()));
        padded.compact();
        assert_eq!(padded.num_tet_slots(), padded.num_live_tets());
        assert_eq!(padded.check(CheckOptions::delaunay()), Ok(()));
        // Live tets keep their order, so the compacted mesh is the plain one.
        assert_eq!(padded.tet_records(), plain.tet_records());
        for w in 0..plain.num_points() as u32 {
            assert_eq!(padded.vert_tet(VertId(w)), plain.vert_tet(VertId(w)));
        }
        for t in plain.live_tets() {
            assert_eq!(padded.region(t), plain.region(t));
        }
        // Compacting a mesh with no holes changes nothing.
        let before = padded.clone();
        padded.compact();
        assert_eq!(padded.tet_records(), before.tet_records());
    }
}

#[test]
fn compact_keeps_constraints() {
    let mut m = edge_star(4, &[], true);
    let mut plain = edge_star(4, &[], false);
    // Constrain the hull face of the first finite tet in both meshes.
    let t = m.finite_tets().next().unwrap();
    let i = (0..4).find(|&i| m.is_hull(m.adj(t, i).tet())).unwrap();
    m.set_constrained(t, i, true);
    plain.set_constrained(TetId(0), i, true);
    m.compact();
    assert_eq!(m.check(CheckOptions::delaunay()), Ok(()));
    for t in plain.live_tets() {
        assert_eq!(m.constraint_bits(t), plain.constraint_bits(t));
    }
}

#[test]
fn freed_slots_are_reused() {
    let mut m = single_tet_by_hand();
    let extra = m.alloc_tet([VertId(0), VertId(1), VertId(2), VertId(3)]);
    assert_eq!(m.num_live_tets(), 6);
    m.free_tet(extra);
    assert!(!m.is_live(extra));
    assert_eq!(m.num_live_tets(), 5);
    let again = m.alloc_tet([VertId(3), VertId(2), VertId(1), VertId(0)]);
    assert_eq!(again, extra);
    assert!(m.is_live(again));
    assert_eq!(m.adj(again, 0), TetFace::NONE);
    assert_eq!(m.region(again), EXTERIOR);
    assert_eq!(m.num_tet_slots(), 6);
}

/// The extent holds every point added (`with_points`, `push_point`) or
/// moved (`set_point`), grows only, leaves NaN coordinates out, and takes
/// no part in equality.
#[test]
fn extent_holds_every_point() {
    use cvdt_tetmesh::VertKind;
    use glam::DVec3;
    let holds = |m: &TetMesh| {
        let (lo, hi) = m.extent();
        m.points()
            .iter()
            .all(|p| (0..3).all(|a| p[a].is_nan() || (lo[a] <= p[a] && p[a] <= hi[a])))
    };
    let mut m = TetMesh::with_points(vec![DVec3::new(0.0, 1.0, 2.0), DVec3::new(-1.0, 3.0, 0.5)]);
    assert!(holds(&m));
    assert_eq!(
        m.extent(),
        (DVec3::new(-1.0, 1.0, 0.5), DVec3::new(0.0, 3.0, 2.0))
    );
    let twin = m.clone();
    m.push_point(DVec3::new(5.0, f64::NAN, -2.0), VertKind::Interior);
    assert!(holds(&m));
    assert_eq!(
        m.extent(),
        (DVec3::new(-1.0, 1.0, -2.0), DVec3::new(5.0, 3.0, 2.0))
    );
    m.pop_point();
    // Moved out and back: the box keeps what it held, the mesh is the same.
    m.set_point(VertId(0), DVec3::new(0.0, 9.0, 2.0));
    assert!(holds(&m));
    m.set_point(VertId(0), DVec3::new(0.0, 1.0, 2.0));
    assert_eq!(m.extent().1.y, 9.0);
    assert_eq!(m, twin);
    let (lo, hi) = TetMesh::new().extent();
    assert!(lo.x > hi.x, "an empty mesh has an empty box");
}

/// The extent through the other ways points enter a mesh (`from_tets`,
/// `Default`, `clone`, `compact`), with infinite coordinates and signed
/// zeros, and over a random sequence of pushes, pops and moves: it holds
/// every current point (NaN coordinates aside) after each step.
#[test]
fn extent_holds_every_point_through_every_entry() {
    use cvdt_tetmesh::VertKind;
    use glam::DVec3;
    let holds = |m: &TetMesh| {
        let (lo, hi) = m.extent();
        m.points()
            .iter()
            .all(|p| (0..3).all(|a| p[a].is_nan() || (lo[a] <= p[a] && p[a] <= hi[a])))
    };
    let pts = vec![
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(0.0, 2.0, 0.0),
        DVec3::new(0.0, 0.0, -3.0),
    ];
    let mut m = TetMesh::from_tets(pts, &[[VertId(0), VertId(1), VertId(2), VertId(3)]], &[1]);
    assert_eq!(
        m.extent(),
        (DVec3::new(0.0, 0.0, -3.0), DVec3::new(1.0, 2.0, 0.0))
    );
    m.compact();
    assert_eq!(m.clone().extent(), m.extent());
    let (lo, hi) = TetMesh::default().extent();
    assert!(lo.x > hi.x && lo.y > hi.y && lo.z > hi.z);
    // Signed zeros compare equal: -0.0 is held by a box ending at 0.0.
    let mut z = TetMesh::with_points(vec![DVec3::new(-0.0, 0.0, -0.0)]);
    z.push_point(DVec3::new(0.0, -0.0, 0.0), VertKind::Interior);
    assert!(holds(&z));
    // An infinite coordinate makes the box infinite (no static bound).
    z.push_point(DVec3::new(f64::INFINITY, 0.0, 0.0), VertKind::Interior);
    assert!(holds(&z) && z.extent().1.x == f64::INFINITY);
    let mut state = 71u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let mut m = TetMesh::new();
    for _ in 0..2000 {
        let mut unit = || (next() >> 11) as f64 / (1u64 << 53) as f64;
        let p = DVec3::new(2e3 * unit() - 1e3, 2.0 * unit() - 1.0, 1e-3 * unit());
        match next() % 3 {
            0 => {
                m.push_point(p, VertKind::Interior);
            }
            1 if m.num_points() > 0 => m.pop_point(),
            _ if m.num_points() > 0 => {
                let v = VertId((next() % m.num_points() as u64) as u32);
                m.set_point(v, p);
            }
            _ => {}
        }
        assert!(holds(&m));
    }
}
