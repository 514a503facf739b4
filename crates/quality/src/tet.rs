//! Measures of one tetrahedron from its four corner points: the Du–Wang 2003
//! quality Q = 2√6 ρ / h_max (§5, eq. (14): ρ the inradius, h_max the longest
//! edge; Q = 1 for the regular tetrahedron), the six dihedral angles, the
//! signed volume and the radius ratio 3ρ/R.
//!
//! Everything here is floating point measurement, never a topological
//! decision. Every measure is independent of vertex order and orientation
//! except [`signed_volume`], whose sign flips with an odd permutation.
//! Degenerate input (coplanar, collinear or coincident corners) never gives
//! NaN: Q and the radius ratio are 0, and a dihedral angle at an edge whose
//! adjacent face has zero area is reported as 0.

use glam::DVec3;

/// 2√6: the factor that makes Q = 1 for the regular tetrahedron.
pub const Q_SCALE: f64 = 4.898_979_485_566_356;

/// Local vertex pairs of the six edges, in the order used by
/// [`dihedral_angles`] and [`edge_lengths`].
pub const EDGES: [[usize; 2]; 6] = [[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]];

/// For edge `k` of [`EDGES`], the two other local vertices: the faces
/// meeting at the edge are the faces opposite these vertices.
const EDGE_OPPOSITE: [[usize; 2]; 6] = [[2, 3], [1, 3], [1, 2], [0, 3], [0, 2], [0, 1]];

/// All measures of one tetrahedron, as computed by [`measure`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TetMeasures {
    /// Du–Wang quality 2√6 ρ / h_max, in [0, 1].
    pub q: f64,
    /// Signed volume (positive for the right-handed orientation of
    /// `cvdt-predicates`, i.e. `(b-a)·((c-a)×(d-a)) > 0`).
    pub volume: f64,
    /// Inradius ρ.
    pub inradius: f64,
    /// Circumradius R (`f64::INFINITY` for a flat tetrahedron).
    pub circumradius: f64,
    /// Longest edge h_max.
    pub longest_edge: f64,
    /// Radius ratio 3ρ/R, in [0, 1].
    pub radius_ratio: f64,
    /// Interior dihedral angles in radians at the edges of [`EDGES`].
    pub dihedral: [f64; 6],
}

