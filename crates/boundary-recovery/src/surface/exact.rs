//! Exact triangle–triangle and segment–triangle intersection tests on closed
//! sets, built only from `orient3d` / `orient2d` (no constructed points).
//!
//! Method: two non-coplanar closed triangles intersect iff an edge of one
//! meets the other (the intersection segment on the planes' common line has
//! its end points on the triangles' boundaries); coplanar pieces are decided
//! in the coordinate projection in which the supporting triangle is
//! non-degenerate. Pairs that share mesh vertices are tested with
//! [`improper_contact_one_vertex`] and [`improper_contact_edge`], which accept
//! exactly the contact at the shared element.

use cvdt_predicates::{orient2d, Sign, P2, P3};

/// `cvdt_predicates::orient3d`, with an exact shortcut when `abc` lies in a
/// coordinate plane (`a[k] = b[k] = c[k]`, common on CAD surfaces): then the
/// normal is `n_k e_k`, `n_k` being the projected `orient2d`, and the sign is
/// `sign(n_k) · sign(p[k] - a[k])`, both exact. This avoids the slow exact
/// stage of the adaptive predicate on the many exactly coplanar quadruples.
#[inline]
pub fn orient3d(a: &P3, b: &P3, c: &P3, p: &P3) -> Sign {
    for k in 0..3 {
        if a[k] == b[k] && b[k] == c[k] {
            let n = orient2d(&proj(a, k), &proj(b, k), &proj(c, k));
            let d = if p[k] > a[k] {
                Sign::Positive
            } else if p[k] < a[k] {
                Sign::Negative
            } else {
                Sign::Zero
            };
            return Sign::of((n.as_i32() * d.as_i32()) as f64);
        }
    }
    cvdt_predicates::orient3d(a, b, c, p)
}

/// Exact collinearity (re-exported from `cvdt-predicates`).
pub use cvdt_predicates::collinear3d as collinear;

/// Drop coordinate `axis` (0 = x, 1 = y, 2 = z), keeping a right-handed pair
/// (yz, zx, xy) so that orient2d of the projection is the `axis` component of
/// the normal.
#[inline]
pub fn proj(p: &P3, axis: usize) -> P2 {
    match axis {
        0 => [p[1], p[2]],
        1 => [p[2], p[0]],
        _ => [p[0], p[1]],
    }
}

/// A projection axis in which triangle `abc` (non-degenerate) stays
/// non-degenerate, with the sign of its projected orientation.
fn good_axis(a: &P3, b: &P3, c: &P3) -> (usize, Sign) {
    for axis in [2, 0, 1] {
        let s = orient2d(&proj(a, axis), &proj(b, axis), &proj(c, axis));
        if !s.is_zero() {
            return (axis, s);
        }
    }
    // Degenerate triangles are rejected before any intersection test.
    (2, Sign::Zero)
}

/// Closed 2D segment–segment intersection.
fn seg_seg_2d(p: &P2, q: &P2, a: &P2, b: &P2) -> bool {
    let d1 = orient2d(a, b, p);
    let d2 = orient2d(a, b, q);
    let d3 = orient2d(p, q, a);
    let d4 = orient2d(p, q, b);
    if d1.is_zero() && d2.is_zero() {
        // Collinear: overlap of the coordinate intervals on both axes.
        return (0..2).all(|k| {
            let (lo1, hi1) = minmax(p[k], q[k]);
            let (lo2, hi2) = minmax(a[k], b[k]);
            lo1 <= hi2 && lo2 <= hi1
        });
    }
    // Not all collinear: the closed segments meet iff neither has both
    // end points strictly on one side of the other's line.
    !same_strict(d1, d2) && !same_strict(d3, d4)
}

#[inline]
fn same_strict(a: Sign, b: Sign) -> bool {
    a == b && !a.is_zero()
}

#[inline]
fn minmax(a: f64, b: f64) -> (f64, f64) {
    if a <= b {
        (a, b)
    } else {
        (b, a)
    }
}

