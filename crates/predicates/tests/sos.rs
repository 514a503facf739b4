//! The symbolically perturbed predicates against exact oracles that expand
//! the perturbed determinant as a polynomial in ε with `i128` coefficients
//! (see `common/mod.rs`): `insphere_sos` (lift of the point with index `k`
//! raised by `ε^(N - k)`), `orient3d_sos` (the point of largest index moved
//! by `(ε, ε², ε³)`, then the next, ...) and `hull_conflict_sos` (the
//! in-plane case against the exact 2D in-circle, perturbed the same way).
//! Inputs are deliberately degenerate: cospherical integer points, lattice
//! points, collinear and coincident points.

mod common;

use common::*;
use cvdt_predicates::{hull_conflict_sos, insphere, insphere_sos, orient3d, orient3d_sos, Indexed, Sign};
use proptest::prelude::*;
use proptest::sample::subsequence;

fn i3() -> impl Strategy<Value = I3> {
    [-64i64..64, -64i64..64, -64i64..64]
}

fn tiny3() -> impl Strategy<Value = I3> {
    [-1i64..=1, -1i64..=1, -1i64..=1]
}

fn shift() -> impl Strategy<Value = I3> {
    [-50i64..50, -50i64..50, -50i64..50]
}

/// `n` distinct perturbation indices in random order.
fn indices(n: usize) -> impl Strategy<Value = Vec<u64>> {
    subsequence((0u64..64).collect::<Vec<_>>(), n).prop_shuffle()
}

/// `n` distinct points of the radius-5 sphere, shuffled, translated.
fn on_sphere(n: usize) -> impl Strategy<Value = Vec<I3>> {
    (subsequence(sphere25(), n).prop_shuffle(), shift()).prop_map(|(p, t)| {
        p.into_iter()
            .map(|q| [q[0] + t[0], q[1] + t[1], q[2] + t[2]])
            .collect()
    })
}

/// `n` distinct points of the 3×3×3 lattice, shuffled.
fn on_lattice(n: usize) -> impl Strategy<Value = Vec<I3>> {
    subsequence(lattice(3), n).prop_shuffle()
}

/// `n` distinct points on one line, shuffled.
fn on_line(n: usize) -> impl Strategy<Value = Vec<I3>> {
    let dir = tiny3().prop_filter("direction", |d| *d != [0, 0, 0]);
    (
        subsequence((-6i64..6).collect::<Vec<_>>(), n).prop_shuffle(),
        dir,
        shift(),
    )
        .prop_map(|(ts, d, o)| {
            ts.into_iter()
                .map(|t| [o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]])
                .collect()
        })
}

/// `n` distinct points of the plane `z = h`, in a small box.
fn on_plane(n: usize) -> impl Strategy<Value = Vec<I3>> {
    let square: Vec<[i64; 2]> = (-2..=2).flat_map(|x| (-2..=2).map(move |y| [x, y])).collect();
    (subsequence(square, n).prop_shuffle(), -5i64..5)
        .prop_map(|(p, h)| p.into_iter().map(|q| [q[0], q[1], h]).collect())
}

fn ins_sos(p: &[I3], ix: &[u64]) -> Sign {
    let f: Vec<_> = p.iter().map(f3).collect();
    let x = |k: usize| Indexed::new(&f[k], ix[k]);
    insphere_sos(x(0), x(1), x(2), x(3), x(4))
}

fn or_sos(p: &[I3], ix: &[u64]) -> Sign {
    let f: Vec<_> = p.iter().map(f3).collect();
    let x = |k: usize| Indexed::new(&f[k], ix[k]);
    orient3d_sos(x(0), x(1), x(2), x(3))
}

fn hull_sos(p: &[I3], ix: &[u64]) -> Sign {
    let f: Vec<_> = p.iter().map(f3).collect();
    let x = |k: usize| Indexed::new(&f[k], ix[k]);
    hull_conflict_sos(x(0), x(1), x(2), x(3))
}

fn ins_oracle(p: &[I3], ix: &[u64]) -> Sign {
    insphere_sos_oracle(
        [&p[0], &p[1], &p[2], &p[3], &p[4]],
        [ix[0], ix[1], ix[2], ix[3], ix[4]],
    )
}

fn or_oracle(p: &[I3], ix: &[u64]) -> Sign {
    orient3d_sos_oracle([&p[0], &p[1], &p[2], &p[3]], [ix[0], ix[1], ix[2], ix[3]])
}

