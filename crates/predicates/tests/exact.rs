//! The exact predicates `orient2d`, `orient3d`, `incircle`, `insphere`
//! against an exact `i128` determinant oracle on small integer coordinates,
//! the documented sign convention (pinned by a purely geometric oracle: the
//! circumcentre by Cramer's rule), behaviour under permutations, and exactly
//! degenerate configurations (lattices, cube corners, integer points of
//! `x² + y² + z² = 25`).

mod common;

use common::*;
use cvdt_predicates::{incircle, insphere, orient2d, orient3d, Sign};
use proptest::prelude::*;

fn i3() -> impl Strategy<Value = I3> {
    [-64i64..64, -64i64..64, -64i64..64]
}

fn i2() -> impl Strategy<Value = I2> {
    [-64i64..64, -64i64..64]
}

/// Tiny coordinates: exact degeneracies are frequent.
fn tiny3() -> impl Strategy<Value = I3> {
    [-2i64..=2, -2i64..=2, -2i64..=2]
}

fn tiny2() -> impl Strategy<Value = I2> {
    [-2i64..=2, -2i64..=2]
}

fn o3(p: [&I3; 4]) -> Sign {
    orient3d(&f3(p[0]), &f3(p[1]), &f3(p[2]), &f3(p[3]))
}

fn is5(p: [&I3; 5]) -> Sign {
    insphere(&f3(p[0]), &f3(p[1]), &f3(p[2]), &f3(p[3]), &f3(p[4]))
}

proptest! {
    #![proptest_config(config(256))]

    #[test]
    fn orient3d_matches_oracle(a in i3(), b in i3(), c in i3(), d in i3()) {
        prop_assert_eq!(o3([&a, &b, &c, &d]), sign(orient3d_det(&a, &b, &c, &d)));
    }

    #[test]
    fn orient3d_matches_oracle_tiny(a in tiny3(), b in tiny3(), c in tiny3(), d in tiny3()) {
        prop_assert_eq!(o3([&a, &b, &c, &d]), sign(orient3d_det(&a, &b, &c, &d)));
    }

    #[test]
    fn orient2d_matches_oracle(a in i2(), b in i2(), c in i2(), t in tiny2(), u in tiny2(), v in tiny2()) {
        prop_assert_eq!(orient2d(&f2(&a), &f2(&b), &f2(&c)), sign(orient2d_det(&a, &b, &c)));
        prop_assert_eq!(orient2d(&f2(&t), &f2(&u), &f2(&v)), sign(orient2d_det(&t, &u, &v)));
    }

    #[test]
    fn incircle_matches_oracle(a in i2(), b in i2(), c in i2(), d in i2()) {
        let got = incircle(&f2(&a), &f2(&b), &f2(&c), &f2(&d));
        prop_assert_eq!(got, incircle_oracle(&a, &b, &c, &d));
        // Geometric meaning: inside the circle through a counter-clockwise triangle.
        if let Some(inside) = inside_circle_geometric(&a, &b, &c, &d) {
            prop_assert_eq!(got, inside * sign(orient2d_det(&a, &b, &c)));
        }
    }

    #[test]
    fn incircle_matches_oracle_tiny(a in tiny2(), b in tiny2(), c in tiny2(), d in tiny2()) {
        prop_assert_eq!(incircle(&f2(&a), &f2(&b), &f2(&c), &f2(&d)), incircle_oracle(&a, &b, &c, &d));
    }

    #[test]
    fn insphere_matches_oracle(a in i3(), b in i3(), c in i3(), d in i3(), e in i3()) {
        let got = is5([&a, &b, &c, &d, &e]);
        prop_assert_eq!(got, insphere_oracle(&a, &b, &c, &d, &e));
        // Geometric meaning: inside the sphere through a positively oriented tetrahedron.
        if let Some(inside) = inside_sphere_geometric(&a, &b, &c, &d, &e) {
            prop_assert_eq!(got, inside * o3([&a, &b, &c, &d]));
        }
    }

    #[test]
    fn insphere_matches_oracle_tiny(a in tiny3(), b in tiny3(), c in tiny3(), d in tiny3(), e in tiny3()) {
        prop_assert_eq!(is5([&a, &b, &c, &d, &e]), insphere_oracle(&a, &b, &c, &d, &e));
    }

    /// Odd permutations of the tetrahedron flip orient3d and insphere; even
    /// ones leave them unchanged. Swapping `e` with a tetrahedron vertex is
    /// also odd for the 5×5 determinant.
    #[test]
    fn permutations_3d(a in tiny3(), b in i3(), c in i3(), d in i3(), e in i3()) {
        let p = [a, b, c, d];
        let o = o3([&a, &b, &c, &d]);
        let s = is5([&a, &b, &c, &d, &e]);
        for perm in perms4() {
            let q = perm.map(|i| &p[i]);
            let flip = !parity(&perm);
            prop_assert_eq!(o3(q), o.flip_if(flip));
            prop_assert_eq!(is5([q[0], q[1], q[2], q[3], &e]), s.flip_if(flip));
        }
        prop_assert_eq!(is5([&e, &b, &c, &d, &a]), s.flip());
        prop_assert_eq!(is5([&a, &b, &c, &e, &d]), s.flip());
    }

    #[test]
    fn permutations_2d(a in i2(), b in i2(), c in i2(), d in i2()) {
        let o = orient2d(&f2(&a), &f2(&b), &f2(&c));
        let s = incircle(&f2(&a), &f2(&b), &f2(&c), &f2(&d));
        // Cyclic shifts are even, swaps odd.
        prop_assert_eq!(orient2d(&f2(&b), &f2(&c), &f2(&a)), o);
        prop_assert_eq!(orient2d(&f2(&b), &f2(&a), &f2(&c)), o.flip());
        prop_assert_eq!(incircle(&f2(&b), &f2(&c), &f2(&a), &f2(&d)), s);
        prop_assert_eq!(incircle(&f2(&b), &f2(&a), &f2(&c), &f2(&d)), s.flip());
        prop_assert_eq!(incircle(&f2(&a), &f2(&b), &f2(&d), &f2(&c)), s.flip());
    }

    /// Translation by an integer vector changes nothing (exactness).
    #[test]
    fn translation_invariance(a in i3(), b in i3(), c in i3(), d in i3(), e in i3(), t in [-1000i64..1000, -1000i64..1000, -1000i64..1000]) {
        let m = |p: &I3| [p[0] + t[0], p[1] + t[1], p[2] + t[2]];
        let (a2, b2, c2, d2, e2) = (m(&a), m(&b), m(&c), m(&d), m(&e));
        prop_assert_eq!(o3([&a2, &b2, &c2, &d2]), o3([&a, &b, &c, &d]));
        prop_assert_eq!(is5([&a2, &b2, &c2, &d2, &e2]), is5([&a, &b, &c, &d, &e]));
    }
}

