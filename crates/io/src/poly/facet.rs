//! Triangulation of one planar facet of a piecewise linear complex on its own corners (no new
//! points): planarity, simplicity and nesting checks, then ear clipping (Eberly 2002,
//! "Triangulation by ear clipping") of each piece of the facet, its inner boundaries joined to
//! the outer one by bridge edges. Every sign is a floating-point orientation certified by
//! Shewchuk's `orient2d` error bound; an uncertain sign counts as degenerate, so near-degenerate
//! input is refused rather than folded.

use glam::{DVec2, DVec3};

use super::PLANARITY_TOLERANCE;

/// Why a facet cannot be triangulated: the polygon at fault (0-based) and the defect.
#[derive(Debug)]
pub(crate) struct Defect {
    pub polygon: Option<usize>,
    pub unsupported: bool,
    pub what: String,
}

fn defect(polygon: usize, what: String) -> Defect {
    Defect {
        polygon: Some(polygon),
        unsupported: false,
        what,
    }
}

/// Sign of the orientation of `a b c` (1 counter-clockwise), or 0 when it is zero or too close to
/// zero for the floating-point result to be sure of it (Shewchuk's `orient2d` error bound).
fn orient(a: DVec2, b: DVec2, c: DVec2) -> i32 {
    let l = (a.x - c.x) * (b.y - c.y);
    let r = (a.y - c.y) * (b.x - c.x);
    let bound = (3.0 + 16.0 * f64::EPSILON / 2.0) * (f64::EPSILON / 2.0) * (l.abs() + r.abs());
    let det = l - r;
    if det > bound {
        1
    } else if det < -bound {
        -1
    } else {
        0
    }
}

/// Whether `p` lies in the bounding box of `a b`.
fn in_box(a: DVec2, b: DVec2, p: DVec2) -> bool {
    a.min(b).cmple(p).all() && p.cmple(a.max(b)).all()
}

/// Whether the closed segments `a b` and `c d` meet (an uncertain sign counts as touching).
fn touch(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let (o1, o2, o3, o4) = (orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b));
    (o1 * o2 < 0 && o3 * o4 < 0)
        || (o1 == 0 && in_box(a, b, c))
        || (o2 == 0 && in_box(a, b, d))
        || (o3 == 0 && in_box(c, d, a))
        || (o4 == 0 && in_box(c, d, b))
}

/// Whether `p` is strictly inside the ring `r` of points `q` (crossing parity; `p` off the ring).
fn inside(q: &[DVec2], r: &[usize], p: DVec2) -> bool {
    let mut odd = false;
    for (i, &a) in r.iter().enumerate() {
        let (a, b) = (q[a], q[r[(i + 1) % r.len()]]);
        if (a.y > p.y) != (b.y > p.y) && orient(a, b, p) == if b.y > a.y { 1 } else { -1 } {
            odd = !odd;
        }
    }
    odd
}

/// Twice the signed area of a ring.
fn area2(q: &[DVec2], r: &[usize]) -> f64 {
    let o = q[r[0]];
    (1..r.len().saturating_sub(1))
        .map(|i| (q[r[i]] - o).perp_dot(q[r[i + 1]] - o))
        .sum()
}