/// Closed 2D point in triangle (`s` = orientation of `abc`, non-zero).
fn point_in_tri_2d(p: &P2, a: &P2, b: &P2, c: &P2, s: Sign) -> bool {
    let o = s.flip();
    orient2d(a, b, p) != o && orient2d(b, c, p) != o && orient2d(c, a, p) != o
}

/// Does `q` lie in the closed non-degenerate triangle `abc` (coplanar and
/// inside or on its boundary)?
pub fn point_on_tri(q: &P3, a: &P3, b: &P3, c: &P3) -> bool {
    if !orient3d(a, b, c, q).is_zero() {
        return false;
    }
    let (axis, s) = good_axis(a, b, c);
    !s.is_zero() && point_in_tri_2d(&proj(q, axis), &proj(a, axis), &proj(b, axis), &proj(c, axis), s)
}

/// Closed 2D segment–triangle intersection.
fn seg_tri_2d(p: &P2, q: &P2, a: &P2, b: &P2, c: &P2, s: Sign) -> bool {
    point_in_tri_2d(p, a, b, c, s)
        || seg_seg_2d(p, q, a, b)
        || seg_seg_2d(p, q, b, c)
        || seg_seg_2d(p, q, c, a)
}

/// Closed 2D triangle–triangle intersection.
fn tri_tri_2d(t: [&P2; 3], st: Sign, u: [&P2; 3], su: Sign) -> bool {
    for i in 0..3 {
        for j in 0..3 {
            if seg_seg_2d(t[i], t[(i + 1) % 3], u[j], u[(j + 1) % 3]) {
                return true;
            }
        }
    }
    point_in_tri_2d(t[0], u[0], u[1], u[2], su) || point_in_tri_2d(u[0], t[0], t[1], t[2], st)
}

/// Does the closed segment `pq` meet the closed non-degenerate triangle `abc`?
pub fn seg_tri(p: &P3, q: &P3, a: &P3, b: &P3, c: &P3) -> bool {
    let sp = orient3d(a, b, c, p);
    let sq = orient3d(a, b, c, q);
    if sp == sq && !sp.is_zero() {
        return false;
    }
    if sp.is_zero() || sq.is_zero() {
        let (axis, s) = good_axis(a, b, c);
        let (pa, pb, pc) = (proj(a, axis), proj(b, axis), proj(c, axis));
        return match (sp.is_zero(), sq.is_zero()) {
            (true, true) => seg_tri_2d(&proj(p, axis), &proj(q, axis), &pa, &pb, &pc, s),
            (true, false) => point_in_tri_2d(&proj(p, axis), &pa, &pb, &pc, s),
            _ => point_in_tri_2d(&proj(q, axis), &pa, &pb, &pc, s),
        };
    }
    // Strict straddle: the crossing point is in the closed triangle iff the
    // line pq is not strictly on opposite sides of two edges.
    let s1 = orient3d(p, q, a, b);
    let s2 = orient3d(p, q, b, c);
    let s3 = orient3d(p, q, c, a);
    let has_pos = s1.is_positive() || s2.is_positive() || s3.is_positive();
    let has_neg = s1.is_negative() || s2.is_negative() || s3.is_negative();
    !(has_pos && has_neg)
}

/// Do two closed non-degenerate triangles meet at all?
pub fn tri_tri(t: [&P3; 3], u: [&P3; 3]) -> bool {
    let su = [
        orient3d(t[0], t[1], t[2], u[0]),
        orient3d(t[0], t[1], t[2], u[1]),
        orient3d(t[0], t[1], t[2], u[2]),
    ];
    if su[0] == su[1] && su[1] == su[2] && !su[0].is_zero() {
        return false;
    }
    if su.iter().all(|s| s.is_zero()) {
        let (axis, st) = good_axis(t[0], t[1], t[2]);
        let pt = t.map(|p| proj(p, axis));
        let pu = u.map(|p| proj(p, axis));
        let uo = orient2d(&pu[0], &pu[1], &pu[2]);
        return tri_tri_2d([&pt[0], &pt[1], &pt[2]], st, [&pu[0], &pu[1], &pu[2]], uo);
    }
    let st = [
        orient3d(u[0], u[1], u[2], t[0]),
        orient3d(u[0], u[1], u[2], t[1]),
        orient3d(u[0], u[1], u[2], t[2]),
    ];
    if st[0] == st[1] && st[1] == st[2] && !st[0].is_zero() {
        return false;
    }
    (0..3).any(|i| {
        seg_tri(t[i], t[(i + 1) % 3], u[0], u[1], u[2]) || seg_tri(u[i], u[(i + 1) % 3], t[0], t[1], t[2])
    })
}

