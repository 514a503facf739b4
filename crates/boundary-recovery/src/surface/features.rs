//! Planar patches, feature edges, feature curves and vertex classes.
//!
//! Definitions (documented on [`super::SurfaceOptions`] too):
//! * **planar patch**: a maximal edge-connected set of triangles with the
//!   same surface reference in which neighbours are *exactly* coplanar
//!   (`orient3d(u, v, a, b)` Zero for the triangles `(u, v, a)`, `(v, u, b)`)
//!   and face the same way (`a`, `b` strictly on opposite sides of `uv` in
//!   the plane, exact `orient2d`);
//! * **feature edge**: an edge whose two triangles' normals make an angle
//!   greater than `feature_angle_deg` (`atan2(|n1 × n2|, n1 · n2)`, 0° for a
//!   flat edge, 90° for a cube edge; exactly coplanar neighbours are 0°), or,
//!   with `ref_boundaries_are_features`, whose triangles have different
//!   surface references;
//! * **smooth patch**: a maximal edge-connected set of triangles not crossing
//!   a feature edge;
//! * **vertex class**: a vertex on no feature edge is
//!   `VertKind::Surface(smooth patch)`; on exactly two feature edges whose
//!   directions turn by at most `feature_angle_deg`, `VertKind::FeatureEdge`;
//!   on one, three or more, or two turning sharply, a corner
//!   (`VertKind::Fixed`). A vertex of no triangle stays `VertKind::Interior`;
//! * **feature curve**: a maximal chain of feature edges whose inner vertices
//!   are `FeatureEdge` vertices (open between corners, or a closed loop).

use super::exact::orient3d;
use super::exact::proj;
use super::SurfaceOptions;
use cvdt_predicates::{orient2d, Sign};
use cvdt_tetmesh::VertKind;
use glam::DVec3;

/// The classification computed here.
#[derive(Clone, Debug)]
pub(super) struct Features {
    pub planar_patch: Vec<u32>,
    pub num_planar_patches: u32,
    pub smooth_patch: Vec<u32>,
    pub num_smooth_patches: u32,
    pub feature_edges: Vec<[u32; 2]>,
    pub feature_curves: Vec<Vec<u32>>,
    pub vert_kinds: Vec<VertKind>,
}

/// Are the edge neighbours `(u, v, a)` and `(v, u, b)` exactly coplanar and
/// facing the same way?
fn coplanar_same_way(u: &[f64; 3], v: &[f64; 3], a: &[f64; 3], b: &[f64; 3]) -> bool {
    if !orient3d(u, v, a, b).is_zero() {
        return false;
    }
    for axis in [2, 0, 1] {
        let sa = orient2d(&proj(u, axis), &proj(v, axis), &proj(a, axis));
        if !sa.is_zero() {
            let sb = orient2d(&proj(u, axis), &proj(v, axis), &proj(b, axis));
            return sb == sa.flip() && sb != Sign::Zero;
        }
    }
    false
}

/// Label the edge-connected components of triangles, crossing edge `i` of
/// triangle `t` only when `joined(t, i)`.
fn label(neighbours: &[[u32; 3]], joined: impl Fn(usize, usize) -> bool) -> (Vec<u32>, u32) {
    let mut lab = vec![u32::MAX; neighbours.len()];
    let mut next = 0;
    let mut stack = Vec::new();
    for seed in 0..neighbours.len() {
        if lab[seed] != u32::MAX {
            continue;
        }
        lab[seed] = next;
        stack.push(seed);
        while let Some(t) = stack.pop() {
            for i in 0..3 {
                let n = neighbours[t][i] as usize;
                if lab[n] == u32::MAX && joined(t, i) {
                    lab[n] = next;
                    stack.push(n);
                }
            }
        }
        next += 1;
    }
    (lab, next)
}

