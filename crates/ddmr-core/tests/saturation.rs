//! Curvature-keeping wheel limits, through the kinematics.

use ddmr_core::kinematics::{body_to_wheels, wheels_to_body};
use ddmr_core::saturation::saturate;
use ddmr_core::{BodySpeed, Robot, WheelSpeeds};
use proptest::prelude::*;

proptest! {
    #[test]
    fn saturated_command_keeps_curvature_and_respects_the_limit(
        v in -2.0f64..2.0, w in -20.0f64..20.0, limit in 0.5f64..10.0,
        r in 0.01f64..0.5, b in 0.05f64..1.0,
    ) {
        let robot = Robot::new(r, b, Some(limit)).unwrap();
        let demand = BodySpeed::new(v, w);
        let wheels = body_to_wheels(&robot, &demand);
        let (out, sat) = saturate(&wheels, robot.max_wheel_speed());
        let peak = wheels[0].abs().max(wheels[1].abs());
        prop_assert_eq!(sat, peak > limit);
        prop_assert!(out[0].abs() <= limit * (1.0 + 1e-15) && out[1].abs() <= limit * (1.0 + 1e-15));
        if sat {
            // The larger wheel sits on the limit.
            prop_assert!((out[0].abs().max(out[1].abs()) - limit).abs() <= 1e-12 * limit);
        } else {
            prop_assert_eq!(out, wheels);
        }
        // Same arc: v·ω_out = ω·v_out (curvature ω/v unchanged, v = 0 too),
        // and the direction of travel is kept.
        let u = wheels_to_body(&robot, &out);
        let scale = v.abs().max(w.abs() * b) + 1e-300;
        prop_assert!((v * u[1] - w * u[0]).abs() <= 1e-12 * scale * scale / b.min(1.0));
        prop_assert!(u[0] * v >= 0.0 && u[1] * w >= 0.0);
    }
}

#[test]
fn no_limit_passes_through() {
    let w = WheelSpeeds::new(1e9, -1e9);
    assert_eq!(saturate(&w, None), (w, false));
}

#[test]
fn wheel_conversions_are_eqs_3_4_7() {
    let robot = Robot::<f64>::new(0.033, 0.08, None).unwrap();
    let w = body_to_wheels(&robot, &BodySpeed::new(0.2, 1.0));
    assert!((w[0] - (0.2 + 0.08) / 0.033).abs() < 1e-12);
    assert!((w[1] - (0.2 - 0.08) / 0.033).abs() < 1e-12);
    let u = wheels_to_body(&robot, &w);
    assert!((u[0] - 0.2).abs() < 1e-15 && (u[1] - 1.0).abs() < 1e-14);
    // Eq. (2): rev/s = v / (2πr).
    let rev = ddmr_core::kinematics::rad_to_rev(w[0]);
    assert!((rev - 0.28 / (2.0 * core::f64::consts::PI * 0.033)).abs() < 1e-12);
    assert!((ddmr_core::kinematics::rev_to_rad(rev) - w[0]).abs() < 1e-12);
}

#[test]
fn robot_parameters_are_validated() {
    use ddmr_core::Error;
    for bad in [0.0, -0.1, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let e = Robot::new(bad, 0.08, None).unwrap_err();
        assert!(matches!(
            e,
            Error::InvalidParameter {
                name: "wheel_radius",
                ..
            }
        ));
        let e = Robot::new(0.033, bad, None).unwrap_err();
        assert!(matches!(
            e,
            Error::InvalidParameter {
                name: "half_track",
                ..
            }
        ));
        let e = Robot::new(0.033, 0.08, Some(bad)).unwrap_err();
        assert!(matches!(
            e,
            Error::InvalidParameter {
                name: "max_wheel_speed",
                ..
            }
        ));
    }
    let b = Robot::<f64>::turtlebot3_burger();
    assert_eq!((b.wheel_radius(), b.half_track()), (0.033, 0.080));
    // Top speed 0.22 m/s at the wheel.
    assert!((b.max_wheel_speed().unwrap() * 0.033 - 0.22).abs() < 1e-15);
    // Casting to f32 validates again: 1e300 m overflows f32.
    let huge = Robot::new(1e300, 0.08, None).unwrap();
    assert!(huge.cast::<f32>().is_err());
}
