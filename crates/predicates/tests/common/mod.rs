//! Exact integer oracles for the predicates: determinants evaluated in
//! `i128` on small integer coordinates, and the symbolic-perturbation
//! expansions written out term by term as polynomials in ε.
//!
//! Shared by the integration tests of `cvdt-predicates`; every function here
//! is independent of the implementation under test.
#![allow(dead_code)]

use cvdt_predicates::{Sign, P2, P3};
use proptest::test_runner::{Config, RngSeed};

/// Proptest configuration for every property here: fixed seed, no
/// regression files, `cases` cases.
pub fn config(cases: u32) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(0x5eed_cafe),
        failure_persistence: None,
        ..Config::default()
    }
}

/// An integer point in 3D.
pub type I3 = [i64; 3];
/// An integer point in 2D.
pub type I2 = [i64; 2];

pub fn sign(x: i128) -> Sign {
    match x.cmp(&0) {
        std::cmp::Ordering::Less => Sign::Negative,
        std::cmp::Ordering::Equal => Sign::Zero,
        std::cmp::Ordering::Greater => Sign::Positive,
    }
}

pub fn f3(p: &I3) -> P3 {
    [p[0] as f64, p[1] as f64, p[2] as f64]
}

pub fn f2(p: &I2) -> P2 {
    [p[0] as f64, p[1] as f64]
}

/// Exact determinant of a small square matrix by cofactor expansion along
/// the first row (n ≤ 5: at most 120 products).
pub fn det(m: &[Vec<i128>]) -> i128 {
    let n = m.len();
    match n {
        0 => 1,
        1 => m[0][0],
        2 => m[0][0] * m[1][1] - m[0][1] * m[1][0],
        _ => {
            let mut total = 0i128;
            for col in 0..n {
                if m[0][col] == 0 {
                    continue;
                }
                let minor: Vec<Vec<i128>> = m[1..]
                    .iter()
                    .map(|row| {
                        row.iter()
                            .enumerate()
                            .filter(|&(j, _)| j != col)
                            .map(|(_, &x)| x)
                            .collect()
                    })
                    .collect();
                let term = m[0][col] * det(&minor);
                if col % 2 == 0 {
                    total += term;
                } else {
                    total -= term;
                }
            }
            total
        }
    }
}

pub fn lift3(p: &I3) -> i128 {
    p.iter().map(|&x| (x as i128) * (x as i128)).sum()
}

pub fn lift2(p: &I2) -> i128 {
    p.iter().map(|&x| (x as i128) * (x as i128)).sum()
}

/// Rows `[1, x, y, z]`: the determinant is `det[b-a, c-a, d-a]`.
pub fn orient3d_matrix(p: [&I3; 4]) -> Vec<Vec<i128>> {
    p.iter()
        .map(|q| vec![1, q[0] as i128, q[1] as i128, q[2] as i128])
        .collect()
}

/// `det[b-a, c-a, d-a]`, exactly.
pub fn orient3d_det(a: &I3, b: &I3, c: &I3, d: &I3) -> i128 {
    det(&orient3d_matrix([a, b, c, d]))
}

/// `det[b-a, c-a]` in the plane, exactly.
pub fn orient2d_det(a: &I2, b: &I2, c: &I2) -> i128 {
    let m: Vec<Vec<i128>> = [a, b, c]
        .iter()
        .map(|q| vec![1, q[0] as i128, q[1] as i128])
        .collect();
    det(&m)
}

/// Rows `[x, y, z, |p|², 1]` for five points.
pub fn insphere_matrix(p: [&I3; 5]) -> Vec<Vec<i128>> {
    p.iter()
        .map(|q| vec![q[0] as i128, q[1] as i128, q[2] as i128, lift3(q), 1])
        .collect()
}

/// Our in-sphere sign (the crate's convention): `-det5` of rows `[x y z |p|² 1]`.
pub fn insphere_oracle(a: &I3, b: &I3, c: &I3, d: &I3, e: &I3) -> Sign {
    sign(-det(&insphere_matrix([a, b, c, d, e])))
}

/// Rows `[x, y, |p|², 1]` for four points in the plane.
pub fn incircle_matrix(p: [&I2; 4]) -> Vec<Vec<i128>> {
    p.iter()
        .map(|q| vec![q[0] as i128, q[1] as i128, lift2(q), 1])
        .collect()
}

/// The in-circle sign as `det4` of rows `[x y |p|² 1]`.
pub fn incircle_oracle(a: &I2, b: &I2, c: &I2, d: &I2) -> Sign {
    sign(det(&incircle_matrix([a, b, c, d])))
}