/// Triangles `(v, a, b)` and `(v, c, d)` share exactly the vertex `v`: do they
/// meet anywhere else? True iff an opposite edge meets the other triangle
/// (a ray from `v` inside both leaves one of them through its opposite edge
/// while still inside the other).
pub fn improper_contact_one_vertex(v: &P3, a: &P3, b: &P3, c: &P3, d: &P3) -> bool {
    seg_tri(a, b, v, c, d) || seg_tri(c, d, v, a, b)
}

/// Triangles `(u, v, a)` and `(v, u, b)` share exactly the edge `uv`: do they
/// meet outside it? Non-coplanar triangles meet only on the planes' common
/// line `uv`; coplanar ones overlap iff `a` and `b` lie on the same side of
/// `uv`.
pub fn improper_contact_edge(u: &P3, v: &P3, a: &P3, b: &P3) -> bool {
    if !orient3d(u, v, a, b).is_zero() {
        return false;
    }
    let (axis, _) = good_axis(u, v, a);
    let (pu, pv) = (proj(u, axis), proj(v, axis));
    let sa = orient2d(&pu, &pv, &proj(a, axis));
    let sb = orient2d(&pu, &pv, &proj(b, axis));
    // sb zero: b on the line uv, the triangles overlap along part of it.
    sa == sb || sb.is_zero()
}

#[cfg(test)]
mod tests {
    use super::*;

    const O: P3 = [0.0, 0.0, 0.0];
    const X: P3 = [1.0, 0.0, 0.0];
    const Y: P3 = [0.0, 1.0, 0.0];

    #[test]
    fn orient3d_shortcut_agrees() {
        let pts: Vec<P3> = (0..64)
            .map(|k| {
                [
                    (k % 4) as f64 * 0.3,
                    ((k / 4) % 4) as f64 * 0.7,
                    (k / 16) as f64 * 0.1,
                ]
            })
            .collect();
        for a in (0..64).step_by(5) {
            for b in (0..64).step_by(7) {
                for c in (0..64).step_by(3) {
                    for p in (0..64).step_by(11) {
                        let (a, b, c, p) = (&pts[a], &pts[b], &pts[c], &pts[p]);
                        assert_eq!(orient3d(a, b, c, p), cvdt_predicates::orient3d(a, b, c, p));
                    }
                }
            }
        }
    }

    #[test]
    fn crossing_and_separate_triangles() {
        let t = [&O, &X, &Y];
        assert!(tri_tri(
            t,
            [&[0.2, 0.2, -1.0], &[0.2, 0.2, 1.0], &[0.3, 0.3, 1.0]]
        ));
        assert!(!tri_tri(
            t,
            [&[0.2, 0.2, 0.5], &[0.2, 0.2, 1.0], &[0.3, 0.3, 1.0]]
        ));
        // Touching at a point on an edge counts.
        assert!(tri_tri(
            t,
            [&[0.5, 0.0, 0.0], &[0.5, 0.0, 1.0], &[0.5, -1.0, 1.0]]
        ));
        // Coplanar overlap and coplanar separation.
        assert!(tri_tri(t, [&[0.1, 0.1, 0.0], &[2.0, 0.1, 0.0], &[0.1, 2.0, 0.0]]));
        assert!(!tri_tri(
            t,
            [&[1.0, 1.0, 0.0], &[2.0, 1.0, 0.0], &[1.0, 2.0, 0.0]]
        ));
        // Coplanar, one inside the other.
        assert!(tri_tri(t, [&[0.1, 0.1, 0.0], &[0.2, 0.1, 0.0], &[0.1, 0.2, 0.0]]));
    }