/// Every property of `insphere_sos` on one input: the oracle, the exact
/// predicate when it is decisive, never Zero on a non-flat tetrahedron, and
/// the sign under all 24 permutations of the tetrahedron.
fn check_insphere_sos(p: &[I3], ix: &[u64]) -> Result<(), TestCaseError> {
    let s = ins_sos(p, ix);
    prop_assert_eq!(s, ins_oracle(p, ix), "points {:?} indices {:?}", p, ix);
    let exact = insphere_oracle(&p[0], &p[1], &p[2], &p[3], &p[4]);
    if exact != Sign::Zero {
        prop_assert_eq!(s, exact);
    }
    let o = sign(orient3d_det(&p[0], &p[1], &p[2], &p[3]));
    if o != Sign::Zero {
        prop_assert_ne!(s, Sign::Zero, "zero on a non-flat tetrahedron: {:?} {:?}", p, ix);
    }
    for perm in perms4() {
        let q: Vec<I3> = perm.iter().map(|&i| p[i]).chain([p[4]]).collect();
        let qi: Vec<u64> = perm.iter().map(|&i| ix[i]).chain([ix[4]]).collect();
        prop_assert_eq!(ins_sos(&q, &qi), s.flip_if(!parity(&perm)), "perm {:?}", perm);
    }
    Ok(())
}

fn check_orient3d_sos(p: &[I3], ix: &[u64]) -> Result<(), TestCaseError> {
    let s = or_sos(p, ix);
    prop_assert_eq!(s, or_oracle(p, ix), "points {:?} indices {:?}", p, ix);
    prop_assert_ne!(s, Sign::Zero, "zero for {:?} {:?}", p, ix);
    let exact = sign(orient3d_det(&p[0], &p[1], &p[2], &p[3]));
    if exact != Sign::Zero {
        prop_assert_eq!(s, exact);
    }
    for perm in perms4() {
        let q: Vec<I3> = perm.iter().map(|&i| p[i]).collect();
        let qi: Vec<u64> = perm.iter().map(|&i| ix[i]).collect();
        prop_assert_eq!(or_sos(&q, &qi), s.flip_if(!parity(&perm)), "perm {:?}", perm);
    }
    Ok(())
}