/// Triangulates a facet whose polygons (0-based corner lists) are not all a lone triangle:
/// triangles on the facet's corners, turning like its outermost polygons. `base` numbers
/// vertices in messages.
pub(crate) fn triangulate(
    points: &[DVec3],
    polys: &[&[u32]],
    holes: &[DVec3],
    base: i64,
) -> Result<Vec<[u32; 3]>, Defect> {
    for (j, c) in polys.iter().enumerate() {
        if c.len() < 3 {
            return Err(Defect {
                polygon: Some(j),
                unsupported: true,
                what: format!(
                    "polygon {} has {} corner(s): points and segments inside a facet are not read",
                    j + 1,
                    c.len()
                ),
            });
        }
    }
    let mut used: Vec<(u32, usize)> = polys
        .iter()
        .enumerate()
        .flat_map(|(j, c)| c.iter().map(move |&v| (v, j)))
        .collect();
    used.sort_unstable();
    if let Some(w) = used.windows(2).find(|w| w[0].0 == w[1].0) {
        let v = w[0].0 as i64 + base;
        return Err(if w[0].1 == w[1].1 {
            defect(w[0].1, format!("polygon {} repeats vertex {v}", w[0].1 + 1))
        } else {
            Defect {
                polygon: Some(w[1].1),
                unsupported: true,
                what: format!("polygons {} and {} share vertex {v}", w[0].1 + 1, w[1].1 + 1),
            }
        });
    }

    // The plane: the Newell normal of the largest polygon, through its centroid.
    let p = |v: u32| points[v as usize];
    let newell = |c: &[u32]| -> DVec3 {
        let o = p(c[0]);
        (1..c.len() - 1)
            .map(|i| (p(c[i]) - o).cross(p(c[i + 1]) - o))
            .sum()
    };
    let (big, normal) = polys
        .iter()
        .enumerate()
        .map(|(j, c)| (j, newell(c)))
        .max_by(|a, b| a.1.length().total_cmp(&b.1.length()))
        .unwrap_or((0, DVec3::ZERO));
    let all = || polys.iter().flat_map(|c| c.iter().map(|&v| p(v)));
    let (lo, hi) = all().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), x| {
        (lo.min(x), hi.max(x))
    });
    let diam = (hi - lo).length();
    let tiny = 1e-14 * diam * diam;
    if !(normal.is_finite() && diam.is_finite() && normal.length() > tiny) {
        return Err(defect(
            big,
            format!(
                "polygon {} has zero area (degenerate or self-intersecting)",
                big + 1
            ),
        ));
    }
    let normal = normal.normalize();
    let centre = polys[big].iter().map(|&v| p(v)).sum::<DVec3>() / polys[big].len() as f64;
    let tol = PLANARITY_TOLERANCE * diam;
    let off = |v: u32| normal.dot(p(v) - centre).abs();
    let worst = polys
        .iter()
        .enumerate()
        .flat_map(|(j, c)| c.iter().map(move |&v| (j, v)))
        .max_by(|x, y| off(x.1).total_cmp(&off(y.1)));
    if let Some((j, v)) = worst.filter(|&(_, v)| off(v) > tol) {
        let (d, v) = (off(v), v as i64 + base);
        return Err(defect(
            j,
            format!("polygon {} is not planar: vertex {v} lies {d:.3e} off the facet's plane (tolerance {tol:.3e})", j + 1),
        ));
    }

    // Project on the coordinate plane most normal to the facet, keeping right-handedness.
    let m = normal.abs();
    let k = if m.x >= m.y && m.x >= m.z {
        0
    } else if m.y >= m.z {
        1
    } else {
        2
    };
    let (a, b) = ((k + 1) % 3, (k + 2) % 3);
    let flat = |x: DVec3| DVec2::new(x[a], x[b]);
    let ids: Vec<u32> = polys.iter().flat_map(|c| c.iter().copied()).collect();
    let q: Vec<DVec2> = ids.iter().map(|&v| flat(p(v))).collect();
    let mut rings: Vec<Vec<usize>> = Vec::with_capacity(polys.len());
    let mut at = 0;
    for c in polys {
        rings.push((at..at + c.len()).collect());
        at += c.len();
    }
    let areas: Vec<f64> = rings.iter().map(|r| area2(&q, r)).collect();
    if let Some(j) = areas.iter().position(|s| !s.is_finite() || s.abs() <= tiny) {
        return Err(defect(
            j,
            format!(
                "polygon {} has zero area (degenerate or self-intersecting)",
                j + 1
            ),
        ));
    }
    check_edges(&q, &rings, |j, v| ids[rings[j][v]] as i64 + base)?;

    // Nesting: each polygon's parent is the smallest polygon around it.
    let parent: Vec<Option<usize>> = (0..rings.len())
        .map(|j| {
            (0..rings.len())
                .filter(|&i| i != j && inside(&q, &rings[i], q[rings[j][0]]))
                .min_by(|&x, &y| areas[x].abs().total_cmp(&areas[y].abs()))
        })
        .collect();
    let root = |mut j: usize| {
        for _ in 0..rings.len() {
            match parent[j] {
                Some(i) => j = i,
                None => break,
            }
        }
        j
    };
    let mut out = Vec::new();
    for j in 0..rings.len() {
        let children: Vec<usize> = (0..rings.len()).filter(|&i| parent[i] == Some(j)).collect();
        let holed = holes
            .iter()
            .map(|&h| flat(h))
            .any(|h| inside(&q, &rings[j], h) && !children.iter().any(|&c| inside(&q, &rings[c], h)));
        if holed {
            continue;
        }
        let ccw = |i: usize, want: bool| -> Vec<usize> {
            let mut r = rings[i].clone();
            if (areas[i] > 0.0) != want {
                r.reverse();
            }
            r
        };
        let inner: Vec<Vec<usize>> = children.iter().map(|&c| ccw(c, false)).collect();
        let tris = ear_clip(&q, ccw(j, true), inner).ok_or_else(|| {
            defect(
                j,
                format!("polygon {} cannot be triangulated (nearly degenerate)", j + 1),
            )
        })?;
        let flip = areas[root(j)] < 0.0;
        out.extend(tris.into_iter().map(|[x, y, z]| {
            if flip {
                [ids[x], ids[z], ids[y]]
            } else {
                [ids[x], ids[y], ids[z]]
            }
        }));
    }
    Ok(out)
}

