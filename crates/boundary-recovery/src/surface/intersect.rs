//! Self-intersection check: a uniform grid over triangle bounding boxes (the
//! broad phase, each candidate pair tested once, in the cell holding the
//! lower corner of the two boxes' overlap), then the exact tests of
//! [`super::exact`] chosen by how many vertices the pair shares.

use super::error::{SurfaceError, TrianglePlace};
use super::exact::{improper_contact_edge, improper_contact_one_vertex, tri_tri};
use glam::DVec3;

/// Bounding boxes of the triangles.
fn boxes(points: &[DVec3], triangles: &[[u32; 3]]) -> Vec<[DVec3; 2]> {
    triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| points[v as usize]);
            [a.min(b).min(c), a.max(b).max(c)]
        })
        .collect()
}

struct Grid {
    lo: DVec3,
    inv_h: f64,
    dims: [u64; 3],
}

impl Grid {
    #[inline]
    fn cell(&self, p: DVec3) -> [u64; 3] {
        let f = |x: f64, lo: f64, n: u64| (((x - lo) * self.inv_h).floor().max(0.0) as u64).min(n - 1);
        [
            f(p.x, self.lo.x, self.dims[0]),
            f(p.y, self.lo.y, self.dims[1]),
            f(p.z, self.lo.z, self.dims[2]),
        ]
    }

    #[inline]
    fn key(&self, c: [u64; 3]) -> u64 {
        c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2])
    }

    fn new(boxes: &[[DVec3; 2]], h: f64) -> Grid {
        let lo = boxes.iter().fold(DVec3::splat(f64::INFINITY), |m, b| m.min(b[0]));
        let hi = boxes
            .iter()
            .fold(DVec3::splat(f64::NEG_INFINITY), |m, b| m.max(b[1]));
        let ext = hi - lo;
        let dim = |e: f64| ((e / h).floor() as u64 + 1).clamp(1, 1 << 20);
        Grid {
            lo,
            inv_h: 1.0 / h,
            dims: [dim(ext.x), dim(ext.y), dim(ext.z)],
        }
    }

    fn entries(&self, b: &[DVec3; 2]) -> u64 {
        let (c0, c1) = (self.cell(b[0]), self.cell(b[1]));
        (0..3).map(|k| c1[k] - c0[k] + 1).product()
    }
}

/// Choose a grid whose cells are about one triangle across, coarsened until
/// the number of (cell, triangle) entries stays within a small multiple of
/// the triangle count.
fn make_grid(boxes: &[[DVec3; 2]]) -> Grid {
    let n = boxes.len() as f64;
    let mean = boxes.iter().map(|b| (b[1] - b[0]).max_element()).sum::<f64>() / n;
    let lo = boxes.iter().fold(DVec3::splat(f64::INFINITY), |m, b| m.min(b[0]));
    let hi = boxes
        .iter()
        .fold(DVec3::splat(f64::NEG_INFINITY), |m, b| m.max(b[1]));
    let diag = (hi - lo).max_element();
    let mut h = if mean > 0.0 { mean } else { diag.max(1.0) };
    h = h.max(diag / 4096.0);
    loop {
        let g = Grid::new(boxes, h);
        let total: u64 = boxes.iter().map(|b| g.entries(b)).sum();
        if total as f64 <= 16.0 * n || h >= diag {
            return g;
        }
        h *= 2.0;
    }
}

#[inline]
fn overlap(a: &[DVec3; 2], b: &[DVec3; 2]) -> bool {
    a[0].cmple(b[1]).all() && b[0].cmple(a[1]).all()
}

/// Do triangles `s` and `t` (non-degenerate, distinct vertex sets) meet
/// other than at the vertices they share?
fn pair_intersects(points: &[DVec3], s: &[u32; 3], t: &[u32; 3]) -> bool {
    let p = |v: u32| points[v as usize].as_ref();
    let shared: Vec<usize> = (0..3).filter(|&i| t.contains(&s[i])).collect();
    match shared.len() {
        0 => tri_tri([p(s[0]), p(s[1]), p(s[2])], [p(t[0]), p(t[1]), p(t[2])]),
        1 => {
            let i = shared[0];
            let v = s[i];
            let j = t.iter().position(|&w| w == v).expect("shared");
            improper_contact_one_vertex(
                p(v),
                p(s[(i + 1) % 3]),
                p(s[(i + 2) % 3]),
                p(t[(j + 1) % 3]),
                p(t[(j + 2) % 3]),
            )
        }
        _ => {
            // Shared edge (u, v) = (s[i], s[i+1]); the opposite vertices.
            let i = if shared == [0, 2] { 2 } else { shared[0] };
            let (u, v) = (s[i], s[(i + 1) % 3]);
            let a = s[(i + 2) % 3];
            let b = *t.iter().find(|&&w| w != u && w != v).expect("third vertex");
            improper_contact_edge(p(u), p(v), p(a), p(b))
        }
    }
}

