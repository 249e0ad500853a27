//! The emulator's drive and plant model: closed forms, and no heap.
//!
//! Truths: a clamped torque is a constant acceleration, which semi-implicit
//! Euler integrates exactly (v = a·t; x = a·h²·k(k+1)/2 after k substeps);
//! a robot at constant wheel speeds drives an exact arc; held speeds make
//! the same motion however the span is cut into ticks.

use ddmr_core::drive::{
    move_axis, AxisTick, DriveParams, GroundTruth, HeldSpan, VelocityLoop, INTEGRATOR_DECAY,
};
use ddmr_core::{math, Pose, Robot};
mod common;
use common::counting::{allocations_during, Counting};

#[global_allocator]
static GLOBAL: Counting = Counting;

fn odrive() -> DriveParams<f64> {
    // ODrive's defaults; a 5065-class rotor.
    DriveParams::new(1.0 / 6.0, 2.0 / 6.0, 0.04, 1e-4, 0.0, 1.0, 1.0 / 8000.0).unwrap()
}

#[test]
fn a_clamped_torque_accelerates_exactly() {
    let p = odrive();
    let mut lp = VelocityLoop::default();
    let t_max = 10.0 * 0.04;
    let a = t_max / (core::f64::consts::TAU * p.inertia());
    let h = 1.0 / 8000.0;
    for k in 1..=40u32 {
        lp.step(&p, 10.0, h, 0.0, 10.0);
        assert!(lp.limited && lp.torque == t_max);
        let kf = f64::from(k);
        assert!((lp.vel - a * h * kf).abs() <= 1e-12 * a * h * kf);
        let x = a * h * h * kf * (kf + 1.0) / 2.0;
        assert!((lp.pos - x).abs() <= 1e-12 * x);
    }
    assert_eq!(lp.integrator, 0.0);
    lp.integrator = 1.0;
    lp.step(&p, 10.0, h, 0.0, 10.0);
    assert_eq!(lp.integrator, INTEGRATOR_DECAY);
    // Backwards, the clamp takes the torque's sign.
    lp.step(&p, -1e3, h, 0.0, 10.0);
    assert_eq!(lp.torque, -t_max);
}

#[test]
fn a_tick_is_cut_into_substeps_no_longer_than_the_current_loops_period() {
    let p = odrive();
    let (mut one, mut eight) = (VelocityLoop::default(), VelocityLoop::default());
    one.step(&p, 0.3, 0.001, 0.0, 10.0);
    for _ in 0..8 {
        eight.step(&p, 0.3, 0.001 / 8.0, 0.0, 10.0);
    }
    assert_eq!(one, eight);
}

#[test]
fn constant_wheel_speeds_drive_an_exact_arc() {
    let robot = Robot::<f64>::turtlebot3_burger();
    let mut truth = GroundTruth::new(robot, Pose::new(0.0, 0.0, 0.0), (1.0, 1.0)).unwrap();
    let (wr, wl) = (6.0, 4.0);
    let (r, b) = (robot.wheel_radius(), robot.half_track());
    let (v, w) = (r * (wr + wl) / 2.0, r * (wr - wl) / (2.0 * b));
    for _ in 0..1000 {
        truth.advance(wr, wl, 0.001);
    }
    let th = w * 1.0;
    let (x, y) = (v / w * math::sin(th), v / w * (1.0 - math::cos(th)));
    assert!((truth.pose[0] - x).abs() < 1e-12 && (truth.pose[1] - y).abs() < 1e-12);
    assert!((truth.pose[2] - th).abs() < 1e-12);
    assert!((truth.distance - v).abs() < 1e-12);
}

#[test]
fn a_mirrored_geared_motor_turns_its_wheel_backwards_by_the_ratio() {
    let robot = Robot::<f64>::turtlebot3_burger();
    let start = Pose::new(0.0, 0.0, 0.0);
    let mut truth = GroundTruth::new(robot, start, (1.0, 1.0)).unwrap();
    let mut span = HeldSpan::new(10.0, (1, -1)).unwrap();
    let cmd = AxisTick {
        setpoint: 10.0,
        armed: true,
        current_limit: 10.0,
    };
    for _ in 0..1000 {
        let m = move_axis::<f64>(None, &cmd, 0.001);
        span.add(&mut truth, (m.vel, m.vel), 0.001);
    }
    span.flush(&mut truth);
    // One wheel turn a second each, opposite ways: a spin in place.
    let (r, b) = (robot.wheel_radius(), robot.half_track());
    let theta = r * 4.0 * core::f64::consts::PI / (2.0 * b);
    assert!(truth.pose[0].abs() < 1e-12 && truth.pose[1].abs() < 1e-12);
    assert!((truth.pose[2] - theta).abs() <= 1e-12 * theta);
}