/// Checks that each ring is simple and that no two rings meet; `name(ring, corner)` numbers a
/// corner's vertex in messages. Edges are swept in order of their smallest x.
fn check_edges(q: &[DVec2], rings: &[Vec<usize>], name: impl Fn(usize, usize) -> i64) -> Result<(), Defect> {
    let mut edges: Vec<(f64, f64, usize, usize)> = Vec::new();
    for (j, r) in rings.iter().enumerate() {
        for e in 0..r.len() {
            let (a, b) = (q[r[e]], q[r[(e + 1) % r.len()]]);
            edges.push((a.x.min(b.x), a.x.max(b.x), j, e));
        }
    }
    edges.sort_by(|x, y| x.0.total_cmp(&y.0));
    let ends = |j: usize, e: usize| {
        let r = &rings[j];
        (q[r[e]], q[r[(e + 1) % r.len()]])
    };
    for (s, &(_, hi, j1, e1)) in edges.iter().enumerate() {
        for &(lo, _, j2, e2) in edges.get(s + 1..).unwrap_or_default() {
            if lo > hi {
                break;
            }
            let ((a, b), (c, d)) = (ends(j1, e1), ends(j2, e2));
            let n = rings[j1].len();
            let bad = if j1 != j2 {
                touch(a, b, c, d)
            } else if (e1 + 1) % n == e2 {
                orient(a, b, d) == 0 && (a - b).dot(d - b) > 0.0
            } else if (e2 + 1) % n == e1 {
                orient(c, d, b) == 0 && (c - d).dot(b - d) > 0.0
            } else {
                touch(a, b, c, d)
            };
            if !bad {
                continue;
            }
            let edge = |j: usize, e: usize| format!("{}-{}", name(j, e), name(j, (e + 1) % rings[j].len()));
            return Err(if j1 == j2 {
                defect(
                    j1,
                    format!(
                        "polygon {} intersects itself (edges {} and {})",
                        j1 + 1,
                        edge(j1, e1),
                        edge(j2, e2)
                    ),
                )
            } else {
                Defect {
                    polygon: Some(j1.max(j2)),
                    unsupported: true,
                    what: format!(
                        "polygons {} and {} touch or cross (edges {} and {}); only disjoint or nested polygons are read",
                        j1.min(j2) + 1,
                        j1.max(j2) + 1,
                        edge(j1, e1),
                        edge(j2, e2)
                    ),
                }
            });
        }
    }
    Ok(())
}

/// Whether direction `p - v` points into the interior angle at `v` between `u` and `w` (the
/// interior on the left of `u v w`), strictly.
fn in_cone(u: DVec2, v: DVec2, w: DVec2, p: DVec2) -> bool {
    if orient(u, v, w) > 0 {
        orient(u, v, p) > 0 && orient(v, w, p) > 0
    } else {
        orient(u, v, p) > 0 || orient(v, w, p) > 0
    }
}