/// Purely geometric in-sphere test, independent of any determinant sign
/// convention: the circumcentre `N / D` by Cramer's rule, then compare
/// `|e - centre|²` with the squared radius, scaled by `D²`. Positive when `e`
/// is strictly inside; `None` for a flat tetrahedron.
pub fn inside_sphere_geometric(a: &I3, b: &I3, c: &I3, d: &I3, e: &I3) -> Option<Sign> {
    let w = |p: &I3| -> [i128; 3] { [p[0] as i128, p[1] as i128, p[2] as i128] };
    let (a, b, c, d, e) = (w(a), w(b), w(c), w(d), w(e));
    let l = |p: &[i128; 3]| p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
    // 2 (q - a) · centre = |q|² - |a|² for q = b, c, d.
    let rows: Vec<[i128; 3]> = [b, c, d]
        .iter()
        .map(|q| [2 * (q[0] - a[0]), 2 * (q[1] - a[1]), 2 * (q[2] - a[2])])
        .collect();
    let rhs: Vec<i128> = [b, c, d].iter().map(|q| l(q) - l(&a)).collect();
    let m = |r: &[[i128; 3]]| -> i128 { det(&r.iter().map(|x| x.to_vec()).collect::<Vec<_>>()) };
    let dd = m(&rows);
    if dd == 0 {
        return None;
    }
    let mut n = [0i128; 3];
    for (k, nk) in n.iter_mut().enumerate() {
        let mut r = rows.clone();
        for (i, row) in r.iter_mut().enumerate() {
            row[k] = rhs[i];
        }
        *nk = m(&r);
    }
    // D² (|e - c|² - |a - c|²) = D² (|e|² - |a|²) - 2 D (e - a) · N.
    let ea = [e[0] - a[0], e[1] - a[1], e[2] - a[2]];
    let v = dd * dd * (l(&e) - l(&a)) - 2 * dd * (ea[0] * n[0] + ea[1] * n[1] + ea[2] * n[2]);
    Some(sign(-v))
}

/// Purely geometric in-circle test (circumcentre by Cramer's rule).
/// Positive when `d` is strictly inside; `None` for collinear `a, b, c`.
pub fn inside_circle_geometric(a: &I2, b: &I2, c: &I2, d: &I2) -> Option<Sign> {
    let w = |p: &I2| -> [i128; 2] { [p[0] as i128, p[1] as i128] };
    let (a, b, c, d) = (w(a), w(b), w(c), w(d));
    let l = |p: &[i128; 2]| p[0] * p[0] + p[1] * p[1];
    let r = [
        [2 * (b[0] - a[0]), 2 * (b[1] - a[1])],
        [2 * (c[0] - a[0]), 2 * (c[1] - a[1])],
    ];
    let rhs = [l(&b) - l(&a), l(&c) - l(&a)];
    let dd = r[0][0] * r[1][1] - r[0][1] * r[1][0];
    if dd == 0 {
        return None;
    }
    let nx = rhs[0] * r[1][1] - r[0][1] * rhs[1];
    let ny = r[0][0] * rhs[1] - rhs[0] * r[1][0];
    let da = [d[0] - a[0], d[1] - a[1]];
    let v = dd * dd * (l(&d) - l(&a)) - 2 * dd * (da[0] * nx + da[1] * ny);
    Some(sign(-v))
}

/// The sign of the lowest-order non-zero coefficient of a polynomial in ε
/// given as `(exponent, coefficient)` pairs with distinct exponents.
pub fn lowest_order_sign(mut terms: Vec<(u64, i128)>) -> Sign {
    terms.sort_by_key(|t| t.0);
    for w in terms.windows(2) {
        assert_ne!(w[0].0, w[1].0, "oracle needs distinct exponents");
    }
    terms
        .into_iter()
        .map(|(_, c)| sign(c))
        .find(|s| *s != Sign::Zero)
        .unwrap_or(Sign::Zero)
}

/// The lifted determinant with point `k` lifted to `|p|² + ε^(N - index_k)`
/// as a polynomial in ε: the constant term is `det5`, and by linearity in the
/// lift column the coefficient of `ε^(N - index_k)` is `det5` with that
/// column replaced by the unit vector of row `k`.
pub fn lifted_polynomial(m: &[Vec<i128>], lift_col: usize, index: &[u64]) -> Vec<(u64, i128)> {
    let n_max = index.iter().copied().max().unwrap() + 1;
    let mut terms = vec![(0u64, det(m))];
    for k in 0..m.len() {
        let mut mk = m.to_vec();
        for (i, row) in mk.iter_mut().enumerate() {
            row[lift_col] = i128::from(i == k);
        }
        terms.push((n_max - index[k], det(&mk)));
    }
    terms
}

/// Oracle for `insphere_sos`: our sign of the perturbed `-det5`.
pub fn insphere_sos_oracle(p: [&I3; 5], index: [u64; 5]) -> Sign {
    let m = insphere_matrix(p);
    lowest_order_sign(lifted_polynomial(&m, 3, &index)).flip()
}