/// Call `f(s, t)` with `s < t` once for every pair of triangles whose
/// closed bounding boxes overlap.
fn for_each_candidate(boxes: &[[DVec3; 2]], mut f: impl FnMut(u32, u32)) {
    if boxes.len() < 2 {
        return;
    }
    let grid = make_grid(boxes);
    let mut entries: Vec<(u64, u32)> = Vec::with_capacity(boxes.len() * 4);
    for (t, b) in boxes.iter().enumerate() {
        let (c0, c1) = (grid.cell(b[0]), grid.cell(b[1]));
        for z in c0[2]..=c1[2] {
            for y in c0[1]..=c1[1] {
                for x in c0[0]..=c1[0] {
                    entries.push((grid.key([x, y, z]), t as u32));
                }
            }
        }
    }
    entries.sort_unstable();
    let mut start = 0;
    while start < entries.len() {
        let key = entries[start].0;
        let mut end = start + 1;
        while end < entries.len() && entries[end].0 == key {
            end += 1;
        }
        let run = &entries[start..end];
        for (k, &(_, s)) in run.iter().enumerate() {
            let bs = &boxes[s as usize];
            for &(_, t) in &run[k + 1..] {
                let bt = &boxes[t as usize];
                // Test each pair once: in the cell of the overlap's low corner.
                if overlap(bs, bt) && grid.key(grid.cell(bs[0].max(bt[0]))) == key {
                    f(s.min(t), s.max(t));
                }
            }
        }
        start = end;
    }
}

/// Check that no two triangles meet except at shared vertices and edges.
/// Returns the lexicographically first intersecting pair as an error.
pub(super) fn check(points: &[DVec3], triangles: &[[u32; 3]], tri_shell: &[u32]) -> Result<(), SurfaceError> {
    let boxes = boxes(points, triangles);
    let mut worst: Option<(u32, u32)> = None;
    for_each_candidate(&boxes, |s, t| {
        if worst.is_some_and(|w| w <= (s, t)) {
            return;
        }
        if pair_intersects(points, &triangles[s as usize], &triangles[t as usize]) {
            worst = Some((s, t));
        }
    });
    let Some((s, t)) = worst else { return Ok(()) };
    let place = |t: u32| {
        let verts = triangles[t as usize];
        TrianglePlace {
            triangle: t as usize,
            verts,
            coords: verts.map(|v| points[v as usize].to_array()),
        }
    };
    let at = Box::new([place(s), place(t)]);
    let (first, second) = (s as usize, t as usize);
    let (ss, st) = (tri_shell[first], tri_shell[second]);
    Err(if ss == st {
        SurfaceError::SelfIntersection {
            shell: ss,
            first,
            second,
            at,
        }
    } else {
        SurfaceError::ShellsIntersect {
            first_shell: ss,
            second_shell: st,
            first,
            second,
            at,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tiny deterministic generator (SplitMix64) for the tests.
    fn rng(state: &mut u64) -> f64 {
        *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn random_boxes(n: usize, seed: u64, spread: f64) -> Vec<[DVec3; 2]> {
        let mut s = seed;
        (0..n)
            .map(|k| {
                let lo = DVec3::new(rng(&mut s), rng(&mut s), rng(&mut s));
                // A few long boxes, some flat (zero extent on an axis).
                let size = if k % 17 == 0 { 0.5 } else { spread };
                let mut ext = DVec3::new(rng(&mut s), rng(&mut s), rng(&mut s)) * size;
                if k % 5 == 0 {
                    ext.z = 0.0;
                }
                [lo, lo + ext]
            })
            .collect()
    }

    #[test]
    fn grid_candidates_are_exactly_the_overlapping_pairs() {
        for (seed, spread) in [(1, 0.05), (2, 0.01), (3, 0.2)] {
            let boxes = random_boxes(400, seed, spread);
            let mut got = Vec::new();
            for_each_candidate(&boxes, |s, t| got.push((s, t)));
            got.sort_unstable();
            let before = got.len();
            got.dedup();
            assert_eq!(before, got.len(), "a pair was reported twice");
            let mut want = Vec::new();
            for s in 0..boxes.len() {
                for t in s + 1..boxes.len() {
                    if overlap(&boxes[s], &boxes[t]) {
                        want.push((s as u32, t as u32));
                    }
                }
            }
            assert_eq!(got, want);
        }
    }

    #[test]
    fn grid_handles_identical_and_degenerate_boxes() {
        let b = [DVec3::ONE, DVec3::ONE];
        let mut n = 0;
        for_each_candidate(&[b, b, b], |_, _| n += 1);
        assert_eq!(n, 3);
        for_each_candidate(&[b], |_, _| n += 1);
        assert_eq!(n, 3);
    }
}
