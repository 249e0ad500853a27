//! The error model, eq. (10), and angle wrapping.

// The truth is computed independently, with std's own float functions:
// the core's float rules (clippy.toml) bind the core, not its checks.
#![allow(clippy::disallowed_methods)]

use core::f64::consts::PI;
use ddmr_core::tracking::{tracking_error, wrap_angle};
use ddmr_core::Pose;
use proptest::prelude::*;

proptest! {
    #[test]
    fn wrap_lands_in_half_open_interval_and_keeps_the_angle(a in -1e6f64..1e6) {
        let w = wrap_angle(a);
        prop_assert!(w > -PI && w <= PI, "wrap({a}) = {w}");
        // Same direction: the difference is a whole number of turns.
        let turns = (a - w) / (2.0 * PI);
        prop_assert!((turns - turns.round()).abs() < 1e-9 * (1.0 + a.abs()), "{turns}");
    }

    #[test]
    fn wrap_is_the_identity_in_range(a in -PI..=PI) {
        prop_assume!(a > -PI);
        prop_assert_eq!(wrap_angle(a).to_bits(), a.to_bits());
    }

    #[test]
    fn f32_wrap_lands_in_range(a in -1e4f32..1e4) {
        let w = wrap_angle(a);
        prop_assert!(w > -core::f32::consts::PI && w <= core::f32::consts::PI);
    }

    #[test]
    fn error_is_the_offset_in_the_robot_frame(
        x in -10.0f64..10.0, y in -10.0f64..10.0, th in -20.0f64..20.0,
        dx in -1.0f64..1.0, dy in -1.0f64..1.0, dth in -3.0f64..3.0,
    ) {
        let q = Pose::new(x, y, th);
        let e = tracking_error(&Pose::new(x + dx, y + dy, th + dth), &q);
        // A rotation keeps lengths...
        let (d, n) = ((dx * dx + dy * dy).sqrt(), (e[0] * e[0] + e[1] * e[1]).sqrt());
        prop_assert!((d - n).abs() < 1e-12);
        // ...and rotating e back by θ gives the world offset.
        let (c, s) = (th.cos(), th.sin());
        prop_assert!((c * e[0] - s * e[1] - dx).abs() < 1e-12);
        prop_assert!((s * e[0] + c * e[1] - dy).abs() < 1e-12);
        prop_assert!((e[2] - dth).abs() < 1e-12);
    }
}

#[test]
fn wrap_boundaries() {
    assert_eq!(wrap_angle(PI), PI);
    assert_eq!(wrap_angle(-PI), PI);
    assert_eq!(wrap_angle(3.0 * PI), PI);
    assert!((wrap_angle(-3.0 * PI) - PI).abs() < 1e-15);
    assert_eq!(wrap_angle(0.0), 0.0);
    assert!(wrap_angle(f64::NAN).is_nan());
    assert!(wrap_angle(f64::INFINITY).is_nan());
    let w = wrap_angle(1e300);
    assert!(w > -PI && w <= PI);
}

#[test]
fn reference_ahead_and_left() {
    // Robot at the origin facing +y; reference 1 m ahead (at +y) and 0.5 m
    // to its left (at −x), facing −x.
    let q = Pose::new(0.0, 0.0, PI / 2.0);
    let e = tracking_error(&Pose::new(-0.5, 1.0, PI), &q);
    assert!((e[0] - 1.0).abs() < 1e-15 && (e[1] - 0.5).abs() < 1e-15);
    assert!((e[2] - PI / 2.0).abs() < 1e-15);
    // Heading error across the ±π seam takes the short way round.
    let e = tracking_error(
        &Pose::new(0.0, 0.0, PI - 0.1),
        &Pose::new(0.0, 0.0, -PI + 0.1),
    );
    assert!((e[2] + 0.2).abs() < 1e-12, "{}", e[2]);
}