/// Triangulates a counter-clockwise ring with clockwise holes inside it: each hole is joined to
/// the ring by a bridge from a vertex to a visible ring vertex (rightmost holes first), then ears
/// are clipped. `None` when no bridge or ear is found (near-degenerate input).
fn ear_clip(q: &[DVec2], mut ring: Vec<usize>, mut holes: Vec<Vec<usize>>) -> Option<Vec<[usize; 3]>> {
    let max_x = |h: &Vec<usize>| h.iter().map(|&v| q[v].x).fold(f64::NEG_INFINITY, f64::max);
    holes.sort_by(|x, y| max_x(y).total_cmp(&max_x(x)));
    for h in 0..holes.len() {
        bridge(q, &mut ring, &holes[h], holes.get(h + 1..).unwrap_or_default())?;
    }
    clip(q, &ring)
}

/// Splices `hole` into `ring` through a bridge that crosses no edge of the ring, the hole or the
/// holes still `waiting`.
fn bridge(q: &[DVec2], ring: &mut Vec<usize>, hole: &[usize], waiting: &[Vec<usize>]) -> Option<()> {
    let edges = |r: &[usize]| {
        (0..r.len())
            .map(|i| (r[i], r[(i + 1) % r.len()]))
            .collect::<Vec<_>>()
    };
    let mut all = edges(ring);
    all.extend(edges(hole));
    for w in waiting {
        all.extend(edges(w));
    }
    let (n, h) = (ring.len(), hole.len());
    let mut starts: Vec<usize> = (0..h).collect();
    starts.sort_by(|&i, &j| q[hole[j]].x.total_cmp(&q[hole[i]].x));
    for m in starts {
        let (mv, mp) = (hole[m], q[hole[m]]);
        let (hp, hn) = (q[hole[(m + h - 1) % h]], q[hole[(m + 1) % h]]);
        let mut cands: Vec<usize> = (0..n).collect();
        cands.sort_by(|&i, &j| {
            q[ring[i]]
                .distance_squared(mp)
                .total_cmp(&q[ring[j]].distance_squared(mp))
        });
        for k in cands {
            let (v, vp) = (ring[k], q[ring[k]]);
            let (u, w) = (q[ring[(k + n - 1) % n]], q[ring[(k + 1) % n]]);
            if !in_cone(u, vp, w, mp) || !in_cone(hp, mp, hn, vp) {
                continue;
            }
            let blocked = all
                .iter()
                .any(|&(x, y)| x != v && y != v && x != mv && y != mv && touch(vp, mp, q[x], q[y]));
            if blocked {
                continue;
            }
            let mut splice: Vec<usize> = (0..=h).map(|i| hole[(m + i) % h]).collect();
            splice.push(v);
            ring.splice(k + 1..k + 1, splice);
            return Some(());
        }
    }
    None
}

