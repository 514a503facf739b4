//! Hand-built meshes for the `cvdt-tetmesh` integration tests, made only
//! through the public API (`with_points`, `alloc_tet`, `link`,
//! `set_vert_tet`, `set_region`).
#![allow(dead_code)]

use cvdt_predicates::{orient3d, Sign};
use cvdt_tetmesh::{TetFace, TetMesh, VertId, EXTERIOR};
use glam::DVec3;

pub const INF: VertId = VertId::INFINITE;

pub fn v(i: u32) -> VertId {
    VertId(i)
}

pub fn pts(p: &[[f64; 3]]) -> Vec<DVec3> {
    p.iter().map(|&q| DVec3::from(q)).collect()
}

/// The unit tetrahedron `0, e1, e2, e3`, closed by four hull tetrahedra,
/// every vertex and link written out by hand. Tet 0 is the finite one; hull
/// tet `1 + i` closes face `i` of tet 0 (opposite vertex `i`).
pub fn single_tet_by_hand() -> TetMesh {
    let mut m = TetMesh::with_points(pts(&[
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ]));
    let t = m.alloc_tet([v(0), v(1), v(2), v(3)]);
    m.set_region(t, 1);
    // Face i of t is FACE_VERTS[i] = [2,1,3], [0,2,3], [1,0,3], [0,1,2]
    // (counter-clockwise seen from inside); the hull tetrahedron reverses it
    // and puts infinity last, so the outside is on its Positive side.
    let h0 = m.alloc_tet([v(1), v(2), v(3), INF]);
    let h1 = m.alloc_tet([v(2), v(0), v(3), INF]);
    let h2 = m.alloc_tet([v(0), v(1), v(3), INF]);
    let h3 = m.alloc_tet([v(1), v(0), v(2), INF]);
    let f = TetFace::new;
    for (i, h) in [h0, h1, h2, h3].into_iter().enumerate() {
        m.link(f(t, i), f(h, 3));
    }
    m.link(f(h0, 0), f(h1, 1)); // {2, 3, ∞}
    m.link(f(h0, 1), f(h2, 0)); // {1, 3, ∞}
    m.link(f(h0, 2), f(h3, 1)); // {1, 2, ∞}
    m.link(f(h1, 0), f(h2, 1)); // {0, 3, ∞}
    m.link(f(h1, 2), f(h3, 0)); // {0, 2, ∞}
    m.link(f(h2, 2), f(h3, 2)); // {0, 1, ∞}
    for i in 0..4 {
        m.set_vert_tet(v(i), t);
    }
    m
}

/// Close a set of positively oriented finite tetrahedra by hull tetrahedra
/// (one per unmatched face, `[w1, w0, w2, ∞]` for the face `w0, w1, w2`
/// ordered by `FACE_VERTS`), then link every face to its partner.
/// Finite tetrahedra get region `regions[k]` (1 if absent), hull ones
/// `EXTERIOR`. With `pad`, a scratch tetrahedron is allocated before each
/// real one and all are freed at the end, leaving holes in the storage.
pub fn close_hull(points: Vec<DVec3>, finite: &[[u32; 4]], regions: &[u32], pad: bool) -> TetMesh {
    let mut m = TetMesh::with_points(points);
    let mut scratch = Vec::new();
    let mut alloc = |m: &mut TetMesh, verts: [VertId; 4]| {
        if pad {
            scratch.push(m.alloc_tet([v(0), v(1), v(2), v(3)]));
        }
        m.alloc_tet(verts)
    };
    let mut tets = Vec::new();
    for (k, t) in finite.iter().enumerate() {
        let id = alloc(&mut m, t.map(VertId));
        m.set_region(id, regions.get(k).copied().unwrap_or(1));
        tets.push(id);
    }
    let mut hull = Vec::new();
    for &t in &tets {
        for i in 0..4 {
            let f = sorted(m.face_verts(t, i));
            let shared = tets
                .iter()
                .any(|&u| u != t && (0..4).any(|j| sorted(m.face_verts(u, j)) == f));
            if !shared {
                let [w0, w1, w2] = m.face_verts(t, i);
                hull.push([w1, w0, w2, INF]);
            }
        }
    }
    for h in hull {
        let id = alloc(&mut m, h);
        m.set_region(id, EXTERIOR);
        tets.push(id);
    }
    for (a, &t) in tets.iter().enumerate() {
        for i in 0..4 {
            let f = sorted(m.face_verts(t, i));
            for &u in &tets[a + 1..] {
                for j in 0..4 {
                    if sorted(m.face_verts(u, j)) == f {
                        m.link(TetFace::new(t, i), TetFace::new(u, j));
                    }
                }
            }
        }
    }
    for w in 0..m.num_points() as u32 {
        if let Some(&t) = tets.iter().find(|&&t| m.tet(t).contains(&v(w))) {
            m.set_vert_tet(v(w), t);
        }
    }
    for s in scratch {
        m.free_tet(s);
    }
    m
}

pub fn sorted(mut f: [VertId; 3]) -> [VertId; 3] {
    f.sort_unstable();
    f
}

/// Reorder each tetrahedron so that it is positively oriented.
pub fn orient_all(points: &[DVec3], tets: &mut [[u32; 4]]) {
    for t in tets.iter_mut() {
        let p = |i: usize| points[t[i] as usize].to_array();
        if orient3d(&p(0), &p(1), &p(2), &p(3)) == Sign::Negative {
            t.swap(0, 1);
        }
    }
}

/// Two tetrahedra on the triangle `(0,0,0), (10,0,0), (0,10,0)` with apexes
/// `top` (vertex 3, tet 0 `[0,1,2,3]`) and `bot` (vertex 4, tet 1
/// `[1,0,2,4]`), closed by six hull tetrahedra.
pub fn two_tets(top: [f64; 3], bot: [f64; 3]) -> TetMesh {
    let p = pts(&[[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [0.0, 10.0, 0.0], top, bot]);
    close_hull(p, &[[0, 1, 2, 3], [1, 0, 2, 4]], &[], false)
}

/// The valid two-tetrahedron mesh: a convex Delaunay bipyramid.
pub fn bipyramid() -> TetMesh {
    two_tets([2.0, 2.0, 10.0], [2.0, 2.0, -10.0])
}

/// `n` tetrahedra around the edge from `a = (0,0,-1/2)` (vertex 0) to
/// `b = (0,0,1/2)` (vertex 1), with ring vertices `2..2+n` on the unit
/// circle, closed by `2n` hull tetrahedra. Tet `k` is `[0, 1, r_k, r_k+1]`
/// reordered to be positive.
pub fn edge_star(n: usize, regions: &[u32], pad: bool) -> TetMesh {
    let mut p = vec![[0.0, 0.0, -0.5], [0.0, 0.0, 0.5]];
    for k in 0..n {
        let a = std::f64::consts::TAU * k as f64 / n as f64;
        p.push([a.cos(), a.sin(), 0.0]);
    }
    let p = pts(&p);
    let mut tets: Vec<[u32; 4]> = (0..n)
        .map(|k| [0, 1, 2 + k as u32, 2 + ((k + 1) % n) as u32])
        .collect();
    orient_all(&p, &mut tets);
    close_hull(p, &tets, regions, pad)
}