    #[test]
    fn segments_2d() {
        assert!(seg_seg_2d(&[0.0, 0.0], &[1.0, 1.0], &[0.0, 1.0], &[1.0, 0.0]));
        assert!(!seg_seg_2d(&[0.0, 0.0], &[1.0, 0.0], &[2.0, 0.0], &[3.0, 0.0]));
        assert!(seg_seg_2d(&[0.0, 0.0], &[2.0, 0.0], &[2.0, 0.0], &[3.0, 0.0]));
        assert!(seg_seg_2d(&[0.0, 0.0], &[2.0, 0.0], &[1.0, 0.0], &[1.0, 5.0]));
        assert!(!seg_seg_2d(&[0.0, 0.0], &[2.0, 0.0], &[1.0, 0.5], &[1.0, 5.0]));
    }

    #[test]
    fn shared_vertex_and_edge() {
        // Fan neighbours meeting only at O.
        assert!(!improper_contact_one_vertex(
            &O,
            &X,
            &Y,
            &[-1.0, 0.0, 0.0],
            &[0.0, -1.0, 0.0]
        ));
        // Folded back onto each other (coplanar overlap).
        assert!(improper_contact_one_vertex(
            &O,
            &X,
            &Y,
            &[1.0, 0.5, 0.0],
            &[0.5, 1.0, 0.0]
        ));
        // Non-coplanar, crossing through the other.
        assert!(improper_contact_one_vertex(
            &O,
            &X,
            &Y,
            &[0.3, 0.3, 1.0],
            &[0.3, 0.3, -1.0]
        ));
        // Sharing a collinear ray along x.
        assert!(improper_contact_one_vertex(
            &O,
            &[2.0, 0.0, 0.0],
            &[0.0, 0.0, 1.0],
            &X,
            &Y
        ));
        // Edge neighbours: flat is fine, fold is not, bent is fine.
        assert!(!improper_contact_edge(&O, &X, &Y, &[0.5, -1.0, 0.0]));
        assert!(improper_contact_edge(&O, &X, &Y, &[0.5, 1.0, 0.0]));
        assert!(!improper_contact_edge(&O, &X, &Y, &[0.5, 1.0, 1.0]));
    }

    #[test]
    fn collinearity_is_exact() {
        assert!(collinear(&O, &[1.0, 2.0, 3.0], &[2.0, 4.0, 6.0]));
        assert!(!collinear(&O, &[1.0, 2.0, 3.0], &[2.0, 4.0, 6.000000000000001]));
    }

    /// Separating-axis reference for closed triangles with small integer
    /// coordinates (all products exact in f64): the two normals, the nine
    /// edge-edge cross products and the six in-plane edge normals.
    fn sat_intersect(t: [P3; 3], u: [P3; 3]) -> bool {
        use glam::DVec3;
        let t = t.map(DVec3::from_array);
        let u = u.map(DVec3::from_array);
        let edges = |p: [DVec3; 3]| [p[1] - p[0], p[2] - p[1], p[0] - p[2]];
        let (et, eu) = (edges(t), edges(u));
        let (nt, nu) = (et[0].cross(et[1]), eu[0].cross(eu[1]));
        let mut axes = vec![nt, nu];
        for a in et {
            for b in eu {
                axes.push(a.cross(b));
            }
            axes.push(nt.cross(a));
        }
        for b in eu {
            axes.push(nu.cross(b));
        }
        !axes.iter().filter(|a| **a != DVec3::ZERO).any(|a| {
            let pt = t.map(|p| p.dot(*a));
            let pu = u.map(|p| p.dot(*a));
            let (lt, ht) = (
                pt.iter().copied().fold(f64::INFINITY, f64::min),
                pt.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            );
            let (lu, hu) = (
                pu.iter().copied().fold(f64::INFINITY, f64::min),
                pu.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            );
            ht < lu || hu < lt
        })
    }