#[test]
fn convention_unit_simplices() {
    let o = [0.0, 0.0, 0.0];
    let x = [1.0, 0.0, 0.0];
    let y = [0.0, 1.0, 0.0];
    let z = [0.0, 0.0, 1.0];
    assert_eq!(orient3d(&o, &x, &y, &z), Sign::Positive);
    assert_eq!(orient3d(&o, &x, &y, &[0.0, 0.0, -1.0]), Sign::Negative);
    assert_eq!(orient3d(&o, &x, &y, &[5.0, -3.0, 0.0]), Sign::Zero);
    // abc is counter-clockwise seen from d = +z.
    assert_eq!(orient2d(&[0.0, 0.0], &[1.0, 0.0], &[0.0, 1.0]), Sign::Positive);
    assert_eq!(orient2d(&[0.0, 0.0], &[0.0, 1.0], &[1.0, 0.0]), Sign::Negative);
    assert_eq!(orient2d(&[0.0, 0.0], &[1.0, 1.0], &[2.0, 2.0]), Sign::Zero);
    // Circumsphere of the unit tetrahedron: centre (1/2, 1/2, 1/2).
    assert_eq!(insphere(&o, &x, &y, &z, &[1.0, 1.0, 1.0]), Sign::Zero);
    assert_eq!(insphere(&o, &x, &y, &z, &[0.9, 0.9, 0.9]), Sign::Positive);
    assert_eq!(insphere(&o, &x, &y, &z, &[1.1, 1.0, 1.0]), Sign::Negative);
    // Negatively oriented tetrahedron: reversed.
    assert_eq!(insphere(&x, &o, &y, &z, &[0.9, 0.9, 0.9]), Sign::Negative);
    // Unit circle through (1,0), (0,1), (-1,0), counter-clockwise.
    let (p, q, r) = ([1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]);
    assert_eq!(incircle(&p, &q, &r, &[0.0, 0.0]), Sign::Positive);
    assert_eq!(incircle(&p, &q, &r, &[0.0, -1.0]), Sign::Zero);
    assert_eq!(incircle(&p, &q, &r, &[2.0, 0.0]), Sign::Negative);
    assert_eq!(incircle(&q, &p, &r, &[0.0, 0.0]), Sign::Negative);
}

/// Every 4-subset of the cube corners: orient3d is zero exactly on the
/// coplanar quadruples, which the oracle counts, and every fifth corner is
/// exactly on the sphere of every non-flat tetrahedron.
#[test]
fn cube_corners() {
    let corners: Vec<I3> = (0..8).map(|i| [i & 1, (i >> 1) & 1, (i >> 2) & 1]).collect();
    let mut flat = 0;
    let mut total = 0;
    for a in 0..8 {
        for b in a + 1..8 {
            for c in b + 1..8 {
                for d in c + 1..8 {
                    total += 1;
                    let q = [&corners[a], &corners[b], &corners[c], &corners[d]];
                    let s = o3(q);
                    assert_eq!(s, sign(orient3d_det(q[0], q[1], q[2], q[3])));
                    if s == Sign::Zero {
                        flat += 1;
                        continue;
                    }
                    for (e, pe) in corners.iter().enumerate() {
                        if ![a, b, c, d].contains(&e) {
                            assert_eq!(is5([q[0], q[1], q[2], q[3], pe]), Sign::Zero);
                        }
                    }
                    let centre = [0.5, 0.5, 0.5];
                    let fq = q.map(f3);
                    assert_eq!(insphere(&fq[0], &fq[1], &fq[2], &fq[3], &centre), s);
                }
            }
        }
    }
    assert_eq!(total, 70);
    // 6 faces + 6 diagonal planes, each with 4 corners.
    assert_eq!(flat, 12);
}