#[test]
fn a_disarmed_axis_is_braked_and_its_loop_cleared() {
    let p = odrive();
    let mut lp = VelocityLoop::default();
    let armed = AxisTick {
        setpoint: 1.0,
        armed: true,
        current_limit: 10.0,
    };
    move_axis(Some((&p, &mut lp)), &armed, 0.01);
    assert!(lp.vel > 0.0 && lp.pos > 0.0);
    let pos = lp.pos;
    let idle = AxisTick {
        armed: false,
        ..armed
    };
    let m = move_axis(Some((&p, &mut lp)), &idle, 0.01);
    assert_eq!((m.vel, m.turns), (0.0, 0.0));
    assert_eq!(
        (lp.vel, lp.integrator, lp.torque, lp.pos),
        (0.0, 0.0, 0.0, pos)
    );
}

#[test]
fn bad_parameters_are_refused_by_name() {
    let e = DriveParams::<f64>::new(0.0, 0.0, 0.04, 1e-4, 0.0, 1.0, 1e-4).unwrap_err();
    assert_eq!(e.to_string(), "vel_gain must be finite and > 0, got 0");
    let e = DriveParams::<f64>::new(1.0, -1.0, 0.04, 1e-4, 0.0, 1.0, 1e-4).unwrap_err();
    assert_eq!(
        e.to_string(),
        "vel_integrator_gain must be finite and >= 0, got -1"
    );
    let e = HeldSpan::<f64>::new(1.0, (1, 2)).unwrap_err();
    assert_eq!(e.to_string(), "directions.left must be 1 or -1, got 2");
    let robot = Robot::<f64>::turtlebot3_burger();
    let e = GroundTruth::new(robot, Pose::new(0.0, 0.0, 0.0), (1.0, 0.0)).unwrap_err();
    assert_eq!(
        e.to_string(),
        "radius_scale.left must be finite and > 0, got 0"
    );
}

#[test]
fn zero_allocations_over_1e5_ticks_of_both_axes_and_the_plant() {
    let (allocations, pose) = allocations_during(|| {
        let p = odrive();
        let robot = Robot::<f32>::turtlebot3_burger();
        let mut truth = GroundTruth::new(robot, Pose::new(0.0, 0.0, 0.0), (1.0, 1.0)).unwrap();
        let mut span = HeldSpan::new(1.0f64, (1, -1)).unwrap();
        let mut truth64 = GroundTruth::new(
            Robot::turtlebot3_burger(),
            Pose::new(0.0, 0.0, 0.0),
            (1.0, 1.0),
        )
        .unwrap();
        let (mut r, mut l) = (VelocityLoop::default(), VelocityLoop::default());
        for k in 0..100_000u32 {
            let sp = if k % 2000 < 1000 { 1.0 } else { -0.5 };
            let cmd = AxisTick {
                setpoint: sp,
                armed: true,
                current_limit: 10.0,
            };
            let mr = move_axis(Some((&p, &mut r)), &cmd, 0.001);
            let ml = move_axis(Some((&p, &mut l)), &cmd, 0.001);
            span.add(&mut truth64, (mr.vel, ml.vel), 0.001);
            truth.advance(1.0, 0.5, 0.001);
        }
        span.flush(&mut truth64);
        (truth.pose, truth64.pose)
    });
    assert_eq!(allocations, 0, "allocations during 10⁵ ticks");
    assert!(pose.0[0] != 0.0 && pose.1[2] != 0.0);
}

/// Ticks in 36 h and in one day at the loop's Ts = 10 ms.
const LONG_HOLDS: [u64; 2] = [36 * 3600 * 100, 86_400 * 100];

/// A span held for `n` ticks of `dt`, flushed, against one RK4 step over the
/// exact `n·dt` (the product in `f64`, rounded to `T` once): the same motion
/// bit for bit, so the span is counted, not summed (a running `f32` sum of
/// 10 ms runs at 78 % of real time past 2^16 s, and stops at 2^18 s).
fn held_for<T: ddmr_core::real::Real>(n: u64, dt: T) -> (GroundTruth<T>, GroundTruth<T>) {
    let robot = Robot::<T>::turtlebot3_burger();
    let start = Pose::new(T::ZERO, T::ZERO, T::ZERO);
    let one = (T::ONE, T::ONE);
    let (mut held, mut once) = (
        GroundTruth::new(robot, start, one).unwrap(),
        GroundTruth::new(robot, start, one).unwrap(),
    );
    let mut span = HeldSpan::new(T::ONE, (1, 1)).unwrap();
    let speeds = (T::HALF, T::HALF * T::HALF);
    for _ in 0..n {
        span.add(&mut held, speeds, dt);
    }
    span.flush(&mut held);
    let exact = T::of_f64(n as f64 * dt.widen());
    let k = T::ONE * (T::TAU / T::ONE);
    once.advance(speeds.0 * k, speeds.1 * k, exact);
    (held, once)
}

#[test]
fn a_span_held_for_36_hours_or_a_day_is_exactly_k_ticks_long() {
    for n in LONG_HOLDS {
        let (held, once) = held_for(n, 0.01f64);
        assert_eq!(
            (held.pose, held.distance),
            (once.pose, once.distance),
            "f64, {n} ticks"
        );
        let (held, once) = held_for(n, 0.01f32);
        assert_eq!(
            (held.pose, held.distance),
            (once.pose, once.distance),
            "f32, {n} ticks"
        );
    }
}