proptest! {
    #![proptest_config(config(256))]

    #[test]
    fn insphere_sos_cospherical(p in on_sphere(5), ix in indices(5)) {
        check_insphere_sos(&p, &ix)?;
    }

    #[test]
    fn insphere_sos_lattice(p in on_lattice(5), ix in indices(5)) {
        check_insphere_sos(&p, &ix)?;
    }

    #[test]
    fn insphere_sos_coplanar(p in on_plane(5), ix in indices(5)) {
        check_insphere_sos(&p, &ix)?;
    }

    #[test]
    fn insphere_sos_random(p in [i3(), i3(), i3(), i3(), i3()], ix in indices(5)) {
        check_insphere_sos(&p, &ix)?;
    }

    /// Four points on a sphere and the fifth anywhere on a lattice around it.
    #[test]
    fn insphere_sos_mixed(p in subsequence(sphere25(), 4).prop_shuffle(), e in [-5i64..=5, -5i64..=5, -5i64..=5], t in shift(), ix in indices(5)) {
        let q: Vec<I3> = p.iter().chain([&e]).map(|a| [a[0] + t[0], a[1] + t[1], a[2] + t[2]]).collect();
        check_insphere_sos(&q, &ix)?;
    }

    #[test]
    fn orient3d_sos_lattice(p in on_lattice(4), ix in indices(4)) {
        check_orient3d_sos(&p, &ix)?;
    }

    #[test]
    fn orient3d_sos_coplanar(p in on_plane(4), ix in indices(4)) {
        check_orient3d_sos(&p, &ix)?;
    }

    #[test]
    fn orient3d_sos_collinear(p in on_line(4), ix in indices(4)) {
        check_orient3d_sos(&p, &ix)?;
    }

    /// Three collinear points and a fourth anywhere nearby.
    #[test]
    fn orient3d_sos_three_collinear(p in on_line(3), d in tiny3(), ix in indices(4)) {
        let mut q = p.clone();
        q.push([p[0][0] + d[0], p[0][1] + d[1], p[0][2] + d[2]]);
        q.swap(3, (ix[0] % 4) as usize);
        check_orient3d_sos(&q, &ix)?;
    }

    #[test]
    fn orient3d_sos_random(p in [i3(), i3(), i3(), i3()], ix in indices(4)) {
        check_orient3d_sos(&p, &ix)?;
    }

    /// Off the face's plane the hull conflict is orient3d itself.
    #[test]
    fn hull_conflict_off_plane(p in [i3(), i3(), i3(), i3()], ix in indices(4)) {
        let o = sign(orient3d_det(&p[0], &p[1], &p[2], &p[3]));
        prop_assume!(o != Sign::Zero);
        prop_assert_eq!(hull_sos(&p, &ix), o);
    }

    /// In the face's plane z = h: Positive strictly inside the circumcircle,
    /// Negative strictly outside, for either orientation of the face.
    #[test]
    fn hull_conflict_in_plane(p in [[-64i64..64, -64i64..64], [-64i64..64, -64i64..64], [-64i64..64, -64i64..64], [-64i64..64, -64i64..64]], h in -64i64..64, ix in indices(4)) {
        let Some(inside) = inside_circle_geometric(&p[0], &p[1], &p[2], &p[3]) else {
            return Ok(());
        };
        let q: Vec<I3> = p.iter().map(|a| [a[0], a[1], h]).collect();
        let s = hull_sos(&q, &ix);
        if inside != Sign::Zero {
            prop_assert_eq!(s, inside);
        } else {
            prop_assert_ne!(s, Sign::Zero);
        }
        prop_assert_eq!(s, hull_oracle(&q, &ix));
    }

    /// Cocircular input (integer points of x² + y² = 25, translated, in a
    /// plane z = h): never Zero, equal to the perturbed 2D in-circle and to the
    /// finite limit `insphere_sos(a, b, c, s, e)` with a witness `s` beyond the
    /// face perturbed least.
    #[test]
    fn hull_conflict_cocircular(
        p in subsequence(circle25(), 4).prop_shuffle(),
        t in [-30i64..30, -30i64..30],
        h in -30i64..30,
        ix in indices(4),
    ) {
        let q: Vec<I3> = p.iter().map(|a| [a[0] + t[0], a[1] + t[1], h]).collect();
        let s = hull_sos(&q, &ix);
        prop_assert_ne!(s, Sign::Zero);
        prop_assert_eq!(s, hull_oracle(&q, &ix), "points {:?} indices {:?}", q, ix);
        // The finite limit: a witness far beyond the face with index 0
        // (below every real index, which are shifted up by one).
        let up = sign(orient2d_det(&p[0], &p[1], &p[2])) == Sign::Positive;
        let w = [t[0], t[1], if up { h + 1000 } else { h - 1000 }];
        let five = vec![q[0], q[1], q[2], w, q[3]];
        let five_ix = vec![ix[0] + 1, ix[1] + 1, ix[2] + 1, 0, ix[3] + 1];
        prop_assert_eq!(orient3d(&f3(&q[0]), &f3(&q[1]), &f3(&q[2]), &f3(&w)), Sign::Positive);
        prop_assert_eq!(s, ins_sos(&five, &five_ix));
        prop_assert_eq!(s, ins_oracle(&five, &five_ix));
    }
}

/// Oracle for `hull_conflict_sos` on a face in a plane `z = h`: orient3d
/// when the point is off the plane, else the lifted-perturbation in-circle of
/// the projections, signed by the face's orientation (the positive side of
/// `a, b, c` is +z exactly when `a, b, c` turn counter-clockwise).
fn hull_oracle(p: &[I3], ix: &[u64]) -> Sign {
    let o = sign(orient3d_det(&p[0], &p[1], &p[2], &p[3]));
    if o != Sign::Zero {
        return o;
    }
    let q: Vec<I2> = p.iter().map(|a| [a[0], a[1]]).collect();
    let ccw = sign(orient2d_det(&q[0], &q[1], &q[2]));
    incircle_sos_oracle([&q[0], &q[1], &q[2], &q[3]], [ix[0], ix[1], ix[2], ix[3]]) * ccw
}

/// The oracle's own expansion for one hand-checked case: the four unit-square
/// corners are cocircular; raising the lift of the highest-indexed point
/// pushes it outside, so it is never in conflict with the other three.
#[test]
fn hull_cocircular_square_by_hand() {
    let sq: [I3; 4] = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]];
    assert_eq!(hull_sos(&sq, &[0, 1, 2, 3]), Sign::Negative);
    assert_eq!(hull_oracle(&sq, &[0, 1, 2, 3]), Sign::Negative);
    // With the query least perturbed, one of the triangle's vertices moves
    // out instead and the query falls inside.
    assert_eq!(hull_sos(&sq, &[1, 2, 3, 0]), Sign::Positive);
    assert_eq!(hull_oracle(&sq, &[1, 2, 3, 0]), Sign::Positive);
}