    #[test]
    fn tri_tri_matches_separating_axes_on_a_lattice() {
        let mut state = 12345u64;
        let mut next = || {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) % 4) as f64
        };
        let (mut hits, mut coplanar) = (0, 0);
        let mut tested = 0;
        while tested < 20000 {
            let mut tri = || {
                [
                    [next(), next(), next()],
                    [next(), next(), next()],
                    [next(), next(), next()],
                ]
            };
            let (t, u) = (tri(), tri());
            if collinear(&t[0], &t[1], &t[2]) || collinear(&u[0], &u[1], &u[2]) {
                continue;
            }
            tested += 1;
            let want = sat_intersect(t, u);
            let got = tri_tri([&t[0], &t[1], &t[2]], [&u[0], &u[1], &u[2]]);
            assert_eq!(got, want, "{t:?} {u:?}");
            // Symmetric, and invariant under vertex order.
            assert_eq!(tri_tri([&u[1], &u[2], &u[0]], [&t[2], &t[1], &t[0]]), want);
            hits += usize::from(want);
            coplanar += usize::from((0..3).all(|k| orient3d(&t[0], &t[1], &t[2], &u[k]).is_zero()));
        }
        assert!(hits > 1000 && coplanar > 50, "{hits} hits, {coplanar} coplanar");
    }

    /// Separating-axis reference for a closed segment and a closed triangle
    /// with small integer coordinates.
    fn sat_seg_tri(p: P3, q: P3, u: [P3; 3]) -> bool {
        use glam::DVec3;
        let (p, q) = (DVec3::from_array(p), DVec3::from_array(q));
        let u = u.map(DVec3::from_array);
        let s = q - p;
        let e = [u[1] - u[0], u[2] - u[1], u[0] - u[2]];
        let n = e[0].cross(e[1]);
        let mut axes = vec![n, n.cross(s)];
        for k in e {
            axes.push(s.cross(k));
            axes.push(n.cross(k));
        }
        !axes.iter().filter(|a| **a != DVec3::ZERO).any(|a| {
            let (x, y) = (p.dot(*a), q.dot(*a));
            let pu = u.map(|w| w.dot(*a));
            let (lu, hu) = (
                pu.iter().copied().fold(f64::INFINITY, f64::min),
                pu.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            );
            x.max(y) < lu || hu < x.min(y)
        })
    }

    #[test]
    fn seg_tri_and_shared_vertex_match_separating_axes() {
        let mut state = 777u64;
        let mut next = || {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) % 4) as f64
        };
        let (mut seg_hits, mut fan_hits, mut tested) = (0, 0, 0);
        while tested < 20000 {
            let mut pt = || [next(), next(), next()];
            let (v, a, b, c, d) = (pt(), pt(), pt(), pt(), pt());
            if collinear(&v, &a, &b) || collinear(&v, &c, &d) || a == b {
                continue;
            }
            tested += 1;
            let want = sat_seg_tri(a, b, [v, c, d]);
            assert_eq!(
                seg_tri(&a, &b, &v, &c, &d),
                want,
                "{a:?}-{b:?} vs {v:?} {c:?} {d:?}"
            );
            seg_hits += usize::from(want);
            // Fans sharing v (distinct other vertices): the ray argument
            // reduces them to two segment tests, checked here by SAT.
            if [a, b].iter().any(|p| *p == c || *p == d) {
                continue;
            }
            let want = want || sat_seg_tri(c, d, [v, a, b]);
            assert_eq!(improper_contact_one_vertex(&v, &a, &b, &c, &d), want);
            fan_hits += usize::from(want);
        }
        assert!(seg_hits > 1000 && fan_hits > 1000, "{seg_hits} {fan_hits}");
    }
}