impl TetMeasures {
    /// Smallest of the six dihedral angles, radians.
    pub fn min_dihedral(&self) -> f64 {
        self.dihedral.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// Largest of the six dihedral angles, radians.
    pub fn max_dihedral(&self) -> f64 {
        self.dihedral.iter().copied().fold(0.0, f64::max)
    }
}

/// Signed volume `(b-a)·((c-a)×(d-a)) / 6`.
pub fn signed_volume(p: &[DVec3; 4]) -> f64 {
    (p[1] - p[0]).dot((p[2] - p[0]).cross(p[3] - p[0])) / 6.0
}

/// Lengths of the six edges in the order of [`EDGES`].
pub fn edge_lengths(p: &[DVec3; 4]) -> [f64; 6] {
    EDGES.map(|[i, j]| p[i].distance(p[j]))
}

/// Longest edge h_max: the largest of [`edge_lengths`], bit for bit, with
/// one square root (the rounded square root is monotone).
pub fn longest_edge(p: &[DVec3; 4]) -> f64 {
    EDGES
        .iter()
        .map(|&[i, j]| p[i].distance_squared(p[j]))
        .fold(0.0, f64::max)
        .sqrt()
}

/// Outward-or-inward normals of the four faces (face `i` opposite vertex
/// `i`), each of length twice the face area. All four point the same way
/// relative to the tetrahedron (all outward for a positive tetrahedron).
#[inline]
fn face_normals(p: &[DVec3; 4]) -> [DVec3; 4] {
    // Face i = the other three vertices in an order that keeps orientation
    // consistent; with these, n_0 + n_1 + n_2 + n_3 = 0. Written out, not
    // through `[_; 4]::map`, whose closure the compiler left out of line in
    // the local stage's hot loops (16% of its instructions in the call).
    let n = |a: usize, b: usize, c: usize| (p[b] - p[a]).cross(p[c] - p[a]);
    [n(1, 2, 3), n(0, 3, 2), n(0, 1, 3), n(0, 2, 1)]
}

/// The lengths of the four [`face_normals`].
#[inline]
fn lengths(n: &[DVec3; 4]) -> [f64; 4] {
    [n[0].length(), n[1].length(), n[2].length(), n[3].length()]
}

/// Areas of the four faces (face `i` opposite vertex `i`).
pub fn face_areas(p: &[DVec3; 4]) -> [f64; 4] {
    face_normals(p).map(|n| 0.5 * n.length())
}

/// Inradius ρ = 3|V| / (total face area); 0 if every face is degenerate.
pub fn inradius(p: &[DVec3; 4]) -> f64 {
    inradius_from(p, &lengths(&face_normals(p)))
}

/// [`inradius`] from the lengths of the [`face_normals`].
#[inline]
fn inradius_from(p: &[DVec3; 4], normal_lengths: &[f64; 4]) -> f64 {
    // Summed left to right, as `Iterator::sum` did.
    let l = normal_lengths;
    let area = 0.5 * l[0] + 0.5 * l[1] + 0.5 * l[2] + 0.5 * l[3];
    if area > 0.0 {
        3.0 * signed_volume(p).abs() / area
    } else {
        0.0
    }
}

/// Circumcentre; `None` for a flat tetrahedron (zero volume in floating
/// point).
pub fn circumcentre(p: &[DVec3; 4]) -> Option<DVec3> {
    let a = p[1] - p[0];
    let b = p[2] - p[0];
    let c = p[3] - p[0];
    let det = a.dot(b.cross(c));
    if det == 0.0 {
        return None;
    }
    let num =
        a.length_squared() * b.cross(c) + b.length_squared() * c.cross(a) + c.length_squared() * a.cross(b);
    Some(p[0] + num / (2.0 * det))
}

/// Circumradius R; `f64::INFINITY` for a flat tetrahedron (zero volume).
pub fn circumradius(p: &[DVec3; 4]) -> f64 {
    circumcentre(p).map_or(f64::INFINITY, |c| (c - p[0]).length())
}

/// Du–Wang quality Q = 2√6 ρ / h_max: 1 for the regular tetrahedron, 0 for
/// a flat one.
pub fn quality(p: &[DVec3; 4]) -> f64 {
    let h = longest_edge(p);
    if h > 0.0 {
        Q_SCALE * inradius(p) / h
    } else {
        0.0
    }
}

/// Radius ratio 3ρ/R: 1 for the regular tetrahedron, 0 for a flat one.
pub fn radius_ratio(p: &[DVec3; 4]) -> f64 {
    let r = circumradius(p);
    if r.is_finite() && r > 0.0 {
        3.0 * inradius(p) / r
    } else {
        0.0
    }
}

/// The six interior dihedral angles in radians, at the edges of [`EDGES`]:
/// the angle between the two faces sharing the edge, in [0, π].
pub fn dihedral_angles(p: &[DVec3; 4]) -> [f64; 6] {
    let n = face_normals(p);
    EDGE_OPPOSITE.map(|[k, l]| {
        let (nk, nl) = (n[k], n[l]);
        let len = nk.length() * nl.length();
        if len > 0.0 {
            // Interior angle = π − angle between the (consistently oriented) normals.
            let cos = (-nk.dot(nl) / len).clamp(-1.0, 1.0);
            cos.acos()
        } else {
            0.0
        }
    })
}

/// The smallest and largest interior dihedral angles in radians, as
/// [`dihedral_angles`] gives them but with two `acos` instead of six (the
/// angle falls as its cosine rises).
pub fn dihedral_range(p: &[DVec3; 4]) -> (f64, f64) {
    let n = face_normals(p);
    dihedral_range_from(&n, &lengths(&n))
}

/// Q ([`quality`]) and the dihedral range ([`dihedral_range`]) together,
/// bit for bit the values of the two, from one computation of the face
/// normals and their lengths.
pub fn quality_and_dihedral_range(p: &[DVec3; 4]) -> (f64, f64, f64) {
    let n = face_normals(p);
    let len = lengths(&n);
    let h = longest_edge(p);
    let q = if h > 0.0 {
        Q_SCALE * inradius_from(p, &len) / h
    } else {
        0.0
    };
    let (lo, hi) = dihedral_range_from(&n, &len);
    (q, lo, hi)
}

/// [`dihedral_range`] from the [`face_normals`] and their lengths.
fn dihedral_range_from(n: &[DVec3; 4], normal_lengths: &[f64; 4]) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut degenerate = false;
    for [k, l] in EDGE_OPPOSITE {
        let (nk, nl) = (n[k], n[l]);
        let len = normal_lengths[k] * normal_lengths[l];
        if len > 0.0 {
            let cos = (-nk.dot(nl) / len).clamp(-1.0, 1.0);
            lo = lo.min(cos);
            hi = hi.max(cos);
        } else {
            degenerate = true;
        }
    }
    let min_angle = if degenerate || hi == f64::NEG_INFINITY {
        0.0
    } else {
        hi.acos()
    };
    let max_angle = if lo == f64::INFINITY { 0.0 } else { lo.acos() };
    (min_angle, max_angle)
}