/// Exhaustive small case: every 5-subset of one octant-rich sample of the
/// radius-5 sphere, under every index assignment of one rotation family.
#[test]
fn insphere_sos_exhaustive_sphere_sample() {
    let s: Vec<I3> = sphere25().into_iter().step_by(4).collect();
    let mut n = 0;
    for a in 0..s.len() {
        for b in a + 1..s.len() {
            for c in b + 1..s.len() {
                for d in c + 1..s.len() {
                    for e in 0..s.len() {
                        if [a, b, c, d].contains(&e) {
                            continue;
                        }
                        let p = [s[a], s[b], s[c], s[d], s[e]];
                        for rot in 0..5u64 {
                            let ix: Vec<u64> = (0..5u64).map(|k| (k + rot) % 5 * 3 + 1).collect();
                            assert_eq!(ins_sos(&p, &ix), ins_oracle(&p, &ix), "{p:?} {ix:?}");
                            n += 1;
                        }
                    }
                }
            }
        }
    }
    assert!(n > 1000);
}

/// insphere_sos agrees with the plain predicate on random floating inputs
/// (no degeneracy), so the perturbation never overrides a decisive answer.
#[test]
fn insphere_sos_reduces_to_insphere_on_generic_input() {
    let mut x = 0x1234_5678_u64;
    let mut rnd = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..2000 {
        let p: Vec<[f64; 3]> = (0..5).map(|_| [rnd(), rnd(), rnd()]).collect();
        let e = insphere(&p[0], &p[1], &p[2], &p[3], &p[4]);
        assert_ne!(e, Sign::Zero);
        let ix = |k: usize| Indexed::new(&p[k], k as u64);
        assert_eq!(insphere_sos(ix(0), ix(1), ix(2), ix(3), ix(4)), e);
        assert_eq!(
            orient3d_sos(ix(0), ix(1), ix(2), ix(3)),
            orient3d(&p[0], &p[1], &p[2], &p[3])
        );
    }
}

/// Regression (found by `orient3d_sos_lattice`): three collinear points and
/// the fourth of largest index. The old expansion went through the single
/// perturbations point by point (`-δ₁²` here) and missed the cross term
/// `+δ₁·δ₀²` of the two largest indices, which dominates since
/// `δ₁ ≪ δ₀^k`. By hand: `det[w, 2w + u, (2,1,1) + v]` with `w = (1,1,1)`,
/// `u = (δ₁, δ₁², δ₁³)`, `v = (δ₀, δ₀², δ₀³)` is
/// `(-δ₁² + δ₁³) + (δ₁δ₀² - δ₁δ₀³ + …)`, Positive.
#[test]
fn regression_orient3d_sos_cross_term_lattice() {
    let p: [I3; 4] = [[0, 0, 0], [1, 1, 1], [2, 2, 2], [2, 1, 1]];
    let ix = [5, 10, 33, 59];
    assert_eq!(or_oracle(&p, &ix), Sign::Positive);
    assert_eq!(or_sos(&p, &ix), Sign::Positive);
}

/// Regression (found by `orient3d_sos_coplanar`): the same defect in a plane.
#[test]
fn regression_orient3d_sos_cross_term_plane() {
    let p: [I3; 4] = [[2, 1, 0], [2, -2, 0], [0, -2, 0], [-2, -2, 0]];
    let ix = [31, 22, 19, 20];
    assert_eq!(or_oracle(&p, &ix), Sign::Positive);
    assert_eq!(or_sos(&p, &ix), Sign::Positive);
}

/// Regression (found by `orient3d_sos_collinear`): four collinear distinct
/// points used to give Zero although the documentation promised a sign; the
/// three-perturbation monomials (coefficient ±1) always decide.
#[test]
fn regression_orient3d_sos_four_collinear() {
    let p: [I3; 4] = [[0, 0, 0], [1, 2, 3], [2, 4, 6], [3, 6, 9]];
    for perm in perms4() {
        let ix: Vec<u64> = perm.iter().map(|&i| i as u64 * 7 + 1).collect();
        let s = or_sos(&p, &ix);
        assert_ne!(s, Sign::Zero);
        assert_eq!(s, or_oracle(&p, &ix));
    }
}

/// Even four coincident points get a sign, antisymmetric in the indices.
#[test]
fn orient3d_sos_coincident_points() {
    let p: [I3; 4] = [[3, -1, 2]; 4];
    let s = or_sos(&p, &[0, 1, 2, 3]);
    assert_eq!(s, or_oracle(&p, &[0, 1, 2, 3]));
    assert_ne!(s, Sign::Zero);
    assert_eq!(or_sos(&p, &[1, 0, 2, 3]), s.flip());
    assert_eq!(or_sos(&p, &[1, 2, 0, 3]), s);
}