pub(super) fn compute(
    points: &[DVec3],
    triangles: &[[u32; 3]],
    tri_refs: &[i32],
    neighbours: &[[u32; 3]],
    opts: &SurfaceOptions,
) -> Features {
    let p = |v: u32| points[v as usize];
    let normals: Vec<DVec3> = triangles
        .iter()
        .map(|t| (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0])))
        .collect();
    let nt = triangles.len();
    // Per (triangle, local edge): exactly coplanar, and feature.
    let mut coplanar = vec![[false; 3]; nt];
    let mut feature = vec![[false; 3]; nt];
    let mut feature_edges = Vec::new();
    let limit = opts.feature_angle_deg.to_radians();
    for t in 0..nt {
        for i in 0..3 {
            let n = neighbours[t][i] as usize;
            if n < t {
                continue;
            }
            let tri = triangles[t];
            let (u, v, a) = (tri[i], tri[(i + 1) % 3], tri[(i + 2) % 3]);
            let b = *triangles[n]
                .iter()
                .find(|&&w| w != u && w != v)
                .expect("third vertex");
            let j = (0..3)
                .find(|&j| neighbours[n][j] as usize == t)
                .expect("symmetric adjacency");
            let flat = coplanar_same_way(p(u).as_ref(), p(v).as_ref(), p(a).as_ref(), p(b).as_ref());
            let same_ref = tri_refs[t] == tri_refs[n];
            let angle = if flat {
                0.0
            } else {
                let (n1, n2) = (normals[t], normals[n]);
                n1.cross(n2).length().atan2(n1.dot(n2))
            };
            let is_feature = angle > limit || (opts.ref_boundaries_are_features && !same_ref);
            coplanar[t][i] = flat && same_ref;
            coplanar[n][j] = flat && same_ref;
            feature[t][i] = is_feature;
            feature[n][j] = is_feature;
            if is_feature {
                feature_edges.push([u.min(v), u.max(v)]);
            }
        }
    }
    let (planar_patch, num_planar_patches) = label(neighbours, |t, i| coplanar[t][i]);
    let (smooth_patch, num_smooth_patches) = label(neighbours, |t, i| !feature[t][i]);
    feature_edges.sort_unstable();

    // Feature-edge adjacency per vertex (CSR).
    let nv = points.len();
    let mut deg = vec![0u32; nv + 1];
    for e in &feature_edges {
        deg[e[0] as usize + 1] += 1;
        deg[e[1] as usize + 1] += 1;
    }
    for k in 0..nv {
        deg[k + 1] += deg[k];
    }
    let mut fill = deg.clone();
    let mut adj = vec![(0u32, 0u32); feature_edges.len() * 2];
    for (k, e) in feature_edges.iter().enumerate() {
        for (x, y) in [(e[0], e[1]), (e[1], e[0])] {
            adj[fill[x as usize] as usize] = (y, k as u32);
            fill[x as usize] += 1;
        }
    }
    let around = |v: u32| &adj[deg[v as usize] as usize..deg[v as usize + 1] as usize];

    let mut vert_kinds = vec![VertKind::Interior; nv];
    for (t, tri) in triangles.iter().enumerate() {
        for &v in tri {
            vert_kinds[v as usize] = VertKind::Surface(smooth_patch[t]);
        }
    }
    for v in 0..nv as u32 {
        let nb = around(v);
        match nb.len() {
            0 => {}
            2 => {
                let d1 = p(v) - p(nb[0].0);
                let d2 = p(nb[1].0) - p(v);
                let turn = d1.cross(d2).length().atan2(d1.dot(d2));
                vert_kinds[v as usize] = if turn > limit {
                    VertKind::Fixed
                } else {
                    VertKind::FeatureEdge
                };
            }
            _ => vert_kinds[v as usize] = VertKind::Fixed,
        }
    }

    // Feature curves: walk from corners, then the remaining closed loops.
    let mut used = vec![false; feature_edges.len()];
    let mut feature_curves = Vec::new();
    let walk = |start: u32, first: (u32, u32), used: &mut Vec<bool>| {
        let mut curve = vec![start];
        let (mut v, mut e) = first;
        loop {
            used[e as usize] = true;
            curve.push(v);
            if vert_kinds[v as usize] != VertKind::FeatureEdge {
                break;
            }
            match around(v).iter().find(|&&(_, k)| !used[k as usize]) {
                Some(&next) => (v, e) = next,
                None => break,
            }
        }
        curve
    };
    for pass in 0..2 {
        for v in 0..nv as u32 {
            if pass == 0 && vert_kinds[v as usize] != VertKind::Fixed {
                continue;
            }
            for &(w, k) in around(v) {
                if !used[k as usize] {
                    feature_curves.push(walk(v, (w, k), &mut used));
                }
            }
        }
    }

    Features {
        planar_patch,
        num_planar_patches,
        smooth_patch,
        num_smooth_patches,
        feature_edges,
        feature_curves,
        vert_kinds,
    }
}