/// Oracle for the in-circle with lifted perturbation (2D analogue of
/// [`insphere_sos_oracle`]), sign of the perturbed `det4` of `[x y |p|² 1]`.
pub fn incircle_sos_oracle(p: [&I2; 4], index: [u64; 4]) -> Sign {
    let m = incircle_matrix(p);
    lowest_order_sign(lifted_polynomial(&m, 2, &index))
}

/// Oracle for `orient3d_sos`: every point is moved by `(δ, δ², δ³)` where
/// `δ` is its own infinitesimal, and the infinitesimal of the point with the
/// larger index is infinitely larger (`δ_big ≫ δ_small^k` for every `k`).
/// For the largest index this is the crate's "moved by (ε, ε², ε³)"; when
/// those three terms vanish the expansion continues with the next point,
/// including the products of the two perturbations.
///
/// `det` of rows `[1, x + δ, y + δ², z + δ³]` is multilinear in the rows, so
/// every monomial is a product of one perturbation per chosen row with
/// distinct columns, and its coefficient is the determinant with the chosen
/// rows replaced by unit rows. A monomial is keyed by the exponents of
/// `δ_rank` (rank 0 = largest index): the smallest key, compared from the
/// smallest infinitesimal up, dominates.
pub fn orient3d_sos_oracle(p: [&I3; 4], index: [u64; 4]) -> Sign {
    let base = orient3d_matrix(p);
    let mut by_rank = [0usize, 1, 2, 3];
    by_rank.sort_by(|&i, &j| index[j].cmp(&index[i]));
    // choice[row] = 0 (unperturbed) or axis 1..=3 (x, y, z): exponent of δ.
    let mut terms: Vec<([usize; 4], i128)> = Vec::new();
    for code in 0..256usize {
        let choice = [code & 3, (code >> 2) & 3, (code >> 4) & 3, (code >> 6) & 3];
        let used: Vec<usize> = choice.iter().copied().filter(|&c| c != 0).collect();
        let mut dedup = used.clone();
        dedup.sort_unstable();
        dedup.dedup();
        if dedup.len() != used.len() {
            continue;
        }
        let mut m = base.clone();
        for (row, &c) in choice.iter().enumerate() {
            if c != 0 {
                m[row] = (0..4).map(|j| i128::from(j == c)).collect();
            }
        }
        // Key: exponents from the smallest infinitesimal (highest rank) down.
        let key = [
            choice[by_rank[3]],
            choice[by_rank[2]],
            choice[by_rank[1]],
            choice[by_rank[0]],
        ];
        terms.push((key, det(&m)));
    }
    terms.sort_by_key(|t| t.0);
    terms
        .into_iter()
        .map(|(_, c)| sign(c))
        .find(|s| *s != Sign::Zero)
        .unwrap_or(Sign::Zero)
}

/// The 30 integer points of the sphere `x² + y² + z² = 25`.
pub fn sphere25() -> Vec<I3> {
    let mut out = Vec::new();
    for x in -5i64..=5 {
        for y in -5i64..=5 {
            for z in -5i64..=5 {
                if x * x + y * y + z * z == 25 {
                    out.push([x, y, z]);
                }
            }
        }
    }
    out
}

/// The integer points of the circle `x² + y² = 25` (12 points).
pub fn circle25() -> Vec<I2> {
    let mut out = Vec::new();
    for x in -5i64..=5 {
        for y in -5i64..=5 {
            if x * x + y * y == 25 {
                out.push([x, y]);
            }
        }
    }
    out
}

/// The `n × n × n` integer lattice starting at the origin.
pub fn lattice(n: i64) -> Vec<I3> {
    let mut out = Vec::new();
    for x in 0..n {
        for y in 0..n {
            for z in 0..n {
                out.push([x, y, z]);
            }
        }
    }
    out
}

/// The 12 even permutations of four positions.
pub fn even_perms4() -> Vec<[usize; 4]> {
    perms4().into_iter().filter(|p| parity(p)).collect()
}

/// All 24 permutations of four positions.
pub fn perms4() -> Vec<[usize; 4]> {
    let mut out = Vec::new();
    for a in 0..4 {
        for b in 0..4 {
            for c in 0..4 {
                for d in 0..4 {
                    let p = [a, b, c, d];
                    let mut s = p;
                    s.sort_unstable();
                    if s == [0, 1, 2, 3] {
                        out.push(p);
                    }
                }
            }
        }
    }
    out
}

/// True for an even permutation.
pub fn parity(p: &[usize]) -> bool {
    let mut inversions = 0;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            if p[i] > p[j] {
                inversions += 1;
            }
        }
    }
    inversions % 2 == 0
}