/// Ear clipping of a weakly simple counter-clockwise ring (bridges repeat vertices): an ear is a
/// strictly convex corner whose closed triangle holds no other vertex of the ring.
fn clip(q: &[DVec2], ring: &[usize]) -> Option<Vec<[usize; 3]>> {
    let n = ring.len();
    let mut prev: Vec<usize> = (0..n).map(|i| (i + n - 1) % n).collect();
    let mut next: Vec<usize> = (0..n).map(|i| (i + 1) % n).collect();
    let mut out = Vec::with_capacity(n.saturating_sub(2));
    let (mut left, mut i, mut misses) = (n, 0, 0);
    let ear = |next: &[usize], p: usize, i: usize, x: usize| {
        let (a, b, c) = (q[ring[p]], q[ring[i]], q[ring[x]]);
        if orient(a, b, c) <= 0 {
            return false;
        }
        let (lo, hi) = (a.min(b).min(c), a.max(b).max(c));
        let mut j = next[x];
        while j != p {
            let v = ring[j];
            let s = q[v];
            let corner = v == ring[p] || v == ring[i] || v == ring[x];
            if !corner
                && lo.cmple(s).all()
                && s.cmple(hi).all()
                && orient(a, b, s) >= 0
                && orient(b, c, s) >= 0
                && orient(c, a, s) >= 0
            {
                return false;
            }
            j = next[j];
        }
        true
    };
    while left > 3 {
        let (p, x) = (prev[i], next[i]);
        if ear(&next, p, i, x) {
            out.push([ring[p], ring[i], ring[x]]);
            (next[p], prev[x]) = (x, p);
            (left, i, misses) = (left - 1, p, 0);
        } else if misses >= left {
            return None;
        } else {
            (i, misses) = (x, misses + 1);
        }
    }
    let (p, x) = (prev[i], next[i]);
    (orient(q[ring[p]], q[ring[i]], q[ring[x]]) > 0).then(|| {
        out.push([ring[p], ring[i], ring[x]]);
        out
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Triangulates one facet given in the plane z = 0 (0-based corners).
    fn facet(pts: &[[f64; 2]], polys: &[&[u32]], holes: &[[f64; 2]]) -> Result<Vec<[u32; 3]>, Defect> {
        let points: Vec<DVec3> = pts.iter().map(|p| DVec3::new(p[0], p[1], 0.0)).collect();
        let holes: Vec<DVec3> = holes.iter().map(|h| DVec3::new(h[0], h[1], 1.0)).collect();
        triangulate(&points, polys, &holes, 0)
    }

    /// The triangles are counter-clockwise, their areas sum to `area`, and points spread over
    /// each of them (centroid, and towards each corner and edge) are `inside` the region.
    fn check_cover(pts: &[[f64; 2]], tris: &[[u32; 3]], area: f64, inside: impl Fn(DVec2) -> bool) {
        let p = |v: u32| DVec2::from_array(pts[v as usize]);
        let mut sum = 0.0;
        for &[a, b, c] in tris {
            let (a, b, c) = (p(a), p(b), p(c));
            let s = (b - a).perp_dot(c - a) / 2.0;
            assert!(s > 0.0, "{tris:?}: clockwise or flat triangle");
            sum += s;
            let g = (a + b + c) / 3.0;
            for x in [g, a, b, c, (a + b) / 2.0, (b + c) / 2.0, (c + a) / 2.0] {
                let y = g + (x - g) * 0.9;
                assert!(inside(y), "{tris:?}: {y} outside");
            }
        }
        assert!((sum - area).abs() < 1e-12, "area {sum} for {area}");
    }

    const L: [[f64; 2]; 6] = [
        [0.0, 0.0],
        [2.0, 0.0],
        [2.0, 1.0],
        [1.0, 1.0],
        [1.0, 2.0],
        [0.0, 2.0],
    ];

    fn in_l(p: DVec2) -> bool {
        p.cmpgt(DVec2::ZERO).all() && (p.x < 2.0 && p.y < 1.0 || p.x < 1.0 && p.y < 2.0)
    }

    #[test]
    fn l_shaped_hexagon_is_four_triangles_inside_it() {
        for start in 0..6u32 {
            let ring: Vec<u32> = (0..6).map(|i| (start + i) % 6).collect();
            let tris = facet(&L, &[&ring], &[]).unwrap();
            assert_eq!(tris.len(), 4, "start {start}");
            check_cover(&L, &tris, 3.0, in_l);
            // Clockwise input: clockwise output (the facet's own orientation is kept).
            let rev: Vec<u32> = ring.iter().rev().copied().collect();
            let tris: Vec<[u32; 3]> = facet(&L, &[&rev], &[])
                .unwrap()
                .iter()
                .map(|t| [t[0], t[2], t[1]])
                .collect();
            check_cover(&L, &tris, 3.0, in_l);
        }
    }

    #[test]
    fn collinear_corners_are_kept_without_slivers() {
        // The unit square with a midpoint on each side: 6 triangles on all 8 corners.
        let pts = [
            [0.0, 0.0],
            [0.5, 0.0],
            [1.0, 0.0],
            [1.0, 0.5],
            [1.0, 1.0],
            [0.5, 1.0],
            [0.0, 1.0],
            [0.0, 0.5],
        ];
        let tris = facet(&pts, &[&[0, 1, 2, 3, 4, 5, 6, 7]], &[]).unwrap();
        assert_eq!(tris.len(), 6);
        check_cover(&pts, &tris, 1.0, |p| {
            p.cmpgt(DVec2::ZERO).all() && p.cmplt(DVec2::ONE).all()
        });
    }

    const SQUARES: [[f64; 2]; 12] = [
        [0.0, 0.0],
        [4.0, 0.0],
        [4.0, 4.0],
        [0.0, 4.0],
        [1.0, 1.0],
        [2.0, 1.0],
        [2.0, 2.0],
        [1.0, 2.0],
        [2.5, 2.5],
        [3.5, 2.5],
        [3.5, 3.5],
        [2.5, 3.5],
    ];

    #[test]
    fn facet_holes_are_left_out() {
        let in_ring = |p: DVec2| p.cmpgt(DVec2::ZERO).all() && p.cmplt(DVec2::splat(4.0)).all();
        let in_sq =
            |p: DVec2, lo: f64| p.cmpge(DVec2::splat(lo)).all() && p.cmple(DVec2::splat(lo + 1.0)).all();
        // One hole, its polygon in either orientation, the outer one in either orientation.
        for inner in [[4, 5, 6, 7], [7, 6, 5, 4]] {
            let tris = facet(&SQUARES, &[&[0, 1, 2, 3], &inner], &[[1.5, 1.5]]).unwrap();
            assert_eq!(tris.len(), 8);
            check_cover(&SQUARES, &tris, 15.0, |p| in_ring(p) && !in_sq(p, 1.0));
            let cw = facet(&SQUARES, &[&[3, 2, 1, 0], &inner], &[[1.5, 1.5]]).unwrap();
            let cw: Vec<[u32; 3]> = cw.iter().map(|t| [t[0], t[2], t[1]]).collect();
            check_cover(&SQUARES, &cw, 15.0, |p| in_ring(p) && !in_sq(p, 1.0));
        }
        // Two holes.
        let polys: [&[u32]; 3] = [&[0, 1, 2, 3], &[4, 5, 6, 7], &[8, 9, 10, 11]];
        let tris = facet(&SQUARES, &polys, &[[1.5, 1.5], [3.0, 3.0]]).unwrap();
        assert_eq!(tris.len(), 14);
        check_cover(&SQUARES, &tris, 14.0, |p| {
            in_ring(p) && !in_sq(p, 1.0) && !in_sq(p, 2.5)
        });
        // No hole point: the inner polygons split the facet, which stays whole.
        let tris = facet(&SQUARES, &polys, &[[9.0, 9.0]]).unwrap();
        assert_eq!(tris.len(), 14 + 2 + 2);
        check_cover(&SQUARES, &tris, 16.0, in_ring);
        // A hole point in the outer piece removes it and keeps the islands.
        let tris = facet(&SQUARES, &polys, &[[0.5, 0.5]]).unwrap();
        assert_eq!(tris.len(), 4);
        check_cover(&SQUARES, &tris, 2.0, |p| in_sq(p, 1.0) || in_sq(p, 2.5));
    }

    fn xorshift(mut state: u64) -> impl FnMut() -> u64 {
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        }
    }

    /// Random simple polygons (random points untangled by 2-opt moves, fixed seed): `n - 2`
    /// triangles covering the polygon, none crossing its boundary.
    #[test]
    fn random_simple_polygons() {
        let mut rand = xorshift(0x9E37_79B9_7F4A_7C15);
        let proper = |a: DVec2, b: DVec2, c: DVec2, d: DVec2| {
            let o = |a: DVec2, b: DVec2, c: DVec2| (b - a).perp_dot(c - a);
            o(a, b, c) * o(a, b, d) < 0.0 && o(c, d, a) * o(c, d, b) < 0.0
        };
        for it in 0..500 {
            let n = 4 + (rand() % 30) as usize;
            let mut q: Vec<DVec2> = (0..n)
                .map(|_| DVec2::new((rand() % 100_000) as f64, (rand() % 100_000) as f64) / 1e4)
                .collect();
            let mut tangled = true;
            while tangled {
                tangled = false;
                'pairs: for i in 0..n {
                    for j in i + 2..n - (i == 0) as usize {
                        if proper(q[i], q[i + 1], q[j], q[(j + 1) % n]) {
                            q[i + 1..=j].reverse();
                            tangled = true;
                            break 'pairs;
                        }
                    }
                }
            }
            let pts: Vec<[f64; 2]> = q.iter().map(|p| p.to_array()).collect();
            let mut ring: Vec<u32> = (0..n as u32).collect();
            let area = (0..n).map(|i| q[i].perp_dot(q[(i + 1) % n])).sum::<f64>() / 2.0;
            if area < 0.0 {
                ring.reverse();
            }
            let tris = facet(&pts, &[&ring], &[]).unwrap();
            assert_eq!(tris.len(), n - 2, "polygon {it}");
            let sum: f64 = tris
                .iter()
                .map(|t| {
                    let [a, b, c] = t.map(|v| q[v as usize]);
                    for (x, y) in [(a, b), (b, c), (c, a)] {
                        assert!(
                            (0..n).all(|i| !proper(x, y, q[i], q[(i + 1) % n])),
                            "polygon {it}"
                        );
                    }
                    (b - a).perp_dot(c - a) / 2.0
                })
                .inspect(|&s| assert!(s > 0.0, "polygon {it}"))
                .sum();
            assert!(
                (sum - area.abs()).abs() < 1e-9 * area.abs(),
                "polygon {it}: {sum} for {area}"
            );
        }
    }

    /// Random star-shaped polygons (half on a grid, with collinear corners) with up to three
    /// star-shaped holes of either orientation, every other one with a hole point (its centre).
    #[test]
    fn random_polygons_with_holes() {
        let mut rand = xorshift(0x2545_F491_4F6C_DD1D);
        let mut star = |c: DVec2, r: f64, n: usize, snap: bool| -> Vec<DVec2> {
            (0..n)
                .map(|i| {
                    let t = (i as f64 + 0.3 * (rand() % 1000) as f64 / 1000.0) / n as f64;
                    let r = r * (0.3 + 0.7 * (rand() % 1000) as f64 / 1000.0);
                    let p = c + r * DVec2::from_angle(std::f64::consts::TAU * t);
                    if snap {
                        (p * 4.0).round() / 4.0
                    } else {
                        p
                    }
                })
                .collect()
        };
        let area = |r: &[DVec2]| {
            (0..r.len())
                .map(|i| r[i].perp_dot(r[(i + 1) % r.len()]))
                .sum::<f64>()
                / 2.0
        };
        let inside = |r: &[DVec2], p: DVec2| {
            let idx: Vec<usize> = (0..r.len()).collect();
            super::inside(r, &idx, p)
        };
        for it in 0..500 {
            let outer = star(DVec2::ZERO, 20.0, 8 + it % 40, it % 2 == 0);
            let centres: Vec<DVec2> = (0..it % 4)
                .map(|k| DVec2::new(3.0 * k as f64 - 3.0, (it % 3) as f64 - 1.0))
                .collect();
            let holes: Vec<Vec<DVec2>> = centres.iter().map(|&c| star(c, 1.2, 3 + it % 6, false)).collect();
            let removed: Vec<bool> = (0..holes.len()).map(|k| (k + it) % 2 == 0).collect();
            let points: Vec<[f64; 2]> = centres
                .iter()
                .zip(&removed)
                .filter(|h| *h.1)
                .map(|h| h.0.to_array())
                .collect();
            let all: Vec<&Vec<DVec2>> = std::iter::once(&outer).chain(&holes).collect();
            let pts: Vec<[f64; 2]> = all.iter().flat_map(|r| r.iter().map(|p| p.to_array())).collect();
            let mut rings: Vec<Vec<u32>> = Vec::new();
            let mut start = 0;
            for (k, r) in all.iter().enumerate() {
                let mut ring: Vec<u32> = (start..start + r.len() as u32).collect();
                if k % 2 == 1 {
                    ring.reverse();
                }
                start += r.len() as u32;
                rings.push(ring);
            }
            let polys: Vec<&[u32]> = rings.iter().map(Vec::as_slice).collect();
            let tris = facet(&pts, &polys, &points).unwrap();
            let kept: usize = holes
                .iter()
                .zip(&removed)
                .filter(|h| !h.1)
                .map(|h| h.0.len() - 2)
                .sum();
            assert_eq!(tris.len(), pts.len() + 2 * holes.len() - 2 + kept, "polygon {it}");
            let gone: Vec<&Vec<DVec2>> = holes.iter().zip(&removed).filter(|h| *h.1).map(|h| h.0).collect();
            let want = area(&outer).abs() - gone.iter().map(|h| area(h).abs()).sum::<f64>();
            let mut sum = 0.0;
            for t in &tris {
                let [a, b, c] = t.map(|v| DVec2::from_array(pts[v as usize]));
                let s = (b - a).perp_dot(c - a) / 2.0;
                assert!(s > 0.0, "polygon {it}");
                sum += s;
                let g = (a + b + c) / 3.0;
                assert!(
                    inside(&outer, g) && !gone.iter().any(|h| inside(h, g)),
                    "polygon {it}"
                );
            }
            assert!((sum - want).abs() < 1e-9 * want, "polygon {it}: {sum} for {want}");
        }
    }
}
