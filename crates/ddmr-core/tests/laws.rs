//! The comparison laws: their formulas, their validation, and convergence
//! of every law on every reference without wheel limits.

// The truth is computed independently, with std's own float functions:
// the core's float rules (clippy.toml) bind the core, not its checks.
#![allow(clippy::disallowed_methods)]

use ddmr_core::law::{kanayama, matrix_gain, ramsete};
use ddmr_core::{
    Controller, Error, Gains, Law, Pose, Robot, Simulation, TrackingError, Trajectory,
};
use nalgebra::Matrix2x3;

#[test]
fn kanayama_and_ramsete_are_their_papers_formulas() {
    let e = TrackingError::new(0.1, -0.05, 0.3);
    let (v_r, w_r) = (0.3, 0.2);
    let u = kanayama(&e, v_r, w_r, 10.0, 64.0, 16.0);
    assert!((u[0] - (v_r * 0.3f64.cos() + 10.0 * 0.1)).abs() < 1e-15);
    assert!((u[1] - (w_r + v_r * (64.0 * -0.05 + 16.0 * 0.3f64.sin()))).abs() < 1e-15);
    let u = ramsete(&e, v_r, w_r, 2.0, 0.7);
    let k = 2.0 * 0.7 * (w_r * w_r + 2.0 * v_r * v_r).sqrt();
    assert!((u[0] - (v_r * 0.3f64.cos() + k * 0.1)).abs() < 1e-15);
    let w = w_r + k * 0.3 + 2.0 * v_r * (0.3f64.sin() / 0.3) * -0.05;
    assert!((u[1] - w).abs() < 1e-15);
    // sinc(0) = 1: no 0/0 on the reference's heading.
    let u0 = ramsete(&TrackingError::new(0.0, 0.1, 0.0), v_r, w_r, 2.0, 0.7);
    assert!((u0[1] - (w_r + 2.0 * v_r * 0.1)).abs() < 1e-15);
}

#[test]
fn the_paper_law_is_a_matrix_gain() {
    let (v_r, w_r) = (-0.2, 0.4);
    let g = Gains::pole_placement(0.7, 2.0).unwrap();
    let k = g.at(v_r, w_r);
    let m = Matrix2x3::new(k.k1, 0.0, 0.0, 0.0, -k.k2, k.k3);
    let e = TrackingError::new(0.03, -0.02, 0.1);
    let a = Law::from(g).command(&e, v_r, w_r);
    let b = matrix_gain(&e, v_r, w_r, &m);
    assert!((a - b).norm() < 1e-15, "{a:?} vs {b:?}");
}

#[test]
fn law_parameters_are_validated() {
    let name = |e: Error| match e {
        Error::InvalidParameter { name, .. } => name,
        other => panic!("{other:?}"),
    };
    assert_eq!(name(Law::kanayama(0.0, 1.0, 1.0).unwrap_err()), "kx");
    assert_eq!(name(Law::kanayama(1.0, f64::NAN, 1.0).unwrap_err()), "ky");
    assert_eq!(name(Law::kanayama(1.0, 1.0, -1.0).unwrap_err()), "kth");
    assert_eq!(name(Law::ramsete(0.0, 0.7).unwrap_err()), "b");
    assert_eq!(name(Law::ramsete(2.0, 1.5).unwrap_err()), "zeta");
    let mut k = Matrix2x3::zeros();
    k[(1, 2)] = f64::INFINITY;
    assert_eq!(name(Law::matrix_gain(k).unwrap_err()), "K");
    assert!(Law::<f64>::ramsete(2.0, 1.0).is_ok());
}

fn references() -> Vec<(&'static str, Trajectory<f64>, Pose<f64>)> {
    vec![
        (
            "circle",
            Trajectory::circle(1.0, 0.2, 0.0, 0.0, 0.0, false).unwrap(),
            Pose::new(1.05, -0.1, 1.8),
        ),
        (
            "figure-eight",
            Trajectory::klancar_figure_eight(),
            Pose::new(1.1, 0.8, 0.0),
        ),
        (
            "lemniscate",
            Trajectory::lemniscate(1.0, 40.0, 0.0, 0.0).unwrap(),
            Pose::new(1.05, 0.1, 1.3),
        ),
    ]
}

/// Max position error over the last `tail` seconds of a `seconds` run.
fn residual(
    law: Law<f64>,
    traj: Trajectory<f64>,
    q0: Pose<f64>,
    dt: f64,
    seconds: f64,
    tail: f64,
) -> (f64, f64) {
    let robot = Robot::turtlebot3_burger().unlimited();
    let ctl = Controller::new(robot, law, traj, dt).unwrap();
    let mut sim = Simulation::new(ctl, q0).unwrap();
    let n = (seconds / dt).round() as usize;
    let from = n - (tail / dt).round() as usize;
    let (mut worst, mut heading) = (0.0f64, 0.0f64);
    for k in 0..=n {
        let e = sim.step().unwrap().command.e;
        if k >= from {
            worst = worst.max((e[0] * e[0] + e[1] * e[1]).sqrt());
            heading = heading.max(e[2].abs());
        }
    }
    (worst, heading)
}

fn laws() -> Vec<(&'static str, Law<f64>)> {
    vec![
        ("eq. (17)", Gains::pole_placement(0.7, 2.0).unwrap().into()),
        ("scheduled", Gains::scheduled(0.9, 85.0).unwrap().into()),
        ("Kanayama", Law::kanayama(10.0, 64.0, 16.0).unwrap()),
        ("RAMSETE", Law::ramsete(2.0, 0.7).unwrap()),
    ]
}

/// From 0.1 m off (and up to 1.1 rad), every law brings the error down to
/// a residual below 2 % of the initial offset and keeps it there.
#[test]
fn every_law_converges_on_every_reference_without_limits() {
    for (rname, traj, q0) in references() {
        for (lname, law) in laws() {
            let (pos, head) = residual(law, traj, q0, 0.01, 120.0, 30.0);
            assert!(
                pos < 2e-3 && head < 1e-2,
                "{lname} on {rname}: |e| = {pos:e}, |e3| = {head:e}"
            );
        }
    }
}

/// What remains is the zero-order hold: the command is held over each
/// 10 ms step while the reference turns, a lag proportional to dt. Halving
/// dt halves the residual of the softest law (RAMSETE, b = 2).
#[test]
fn the_residual_is_the_zero_order_hold_and_shrinks_with_dt() {
    let (_, traj, q0) = references().remove(1);
    let law = Law::ramsete(2.0, 0.7).unwrap();
    let coarse = residual(law, traj, q0, 0.01, 90.0, 30.0).0;
    let fine = residual(law, traj, q0, 0.005, 90.0, 30.0).0;
    let ratio = coarse / fine;
    assert!(
        (1.8..2.2).contains(&ratio),
        "residual {coarse:e} → {fine:e}, ratio {ratio}"
    );
}
