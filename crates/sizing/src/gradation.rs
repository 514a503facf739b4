//! Gradation limiting of per-vertex sizes on a mesh graph: lower sizes until
//! `|H_i - H_j| <= g |x_i - x_j|` on every edge, by a Dijkstra-like sweep
//! (the "H-correction" of Borouchaki, Hecht & Frey 1997, in its
//! non-iterative shortest-path form).
//!
//! The result is `H'_i = min_j (H_j + g * dist(i, j))` with `dist` the
//! shortest-path length along the edges: the largest values not above the
//! input that satisfy the bound, so the pass only ever lowers sizes, and
//! running it twice changes nothing. Vertices given `+inf` (unknown size) get
//! the value propagated from their neighbours.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use cvdt_tetmesh::TetMesh;
use glam::DVec3;

use crate::SizingError;

#[derive(PartialEq)]
struct Item(f64, u32);

impl Eq for Item {}

impl PartialOrd for Item {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Item {
    /// Reversed for a min-heap; ties by vertex id for determinism.
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

/// Limit the gradation of `values` (one per point) along `edges` to `g`
/// (size change per unit length). Returns how many values were lowered.
///
/// Errors: an edge naming a missing point, a bound `g` that is negative or
/// not finite, a value count different from the point count, or a value that
/// is NaN, zero or negative (`+inf` is allowed and means "unknown").
///
/// Because each new value is one rounded `H_j + g*len`, the bound holds up
/// to one rounding (relative 1e-15) rather than exactly.
pub fn limit_gradation(
    points: &[DVec3],
    edges: &[[u32; 2]],
    values: &mut [f64],
    g: f64,
) -> Result<usize, SizingError> {
    if !(g.is_finite() && g >= 0.0) {
        return Err(SizingError::BadGradation(g));
    }
    let n = points.len();
    if values.len() != n {
        return Err(SizingError::ValueCount {
            expected: n,
            got: values.len(),
        });
    }
    if let Some(i) = values.iter().position(|h| h.is_nan() || *h <= 0.0) {
        return Err(SizingError::BadValue {
            vertex: i as u32,
            value: values[i],
        });
    }
    // Compressed adjacency.
    let mut start = vec![0usize; n + 1];
    for (k, e) in edges.iter().enumerate() {
        for &v in e {
            if v as usize >= n {
                return Err(SizingError::BadEdge {
                    edge: k,
                    vertex: v,
                    points: n,
                });
            }
            start[v as usize + 1] += 1;
        }
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut nbr = vec![0u32; start[n]];
    for &[a, b] in edges {
        nbr[fill[a as usize]] = b;
        fill[a as usize] += 1;
        nbr[fill[b as usize]] = a;
        fill[b as usize] += 1;
    }

    let mut heap: BinaryHeap<Item> = values
        .iter()
        .enumerate()
        .filter(|(_, h)| h.is_finite())
        .map(|(i, &h)| Item(h, i as u32))
        .collect();
    let mut done = vec![false; n];
    let mut lowered = vec![false; n];
    while let Some(Item(h, i)) = heap.pop() {
        let iu = i as usize;
        if done[iu] || h > values[iu] {
            continue;
        }
        done[iu] = true;
        for &j in &nbr[start[iu]..start[iu + 1]] {
            let ju = j as usize;
            if done[ju] {
                continue;
            }
            let cand = h + g * (points[iu] - points[ju]).length();
            if cand < values[ju] {
                values[ju] = cand;
                lowered[ju] = true;
                heap.push(Item(cand, j));
            }
        }
    }
    Ok(lowered.iter().filter(|&&l| l).count())
}

/// The distinct edges of the live finite tetrahedra of `mesh`, as sorted
/// vertex pairs, sorted.
pub fn mesh_edges(mesh: &TetMesh) -> Vec<[u32; 2]> {
    let mut edges = Vec::with_capacity(mesh.num_live_tets() * 6);
    for t in mesh.finite_tets() {
        let v = mesh.tet(t);
        for a in 0..4 {
            for b in a + 1..4 {
                let (x, y) = (v[a].0, v[b].0);
                edges.push([x.min(y), x.max(y)]);
            }
        }
    }
    edges.sort_unstable();
    edges.dedup();
    edges
}

/// [`limit_gradation`] along the edges of `mesh` (see [`mesh_edges`]).
pub fn limit_gradation_on_mesh(mesh: &TetMesh, values: &mut [f64], g: f64) -> Result<usize, SizingError> {
    limit_gradation(mesh.points(), &mesh_edges(mesh), values, g)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: usize) -> (Vec<DVec3>, Vec<[u32; 2]>) {
        let id = |i: usize, j: usize, k: usize| (i + n * (j + n * k)) as u32;
        let mut pts = Vec::new();
        let mut edges = Vec::new();
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    // Slightly jittered lattice, deterministic.
                    let h = ((i * 7 + j * 13 + k * 29) % 17) as f64 / 170.0;
                    pts.push(DVec3::new(i as f64 + h, j as f64 - h, k as f64 + 0.5 * h));
                    if i + 1 < n {
                        edges.push([id(i, j, k), id(i + 1, j, k)]);
                    }
                    if j + 1 < n {
                        edges.push([id(i, j, k), id(i, j + 1, k)]);
                    }
                    if k + 1 < n {
                        edges.push([id(i, j, k), id(i, j, k + 1)]);
                    }
                    if i + 1 < n && j + 1 < n {
                        edges.push([id(i, j, k), id(i + 1, j + 1, k)]);
                    }
                }
            }
        }
        (pts, edges)
    }

    fn satisfied(pts: &[DVec3], edges: &[[u32; 2]], h: &[f64], g: f64) -> bool {
        edges.iter().all(|&[a, b]| {
            let (a, b) = (a as usize, b as usize);
            (h[a] - h[b]).abs() <= g * (pts[a] - pts[b]).length() * (1.0 + 1e-12) + 1e-15
        })
    }

    #[test]
    fn bound_holds_values_only_drop_and_pass_is_idempotent() {
        let (pts, edges) = grid(7);
        let mut s = 12345u64;
        let input: Vec<f64> = (0..pts.len())
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                0.01 + (s % 1000) as f64 / 100.0
            })
            .collect();
        for g in [0.0, 0.1, 0.5, 2.0] {
            let mut h = input.clone();
            let lowered = limit_gradation(&pts, &edges, &mut h, g).unwrap();
            assert!(lowered > 0);
            assert!(satisfied(&pts, &edges, &h, g), "g = {g}");
            assert!(h.iter().zip(&input).all(|(a, b)| a <= b));
            // The global minimum is untouched.
            let m = input.iter().cloned().fold(f64::INFINITY, f64::min);
            assert_eq!(h.iter().cloned().fold(f64::INFINITY, f64::min), m);
            let once = h.clone();
            assert_eq!(limit_gradation(&pts, &edges, &mut h, g).unwrap(), 0);
            assert_eq!(h, once);
        }
        // g = 0 on a connected graph: everything becomes the minimum.
        let mut h = input.clone();
        limit_gradation(&pts, &edges, &mut h, 0.0).unwrap();
        let m = input.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(h.iter().all(|&x| x == m));
    }

    #[test]
    fn already_graded_values_are_kept_and_unknowns_filled() {
        let (pts, edges) = grid(4);
        // 0.5-Lipschitz in space, so fine on every edge with g = 0.5.
        let f = |p: DVec3| 1.0 + 0.5 * (p - DVec3::splat(1.5)).length();
        let mut h: Vec<f64> = pts.iter().map(|&p| f(p)).collect();
        let keep = h.clone();
        assert_eq!(limit_gradation(&pts, &edges, &mut h, 0.5).unwrap(), 0);
        assert_eq!(h, keep);
        // Unknown (+inf) values take the propagated size.
        h[0] = f64::INFINITY;
        h[5] = f64::INFINITY;
        limit_gradation(&pts, &edges, &mut h, 0.5).unwrap();
        assert!(h.iter().all(|x| x.is_finite()));
        assert!(satisfied(&pts, &edges, &h, 0.5));
    }

    #[test]
    fn bad_input_is_an_error() {
        let (pts, edges) = grid(2);
        let mut h = vec![1.0; pts.len()];
        assert_eq!(
            limit_gradation(&pts, &edges, &mut h, -1.0),
            Err(SizingError::BadGradation(-1.0))
        );
        assert!(matches!(
            limit_gradation(&pts, &[[0, 99]], &mut h, 1.0),
            Err(SizingError::BadEdge {
                edge: 0,
                vertex: 99,
                ..
            })
        ));
        assert!(matches!(
            limit_gradation(&pts, &edges, &mut h[1..], 1.0),
            Err(SizingError::ValueCount { .. })
        ));
        h[3] = f64::NAN;
        assert!(matches!(
            limit_gradation(&pts, &edges, &mut h, 1.0),
            Err(SizingError::BadValue { vertex: 3, .. })
        ));
    }
}