/// All measures of one tetrahedron.
pub fn measure(p: &[DVec3; 4]) -> TetMeasures {
    let circumradius = circumradius(p);
    let inradius = inradius(p);
    let longest_edge = longest_edge(p);
    let q = if longest_edge > 0.0 {
        Q_SCALE * inradius / longest_edge
    } else {
        0.0
    };
    let radius_ratio = if circumradius.is_finite() && circumradius > 0.0 {
        3.0 * inradius / circumradius
    } else {
        0.0
    };
    TetMeasures {
        q,
        volume: signed_volume(p),
        inradius,
        circumradius,
        longest_edge,
        radius_ratio,
        dihedral: dihedral_angles(p),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shared-normal and one-root forms give the plain ones' values bit
    /// for bit: random, sliver, needle, flat and coincident tetrahedra.
    #[test]
    fn combined_measures_equal_the_separate_ones_bit_for_bit() {
        let mut s = 0x1234_5678_9abc_def0u64;
        let mut r = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut cases: Vec<[DVec3; 4]> = (0..20_000)
            .map(|_| std::array::from_fn(|_| DVec3::new(r(), r(), r())))
            .collect();
        for k in 0..2000 {
            let e = 10f64.powi(-(k % 16));
            let [a, b, c, d] = std::array::from_fn(|_| DVec3::new(r(), r(), r()));
            // Nearly flat (d lifted off the plane abc by e), needles, and
            // repeated corners.
            cases.push([a, b, c, (a + b + c) / 3.0 + (b - a).cross(c - a) * e]);
            cases.push([a, a + (b - a) * e, c, d]);
            cases.push([a, a, c, d]);
            cases.push([a, a, a, a]);
        }
        let bits = |x: f64| x.to_bits();
        for p in cases {
            let max_len = edge_lengths(&p).into_iter().fold(0.0, f64::max);
            assert_eq!(bits(longest_edge(&p)), bits(max_len), "{p:?}");
            let (q, lo, hi) = quality_and_dihedral_range(&p);
            let (lo2, hi2) = dihedral_range(&p);
            assert_eq!(
                (bits(q), bits(lo), bits(hi)),
                (bits(quality(&p)), bits(lo2), bits(hi2)),
                "{p:?}"
            );
            let area: f64 = face_areas(&p).iter().sum();
            let rho = if area > 0.0 {
                3.0 * signed_volume(&p).abs() / area
            } else {
                0.0
            };
            assert_eq!(bits(inradius(&p)), bits(rho), "{p:?}");
        }
    }

    #[test]
    fn circumcentre_is_equidistant_and_none_when_flat() {
        let p = [
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(0.2, 1.0, 0.0),
            DVec3::new(0.3, 0.1, 0.9),
        ];
        let c = circumcentre(&p).unwrap();
        let r = (p[0] - c).length();
        for q in p {
            assert!(((q - c).length() - r).abs() < 1e-12);
        }
        assert!((circumradius(&p) - r).abs() < 1e-15);
        let flat = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)];
        assert!(circumcentre(&flat).is_none());
        assert_eq!(circumradius(&flat), f64::INFINITY);
    }

    fn regular() -> [DVec3; 4] {
        // Alternate corners of the unit cube: edge √2.
        [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(1.0, 0.0, 1.0),
            DVec3::new(0.0, 1.0, 1.0),
        ]
    }

    /// Inradius through the incentre: I = Σ A_i p_i / Σ A_i (areas with
    /// Heron's formula from edge lengths), ρ = distance from I to each face
    /// plane. Shares no code with [`inradius`].
    fn inradius_by_incentre(p: &[DVec3; 4]) -> f64 {
        let heron = |a: DVec3, b: DVec3, c: DVec3| {
            let (x, y, z) = (a.distance(b), b.distance(c), c.distance(a));
            let s = 0.5 * (x + y + z);
            (s * (s - x) * (s - y) * (s - z)).max(0.0).sqrt()
        };
        let faces = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]];
        let areas: Vec<f64> = faces.iter().map(|f| heron(p[f[0]], p[f[1]], p[f[2]])).collect();
        let total: f64 = areas.iter().sum();
        let incentre = (0..4).map(|i| p[i] * areas[i]).sum::<DVec3>() / total;
        let dists: Vec<f64> = faces
            .iter()
            .map(|f| {
                let n = (p[f[1]] - p[f[0]]).cross(p[f[2]] - p[f[0]]).normalize();
                n.dot(incentre - p[f[0]]).abs()
            })
            .collect();
        for d in &dists {
            assert!((d - dists[0]).abs() <= 1e-12 * (1.0 + dists[0]), "{dists:?}");
        }
        dists[0]
    }

    fn q_by_incentre(p: &[DVec3; 4]) -> f64 {
        let h = (0..4)
            .flat_map(|i| (i + 1..4).map(move |j| (i, j)))
            .map(|(i, j)| (p[i] - p[j]).length())
            .fold(0.0, f64::max);
        2.0 * 6f64.sqrt() * inradius_by_incentre(p) / h
    }

    fn assert_close(a: f64, b: f64, tol: f64) {
        assert!((a - b).abs() <= tol, "{a} vs {b} (tol {tol})");
    }

    #[test]
    fn scale_constant_is_two_sqrt_six() {
        assert_close(Q_SCALE, 2.0 * 6f64.sqrt(), 1e-15);
    }

    #[test]
    fn regular_tet_has_q_one_and_dihedral_acos_third() {
        let m = measure(&regular());
        assert_close(m.q, 1.0, 1e-14);
        assert_close(m.radius_ratio, 1.0, 1e-14);
        // This corner order is left-handed: negative volume, same Q.
        assert_close(m.volume, -1.0 / 3.0, 1e-15);
        let want = (1.0f64 / 3.0).acos();
        for d in m.dihedral {
            assert_close(d, want, 1e-14);
        }
        // Inradius of a regular tet of edge a is a/(2√6); here a = √2.
        assert_close(m.inradius, 2f64.sqrt() / (2.0 * 6f64.sqrt()), 1e-15);
        // Circumradius a√6/4.
        assert_close(m.circumradius, 2f64.sqrt() * 6f64.sqrt() / 4.0, 1e-15);
    }

    #[test]
    fn right_corner_tet_by_hand() {
        // Corner of the unit cube: V = 1/6, faces 1/2, 1/2, 1/2, √3/2,
        // ρ = 3V/A = (1/2) / (3/2 + √3/2) = 1/(3+√3), h_max = √2.
        let p = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
        let rho = 1.0 / (3.0 + 3f64.sqrt());
        let m = measure(&p);
        assert_close(m.inradius, rho, 1e-15);
        assert_close(m.q, 2.0 * 6f64.sqrt() * rho / 2f64.sqrt(), 1e-15);
        // Dihedral angles: 90° at the three edges from the origin, acos(1/√3)
        // at the three edges of the slanted face.
        let right = std::f64::consts::FRAC_PI_2;
        let slant = (1.0 / 3f64.sqrt()).acos();
        let want = [right, right, right, slant, slant, slant];
        for (d, w) in m.dihedral.iter().zip(want) {
            assert_close(*d, w, 1e-14);
        }
        // Circumcentre (1/2,1/2,1/2): R = √3/2.
        assert_close(m.circumradius, 3f64.sqrt() / 2.0, 1e-15);
    }

    #[test]
    fn sliver_by_hand() {
        // The unit square's corners with two opposite ones lifted by ±e:
        // a sliver. a=(0,0,0), b=(1,0,e), c=(1,1,0), d=(0,1,e).
        let e = 0.01f64;
        let p = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, e),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(0.0, 1.0, e),
        ];
        // V = |(b-a)·((c-a)×(d-a))|/6: (c-a)×(d-a) = (e, -e, 1), dot
        // (1,0,e) = 2e, so V = e/3.
        let v = e / 3.0;
        // Faces: abc and acd have normal length |(1,0,e)×(1,1,0)| =
        // |(-e, e, 1)| = √(1+2e²); abd and bcd likewise by symmetry:
        // (b-a)×(d-a) = (1,0,e)×(0,1,e) = (-e,-e,1). Each area √(1+2e²)/2.
        let area = 4.0 * 0.5 * (1.0 + 2.0 * e * e).sqrt();
        let rho = 3.0 * v / area;
        // Longest edge: the diagonals ac (√2) and bd (√2): both √2.
        let q = 2.0 * 6f64.sqrt() * rho / 2f64.sqrt();
        let m = measure(&p);
        assert_close(m.volume.abs(), v, 1e-16);
        assert_close(m.q, q, 1e-14);
        assert!(m.q < 0.03, "a sliver has tiny Q: {}", m.q);
        // Slivers have no short edge: all edges are ≥ 1.
        assert!(edge_lengths(&p).iter().all(|&l| l >= 1.0));
        // Dihedral angles near π at the two diagonals (ac, bd), near 0 at
        // the four sides of the square.
        assert!(m.max_dihedral() > 3.0, "{:?}", m.dihedral);
        assert!(m.min_dihedral() < 0.5, "{:?}", m.dihedral);
        assert_close(m.q, q_by_incentre(&p), 1e-12);
    }

    #[test]
    fn needle_by_hand() {
        // Equilateral base of side 1 in z = 0, apex at height L above its
        // centroid: a needle when L ≫ 1.
        let l = 100.0f64;
        let s3 = 3f64.sqrt();
        let p = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.5, s3 / 2.0, 0.0),
            DVec3::new(0.5, s3 / 6.0, l),
        ];
        // Base area √3/4, V = √3 L / 12. Lateral face: base 1, slant height
        // √(L² + (inradius of base)²) = √(L² + 1/12), area half that.
        let base = s3 / 4.0;
        let v = s3 * l / 12.0;
        let lateral = 0.5 * (l * l + 1.0 / 12.0).sqrt();
        let rho = 3.0 * v / (base + 3.0 * lateral);
        // Longest edge: the lateral edges √(L² + 1/3).
        let h = (l * l + 1.0 / 3.0).sqrt();
        let q = 2.0 * 6f64.sqrt() * rho / h;
        let m = measure(&p);
        assert_close(m.q, q, 1e-14);
        assert!(m.q < 0.05, "a needle has tiny Q: {}", m.q);
        assert_close(m.longest_edge, h, 1e-12);
        assert_close(m.q, q_by_incentre(&p), 1e-12);
    }

    #[test]
    fn vertex_order_and_orientation_do_not_change_measures() {
        let p = [
            DVec3::new(0.1, 0.2, 0.3),
            DVec3::new(1.3, 0.1, -0.2),
            DVec3::new(0.4, 1.1, 0.5),
            DVec3::new(0.2, 0.3, 0.9),
        ];
        let base = measure(&p);
        // All 24 permutations (Heap's algorithm is overkill: nested loops).
        for a in 0..4 {
            for b in 0..4 {
                for c in 0..4 {
                    for d in 0..4 {
                        let idx = [a, b, c, d];
                        let mut seen = [false; 4];
                        idx.iter().for_each(|&i| seen[i] = true);
                        if !seen.iter().all(|&s| s) {
                            continue;
                        }
                        let q = idx.map(|i| p[i]);
                        let m = measure(&q);
                        assert_close(m.q, base.q, 1e-14);
                        assert_close(m.radius_ratio, base.radius_ratio, 1e-13);
                        assert_close(m.volume.abs(), base.volume.abs(), 1e-15);
                        let mut d1 = m.dihedral;
                        let mut d0 = base.dihedral;
                        d1.sort_by(f64::total_cmp);
                        d0.sort_by(f64::total_cmp);
                        for (x, y) in d1.iter().zip(d0) {
                            assert_close(*x, y, 1e-13);
                        }
                    }
                }
            }
        }
        // An odd permutation flips the sign of the volume only.
        let swapped = [p[1], p[0], p[2], p[3]];
        assert_close(signed_volume(&swapped), -signed_volume(&p), 1e-15);
    }

    #[test]
    fn dihedral_angles_sum_rule_holds() {
        // For any tetrahedron, Σ over faces of area_i n_i = 0 gives no simple
        // angle sum, but the six angles always lie in (0, π) and the three
        // at each vertex sum to more than π (spherical triangle).
        let p = [
            DVec3::new(0.1, 0.2, 0.3),
            DVec3::new(1.3, 0.1, -0.2),
            DVec3::new(0.4, 1.1, 0.5),
            DVec3::new(0.2, 0.3, 0.9),
        ];
        let d = dihedral_angles(&p);
        assert!(d.iter().all(|&a| a > 0.0 && a < std::f64::consts::PI));
        for v in 0..4 {
            let sum: f64 = EDGES
                .iter()
                .zip(d)
                .filter(|(e, _)| e.contains(&v))
                .map(|(_, a)| a)
                .sum();
            assert!(sum > std::f64::consts::PI, "vertex {v}: {sum}");
        }
    }

    #[test]
    fn scaling_and_translation_do_not_change_q() {
        let p = [
            DVec3::new(0.1, 0.2, 0.3),
            DVec3::new(1.3, 0.1, -0.2),
            DVec3::new(0.4, 1.1, 0.5),
            DVec3::new(0.2, 0.3, 0.9),
        ];
        let base = measure(&p);
        for (s, t) in [
            (1e-3, DVec3::new(5.0, -2.0, 1.0)),
            (1e3, DVec3::new(-1e3, 2e3, 7.0)),
            (7.5, DVec3::ZERO),
        ] {
            let q = p.map(|x| x * s + t);
            let m = measure(&q);
            assert_close(m.q, base.q, 1e-12);
            assert_close(m.radius_ratio, base.radius_ratio, 1e-11);
            for (x, y) in m.dihedral.iter().zip(base.dihedral) {
                assert_close(*x, y, 1e-10);
            }
            assert_close(m.volume, base.volume * s * s * s, 1e-12 * s * s * s);
        }
    }

    #[test]
    fn q_agrees_with_incentre_formula_on_varied_tets() {
        // A fixed pseudo-random sequence (LCG) so the test is deterministic.
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..200 {
            let p = [(); 4].map(|_| DVec3::new(next(), next(), next()));
            let q = quality(&p);
            if q < 1e-3 {
                continue; // incentre formula loses digits on near-flat tets
            }
            assert_close(q, q_by_incentre(&p), 1e-12);
            assert!(q <= 1.0 + 1e-12);
        }
    }

    #[test]
    fn degenerate_tets_give_zero_not_nan() {
        let flat = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)];
        let collinear = [DVec3::ZERO, DVec3::X, DVec3::X * 2.0, DVec3::Y];
        let point = [DVec3::ONE; 4];
        for p in [flat, collinear, point] {
            let m = measure(&p);
            assert_eq!(m.q, 0.0);
            assert_eq!(m.radius_ratio, 0.0);
            assert_eq!(m.volume, 0.0);
            assert!(m.dihedral.iter().all(|d| d.is_finite()), "{:?}", m.dihedral);
        }
        // The flat square: dihedral angles are 0 or π.
        let d = dihedral_angles(&flat);
        for a in d {
            assert!(
                a.abs() < 1e-12 || (a - std::f64::consts::PI).abs() < 1e-12,
                "{d:?}"
            );
        }
    }

    #[test]
    fn quality_and_radius_ratio_functions_match_measure() {
        let p = [
            DVec3::new(0.1, 0.2, 0.3),
            DVec3::new(1.3, 0.1, -0.2),
            DVec3::new(0.4, 1.1, 0.5),
            DVec3::new(0.2, 0.3, 0.9),
        ];
        let m = measure(&p);
        assert_eq!(quality(&p), m.q);
        assert_eq!(radius_ratio(&p), m.radius_ratio);
        assert_eq!(longest_edge(&p), m.longest_edge);
    }

    /// `dihedral_range` against the min and max of `dihedral_angles`,
    /// bit for bit, on `p` and its 24 vertex orders.
    fn check_range(p: [DVec3; 4]) {
        const PERMS: [[usize; 4]; 4] = [[0, 1, 2, 3], [1, 2, 3, 0], [2, 3, 0, 1], [3, 0, 1, 2]];
        for r in PERMS {
            for s in [
                [0, 1, 2, 3],
                [1, 0, 2, 3],
                [0, 2, 1, 3],
                [0, 1, 3, 2],
                [2, 1, 0, 3],
                [3, 2, 1, 0],
            ] {
                let q = [0, 1, 2, 3].map(|k| p[r[s[k]]]);
                let all = dihedral_angles(&q);
                let lo = all.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = all.iter().copied().fold(0.0, f64::max);
                let (a, b) = dihedral_range(&q);
                assert_eq!(
                    (a.to_bits(), b.to_bits()),
                    (lo.to_bits(), hi.to_bits()),
                    "{q:?}: {all:?}"
                );
            }
        }
    }

    #[test]
    fn dihedral_range_is_the_min_and_max_of_the_dihedral_angles() {
        // A fixed-seed LCG: coordinates in [0, 1).
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut u = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let flat = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)];
        check_range(regular());
        check_range(flat);
        for _ in 0..500 {
            let [a, b, c, d] = [0; 4].map(|_| DVec3::new(u(), u(), u()));
            let t = u();
            check_range([a, b, c, d]);
            // Degenerate: coincident corners (zero-area faces), a collinear
            // triple, four coplanar or collinear corners, a near-flat sliver.
            check_range([a, a, b, c]);
            check_range([a, a, a, c]);
            check_range([a, a, a, a]);
            check_range([a, b, a.lerp(b, t), c]);
            check_range([a, b, a.lerp(b, t), a.lerp(b, u())]);
            check_range([a, b, c, a + (b - a) * t + (c - a) * u()]);
            check_range([a, b, c, (a + b + c) / 3.0 + DVec3::Z * 1e-12]);
        }
    }
}
