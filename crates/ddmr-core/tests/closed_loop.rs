//! Whole closed-loop runs: the paper's scenario and the figure-eight.

// The truth is computed independently, with std's own float functions:
// the core's float rules (clippy.toml) bind the core, not its checks.
#![allow(clippy::disallowed_methods)]

use ddmr_core::{
    Controller, Error, Gains, Law, Pose, Real, Robot, Simulation, StepRecord, Trajectory,
};

fn run<T: Real>(
    robot: Robot<T>,
    law: Law<T>,
    traj: Trajectory<T>,
    q0: Pose<T>,
    seconds: f64,
) -> Vec<StepRecord<T>> {
    let ctl = Controller::new(robot, law, traj, T::of_f64(0.01)).unwrap();
    let mut sim = Simulation::new(ctl, q0).unwrap();
    let n = (seconds / 0.01).round() as usize;
    (0..=n).map(|_| sim.step().unwrap()).collect()
}

fn pos_err<T: Real>(r: &StepRecord<T>) -> f64 {
    let (e1, e2) = (r.command.e[0].widen(), r.command.e[1].widen());
    (e1 * e1 + e2 * e2).sqrt()
}

fn paper<T: Real>() -> Vec<StepRecord<T>> {
    let c = T::of_f64;
    run(
        Robot::turtlebot3_burger(),
        Gains::pole_placement(c(0.6), c(2.0)).unwrap().into(),
        Trajectory::constant(c(0.01), c(0.02), Pose::zeros()).unwrap(),
        Pose::new(T::ZERO, T::ZERO, c(0.78)),
        20.0,
    )
}

#[test]
fn paper_scenario_converges() {
    let recs = paper::<f64>();
    assert!(
        (recs[0].command.e[2] + 0.78).abs() < 1e-15,
        "starts 0.78 rad off"
    );
    let last = recs.last().unwrap();
    assert!(
        pos_err(last) < 1e-9,
        "final position error {:e}",
        pos_err(last)
    );
    assert!(
        last.command.e[2].abs() < 1e-9,
        "final heading error {:e}",
        last.command.e[2]
    );
    // Past the transient the error only shrinks: each 2 s window's peak is
    // below the one before.
    let peaks: Vec<f64> = recs[200..]
        .chunks(200)
        .map(|w| w.iter().map(pos_err).fold(0.0, f64::max))
        .collect();
    assert!(peaks.windows(2).all(|p| p[1] < p[0]), "{peaks:?}");
    assert!(recs.iter().all(|r| !r.command.saturated));
}

#[test]
fn paper_scenario_converges_in_f32() {
    let last = *paper::<f32>().last().unwrap();
    assert!(pos_err(&last) < 1e-5, "{:e}", pos_err(&last));
    assert!(last.command.e[2].abs() < 1e-4);
}

fn slow_figure_eight<T: Real>(period: f64, seconds: f64) -> Vec<StepRecord<T>> {
    let c = T::of_f64;
    run(
        Robot::turtlebot3_burger(),
        Gains::scheduled(c(0.9), c(85.0)).unwrap().into(),
        Trajectory::figure_eight(c(1.1), c(0.9), c(0.7), c(0.7), c(period)).unwrap(),
        Pose::new(c(1.1), c(0.8), T::ZERO),
        seconds,
    )
}

#[test]
fn figure_eight_within_burger_limits_converges() {
    let recs = slow_figure_eight::<f64>(60.0, 60.0);
    let last = recs.last().unwrap();
    assert!(
        pos_err(last) < 1e-4,
        "final position error {:e}",
        pos_err(last)
    );
    assert!(last.command.e[2].abs() < 1e-3);
    // Only the initial 0.1 m offset needs more than the wheels can give.
    assert!(recs[1000..].iter().all(|r| !r.command.saturated));
    let f32_last = *slow_figure_eight::<f32>(60.0, 60.0).last().unwrap();
    assert!(
        pos_err(&f32_last) < 1e-4,
        "f32 final position error {:e}",
        pos_err(&f32_last)
    );
}

#[test]
fn pole_placement_tracks_the_figure_eight_too() {
    let c = f64::of_f64;
    let recs = run(
        Robot::turtlebot3_burger(),
        Gains::pole_placement(c(0.9), c(2.0)).unwrap().into(),
        Trajectory::figure_eight(1.1, 0.9, 0.7, 0.7, 60.0).unwrap(),
        Pose::new(1.1, 0.8, 0.0),
        60.0,
    );
    assert!(
        pos_err(recs.last().unwrap()) < 1e-3,
        "{:e}",
        pos_err(recs.last().unwrap())
    );
}

#[test]
fn saturation_keeps_the_commanded_curvature() {
    let robot = Robot::<f64>::turtlebot3_burger();
    let recs = slow_figure_eight::<f64>(30.0, 30.0);
    let limit = robot.max_wheel_speed().unwrap();
    let saturated: Vec<_> = recs.iter().filter(|r| r.command.saturated).collect();
    assert!(
        saturated.len() > 100,
        "Klančar's 0.33 m/s figure-eight saturates a Burger"
    );
    for r in saturated {
        let (d, u) = (r.command.u_cmd, r.u);
        // Scaled, not clipped: u = s·demand for one s in (0, 1).
        let s = u[0] / d[0];
        assert!(s > 0.0 && s < 1.0);
        assert!(
            (u[1] - s * d[1]).abs() < 1e-12 * (1.0 + d[1].abs()),
            "{d:?} → {u:?}"
        );
        let peak = r.command.wheel[0].abs().max(r.command.wheel[1].abs());
        assert!((peak - limit).abs() < 1e-12);
    }
}

#[test]
fn bad_runtime_input_is_refused_and_leaves_state_alone() {
    let ctl = Controller::new(
        Robot::turtlebot3_burger(),
        Gains::explicit(1e308, 1.0, 1.0).unwrap().into(),
        Trajectory::line(0.1, 0.0, 0.0, 0.0).unwrap(),
        0.01,
    )
    .unwrap();
    assert_eq!(
        ctl.step(&Pose::new(f64::NAN, 0.0, 0.0), 0.0).unwrap_err(),
        Error::NonFinite {
            what: "measured pose"
        }
    );
    assert_eq!(
        ctl.step(&Pose::zeros(), f64::INFINITY).unwrap_err(),
        Error::NonFinite { what: "time" }
    );
    // k1·e1 overflows: refused, not passed on to the wheels.
    let mut sim = Simulation::new(ctl, Pose::new(-10.0, 0.0, 0.0)).unwrap();
    let e = sim.step().unwrap_err();
    assert_eq!(
        e,
        Error::NonFinite {
            what: "wheel-speed command"
        }
    );
    assert_eq!(
        (sim.pose(), sim.step_index()),
        (Pose::new(-10.0, 0.0, 0.0), 0)
    );
    assert!(Controller::new(
        Robot::turtlebot3_burger(),
        Gains::scheduled(0.5, 1.0).unwrap().into(),
        Trajectory::klancar_figure_eight(),
        0.0
    )
    .is_err());
}
