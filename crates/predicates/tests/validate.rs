//! `validate_points`: the input gate in front of the exact predicates
//! (spade's `validate_coordinate`): finite, and every non-zero magnitude
//! within `[MIN_MAGNITUDE, MAX_MAGNITUDE]`. The first offending coordinate
//! is reported by point and axis.

use cvdt_predicates::{validate_points, CoordinateError, MAX_MAGNITUDE, MIN_MAGNITUDE};

fn check(points: &[[f64; 3]], expected: Result<(), CoordinateError>) {
    let got = validate_points(points);
    match (&got, &expected) {
        // NaN != NaN: compare the position and that the value is NaN.
        (
            Err(CoordinateError::NotFinite { point, axis, value }),
            Err(CoordinateError::NotFinite {
                point: p2,
                axis: a2,
                value: v2,
            }),
        ) if v2.is_nan() => {
            assert!(value.is_nan(), "{got:?}");
            assert_eq!((point, axis), (p2, a2));
        }
        _ => assert_eq!(got, expected),
    }
}

#[test]
fn accepts_ordinary_points() {
    check(&[], Ok(()));
    check(
        &[[0.0, 0.0, 0.0], [1.0, -2.5, 3e10], [-0.0, 1e-30, -1e30]],
        Ok(()),
    );
}

#[test]
fn zero_and_negative_zero_are_fine() {
    check(&[[0.0, -0.0, 0.0]], Ok(()));
}

#[test]
fn bounds_are_inclusive() {
    check(
        &[
            [MAX_MAGNITUDE, -MAX_MAGNITUDE, MIN_MAGNITUDE],
            [-MIN_MAGNITUDE, 0.0, 1.0],
        ],
        Ok(()),
    );
}

#[test]
fn nan_is_not_finite() {
    check(
        &[[0.0, 0.0, 0.0], [1.0, f64::NAN, 2.0]],
        Err(CoordinateError::NotFinite {
            point: 1,
            axis: 1,
            value: f64::NAN,
        }),
    );
}

#[test]
fn infinities_are_not_finite() {
    check(
        &[[f64::INFINITY, 0.0, 0.0]],
        Err(CoordinateError::NotFinite {
            point: 0,
            axis: 0,
            value: f64::INFINITY,
        }),
    );
    check(
        &[[1.0, 1.0, 1.0], [1.0, 1.0, 1.0], [1.0, 1.0, f64::NEG_INFINITY]],
        Err(CoordinateError::NotFinite {
            point: 2,
            axis: 2,
            value: f64::NEG_INFINITY,
        }),
    );
}

#[test]
fn too_large_is_out_of_range() {
    check(
        &[[0.0, 1e41, 0.0]],
        Err(CoordinateError::OutOfRange {
            point: 0,
            axis: 1,
            value: 1e41,
        }),
    );
    check(
        &[[-f64::MAX, 0.0, 0.0]],
        Err(CoordinateError::OutOfRange {
            point: 0,
            axis: 0,
            value: -f64::MAX,
        }),
    );
    let just_above = f64::from_bits(MAX_MAGNITUDE.to_bits() + 1);
    check(
        &[[1.0, 1.0, 1.0], [0.0, 0.0, just_above]],
        Err(CoordinateError::OutOfRange {
            point: 1,
            axis: 2,
            value: just_above,
        }),
    );
}

#[test]
fn too_small_is_out_of_range() {
    check(
        &[[1e-41, 0.0, 0.0]],
        Err(CoordinateError::OutOfRange {
            point: 0,
            axis: 0,
            value: 1e-41,
        }),
    );
    let subnormal = f64::MIN_POSITIVE / 4.0;
    check(
        &[[0.0, -subnormal, 0.0]],
        Err(CoordinateError::OutOfRange {
            point: 0,
            axis: 1,
            value: -subnormal,
        }),
    );
    let just_below = f64::from_bits(MIN_MAGNITUDE.to_bits() - 1);
    check(
        &[[just_below, 0.0, 0.0]],
        Err(CoordinateError::OutOfRange {
            point: 0,
            axis: 0,
            value: just_below,
        }),
    );
}

/// The first offending coordinate wins, in point-major, axis-minor order.
#[test]
fn first_error_is_reported() {
    check(
        &[[1.0, 2.0, 3.0], [1.0, 1e50, f64::NAN], [f64::INFINITY, 0.0, 0.0]],
        Err(CoordinateError::OutOfRange {
            point: 1,
            axis: 1,
            value: 1e50,
        }),
    );
}

#[test]
fn messages_name_point_and_axis() {
    let e = validate_points(&[[0.0, 0.0, 0.0], [0.0, 0.0, f64::INFINITY]]).unwrap_err();
    let m = e.to_string();
    assert!(m.contains("coordinate 2 of point 1"), "{m}");
    assert!(m.contains("not finite"), "{m}");
    let e = validate_points(&[[1e-50, 0.0, 0.0]]).unwrap_err();
    let m = e.to_string();
    assert!(m.contains("coordinate 0 of point 0"), "{m}");
    assert!(m.contains("1e-40") && m.contains("1e40"), "{m}");
}