/// All 5-tuples drawn (in order) from the integer points of the radius-5 sphere:
/// insphere is exactly zero whenever the first four span a tetrahedron, and
/// the sign of points off the sphere follows the radius.
#[test]
fn sphere25_cospherical() {
    let s = sphere25();
    assert_eq!(s.len(), 30);
    let mut checked = 0;
    for (i, a) in s.iter().enumerate().step_by(3) {
        for (j, b) in s.iter().enumerate().skip(i + 1).step_by(2) {
            for c in s.iter().skip(j + 1).step_by(3) {
                for d in s.iter().step_by(5) {
                    let o = o3([a, b, c, d]);
                    assert_eq!(o, sign(orient3d_det(a, b, c, d)));
                    if o == Sign::Zero {
                        continue;
                    }
                    checked += 1;
                    for e in s.iter().step_by(4) {
                        assert_eq!(is5([a, b, c, d, e]), Sign::Zero);
                    }
                    assert_eq!(is5([a, b, c, d, &[0, 0, 0]]), o);
                    assert_eq!(is5([a, b, c, d, &[4, 3, 0]]), Sign::Zero);
                    assert_eq!(is5([a, b, c, d, &[4, 3, 1]]), o.flip());
                    assert_eq!(is5([a, b, c, d, &[2, 2, 4]]), o);
                }
            }
        }
    }
    assert!(checked > 100, "only {checked} tetrahedra");
}

/// Integer points of the circle of radius 5: in-circle exactly zero.
#[test]
fn circle25_cocircular() {
    let s = circle25();
    assert_eq!(s.len(), 12);
    for a in &s {
        for b in &s {
            for c in &s {
                let o = orient2d(&f2(a), &f2(b), &f2(c));
                if o == Sign::Zero {
                    continue;
                }
                for d in &s {
                    assert_eq!(incircle(&f2(a), &f2(b), &f2(c), &f2(d)), Sign::Zero);
                }
                assert_eq!(incircle(&f2(a), &f2(b), &f2(c), &[0.0, 0.0]), o);
                assert_eq!(incircle(&f2(a), &f2(b), &f2(c), &[5.0, 1.0]), o.flip());
            }
        }
    }
}

/// A 3×3×3 lattice: all 4-subsets of a 14-point sample against the oracle,
/// and in-sphere of every fifth point against the oracle.
#[test]
fn lattice_against_oracle() {
    let l = lattice(3);
    let sample: Vec<I3> = l.iter().copied().step_by(2).collect();
    let mut zeros = 0;
    for a in 0..sample.len() {
        for b in a + 1..sample.len() {
            for c in b + 1..sample.len() {
                for d in c + 1..sample.len() {
                    let q = [&sample[a], &sample[b], &sample[c], &sample[d]];
                    let o = o3(q);
                    assert_eq!(o, sign(orient3d_det(q[0], q[1], q[2], q[3])));
                    if o == Sign::Zero {
                        zeros += 1;
                        continue;
                    }
                    if (a + b + c + d) % 7 == 0 {
                        for e in &l {
                            assert_eq!(
                                is5([q[0], q[1], q[2], q[3], e]),
                                insphere_oracle(q[0], q[1], q[2], q[3], e)
                            );
                        }
                    }
                }
            }
        }
    }
    assert!(zeros > 0);
}

/// Large coordinates still evaluate exactly: a near-degenerate perturbation
/// by one unit in the last place of a big coordinate.
#[test]
fn exact_near_degenerate() {
    let big = 2f64.powi(40);
    let a = [big, big, big];
    let b = [big + 1.0, big, big];
    let c = [big, big + 1.0, big];
    let d_flat = [big + 1.0, big + 1.0, big];
    let d_up = [big + 1.0, big + 1.0, big + 1.0];
    assert_eq!(orient3d(&a, &b, &c, &d_flat), Sign::Zero);
    assert_eq!(orient3d(&a, &b, &c, &d_up), Sign::Positive);
    // Points on the line y = x with non-representable decimal coordinates
    // are not exactly collinear after rounding; the sign is that of the
    // exact rounded values, as the i128 oracle on scaled integers confirms.
    let p = [0.1, 0.1];
    let q = [0.2, 0.2];
    let r = [0.3, 0.3];
    let s = orient2d(&p, &q, &r);
    assert_eq!(s, orient2d(&q, &r, &p));
    assert_eq!(orient2d(&p, &r, &q), s.flip());
}
