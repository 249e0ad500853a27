//! An error's fields are the data the binding raises from: the name and
//! range of the refused parameter, and the value when one was kept.

use ddmr_core::{Controller, Error, Gains, Pose, Robot, Trajectory};

#[test]
fn a_range_error_keeps_name_range_and_value() {
    let e = Robot::<f64>::new(-0.5, 0.08, None).unwrap_err();
    assert_eq!(
        (e.name(), e.allowed(), e.value()),
        ("wheel_radius", "finite and > 0", Some(-0.5))
    );
    assert_eq!(
        e.to_string(),
        "wheel_radius must be finite and > 0, got -0.5"
    );
    let e = Gains::<f32>::pole_placement(1.5, 2.0).unwrap_err();
    assert_eq!((e.name(), e.allowed()), ("zeta", "in (0, 1]"));
    assert_eq!(e.value(), Some(1.5));
}

#[test]
fn a_non_finite_runtime_value_is_named_without_a_value() {
    let ctl = Controller::new(
        Robot::turtlebot3_burger(),
        Gains::pole_placement(0.6, 2.0).unwrap().into(),
        Trajectory::line(0.1, 0.0, 0.0, 0.0).unwrap(),
        0.01,
    )
    .unwrap();
    let e = ctl.step(&Pose::new(0.0, f64::NAN, 0.0), 0.0).unwrap_err();
    assert_eq!(
        e,
        Error::NonFinite {
            what: "measured pose"
        }
    );
    assert_eq!(
        (e.name(), e.allowed(), e.value()),
        ("measured pose", "finite", None)
    );
}
