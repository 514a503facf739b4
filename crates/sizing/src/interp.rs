//! Linear interpolation of sizes on a triangle or a segment, for the Steiner
//! points of boundary recovery (Du–Wang 2003 §2.1: a point inserted on an
//! input triangle or edge takes `H` from that triangle's vertex values), and
//! the closest point on a triangle (Ericson, *Real-Time Collision Detection*,
//! §5.1.5) used by the control space's outside clamp.

use glam::DVec3;

/// The point of triangle `[a, b, c]` closest to `p`, with its barycentric
/// coordinates `[u, v, w]` (non-negative, summing to 1). Degenerate triangles
/// are handled (the closest point on their edges is returned).
pub fn closest_point_on_triangle(p: DVec3, [a, b, c]: [DVec3; 3]) -> (DVec3, [f64; 3]) {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, [1.0, 0.0, 0.0]);
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, [0.0, 1.0, 0.0]);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let t = d1 / (d1 - d3);
        return (a + t * ab, [1.0 - t, t, 0.0]);
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, [0.0, 0.0, 1.0]);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let t = d2 / (d2 - d6);
        return (a + t * ac, [1.0 - t, 0.0, t]);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + t * (c - b), [0.0, 1.0 - t, t]);
    }
    let denom = va + vb + vc;
    if denom == 0.0 || !denom.is_finite() {
        // Degenerate triangle: the best of its three edges.
        let edge = |x: DVec3, y: DVec3| crate::field::closest_on_segment(p, x, y);
        let (q0, t0) = edge(a, b);
        let (q1, t1) = edge(b, c);
        let (q2, t2) = edge(c, a);
        let cands = [
            (q0, [1.0 - t0, t0, 0.0]),
            (q1, [0.0, 1.0 - t1, t1]),
            (q2, [t2, 0.0, 1.0 - t2]),
        ];
        return cands
            .into_iter()
            .min_by(|x, y| (x.0 - p).length_squared().total_cmp(&(y.0 - p).length_squared()))
            .expect("three candidates");
    }
    let v = vb / denom;
    let w = vc / denom;
    (a + ab * v + ac * w, [1.0 - v - w, v, w])
}

/// `H` at `p` (a Steiner point on an input triangle) interpolated linearly
/// from the vertex sizes `h` of triangle `tri`; `p` is first projected to the
/// closest point of the triangle, so the result is always within the range
/// of `h`.
pub fn interpolate_on_triangle(tri: [DVec3; 3], h: [f64; 3], p: DVec3) -> f64 {
    let (_, [u, v, w]) = closest_point_on_triangle(p, tri);
    let x = u * h[0] + v * h[1] + w * h[2];
    x.clamp(h[0].min(h[1]).min(h[2]), h[0].max(h[1]).max(h[2]))
}

/// `H` at `p` (a Steiner point on an input edge) interpolated linearly
/// between `ha` at `a` and `hb` at `b`, after projecting `p` onto the segment.
pub fn interpolate_on_segment(a: DVec3, b: DVec3, ha: f64, hb: f64, p: DVec3) -> f64 {
    let (_, t) = crate::field::closest_on_segment(p, a, b);
    ha + t * (hb - ha)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triangle_interpolation_reproduces_linear_functions() {
        let tri = [
            DVec3::new(0.1, 0.2, 0.3),
            DVec3::new(1.3, 0.1, 0.5),
            DVec3::new(0.4, 1.1, -0.2),
        ];
        let f = |p: DVec3| 0.3 + 0.2 * p.x - 0.1 * p.y + 0.05 * p.z;
        let h = tri.map(f);
        for (u, v) in [(0.2, 0.3), (0.0, 0.0), (1.0, 0.0), (0.5, 0.5), (0.1, 0.8)] {
            let p = tri[0] * (1.0 - u - v) + tri[1] * u + tri[2] * v;
            assert!((interpolate_on_triangle(tri, h, p) - f(p)).abs() < 1e-14);
            // Off the plane along the normal: the same value.
            let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize();
            assert!((interpolate_on_triangle(tri, h, p + 0.3 * n) - f(p)).abs() < 1e-14);
        }
        // Far outside: clamped to the range of the vertex values.
        let x = interpolate_on_triangle(tri, h, DVec3::new(50.0, 50.0, 0.0));
        assert!(x >= h.iter().cloned().fold(f64::INFINITY, f64::min));
        assert!(x <= h.iter().cloned().fold(0.0, f64::max));
    }

    #[test]
    fn closest_point_regions() {
        let tri = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let check = |p: DVec3, q: DVec3| {
            let (got, bary) = closest_point_on_triangle(p, tri);
            assert!((got - q).length() < 1e-15, "{p}: {got} vs {q}");
            let back = tri[0] * bary[0] + tri[1] * bary[1] + tri[2] * bary[2];
            assert!((back - q).length() < 1e-15);
            assert!(bary.iter().all(|&b| b >= 0.0));
        };
        check(DVec3::new(-1.0, -1.0, 2.0), DVec3::ZERO);
        check(DVec3::new(2.0, -0.5, 0.0), DVec3::X);
        check(DVec3::new(-0.5, 3.0, 0.0), DVec3::Y);
        check(DVec3::new(0.5, -1.0, 1.0), DVec3::new(0.5, 0.0, 0.0));
        check(DVec3::new(-1.0, 0.5, 1.0), DVec3::new(0.0, 0.5, 0.0));
        check(DVec3::new(1.0, 1.0, 0.0), DVec3::new(0.5, 0.5, 0.0));
        check(DVec3::new(0.2, 0.3, -4.0), DVec3::new(0.2, 0.3, 0.0));
        // A degenerate (collinear) triangle.
        let flat = [DVec3::ZERO, DVec3::X, DVec3::X * 2.0];
        let (q, _) = closest_point_on_triangle(DVec3::new(1.5, 1.0, 0.0), flat);
        assert!((q - DVec3::new(1.5, 0.0, 0.0)).length() < 1e-15);
    }

    #[test]
    fn segment_interpolation() {
        let (a, b) = (DVec3::ZERO, DVec3::new(2.0, 0.0, 0.0));
        assert!((interpolate_on_segment(a, b, 0.1, 0.3, DVec3::new(1.0, 5.0, 0.0)) - 0.2).abs() < 1e-15);
        assert_eq!(
            interpolate_on_segment(a, b, 0.1, 0.3, DVec3::new(-1.0, 0.0, 0.0)),
            0.1
        );
        assert_eq!(interpolate_on_segment(a, a, 0.1, 0.3, DVec3::ONE), 0.1);
    }
}
