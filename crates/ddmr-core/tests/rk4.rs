//! RK4 against the exact solution of the unicycle under constant inputs.

// The truth is computed independently, with std's own float functions:
// the core's float rules (clippy.toml) bind the core, not its checks.
#![allow(clippy::disallowed_methods)]

use ddmr_core::integrate::rk4_step;
use ddmr_core::kinematics::Unicycle;
use ddmr_core::{BodySpeed, Pose};

/// The exact arc from `q0` after time `t` at constant (v, ω), written from
/// the textbook form x = x0 + (v/ω)(sin(θ0 + ωt) − sin θ0), independently of
/// the core's chord form.
fn exact_arc(q0: Pose<f64>, v: f64, w: f64, t: f64) -> Pose<f64> {
    let th = q0[2] + w * t;
    Pose::new(
        q0[0] + v / w * (th.sin() - q0[2].sin()),
        q0[1] - v / w * (th.cos() - q0[2].cos()),
        th,
    )
}

fn integrate(q0: Pose<f64>, v: f64, w: f64, dt: f64, steps: usize) -> Pose<f64> {
    let u = BodySpeed::new(v, w);
    (0..steps).fold(q0, |q, _| rk4_step(&Unicycle, &q, &u, dt))
}

fn position_error(a: &Pose<f64>, b: &Pose<f64>) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

#[test]
fn matches_exact_arc_to_1e_12_after_10_s() {
    let q0 = Pose::new(0.2, -0.1, 0.4);
    let (v, w, dt) = (0.3, 0.7, 0.01);
    let q = integrate(q0, v, w, dt, 1000);
    let exact = exact_arc(q0, v, w, 10.0);
    let err = position_error(&q, &exact);
    assert!(err < 1e-12, "position error {err:e} m");
    assert!((q[2] - exact[2]).abs() < 1e-12);
}

#[test]
fn error_shrinks_sixteenfold_when_dt_halves() {
    // ω = 2.84 rad/s (TurtleBot3 Burger's top turn rate) over 10 s: large
    // enough a truncation error to stand above rounding.
    let q0 = Pose::new(0.0, 0.0, 0.0);
    let (v, w, t) = (0.22, 2.84, 10.0);
    let exact = exact_arc(q0, v, w, t);
    let errs: Vec<f64> = [0.04, 0.02, 0.01]
        .iter()
        .map(|&dt| position_error(&integrate(q0, v, w, dt, (t / dt).round() as usize), &exact))
        .collect();
    for pair in errs.windows(2) {
        let ratio = pair[0] / pair[1];
        assert!(
            (13.0..19.0).contains(&ratio),
            "error ratio {ratio} for errors {errs:?}"
        );
    }
}

#[test]
fn f32_tracks_the_exact_arc_to_single_precision() {
    let (v, w, dt) = (0.3f32, 0.7f32, 0.01f32);
    let u = BodySpeed::new(v, w);
    let q = (0..1000).fold(Pose::new(0.0f32, 0.0, 0.0), |q, _| {
        rk4_step(&Unicycle, &q, &u, dt)
    });
    let exact = exact_arc(Pose::new(0.0, 0.0, 0.0), 0.3, 0.7, 10.0);
    let err = ((q[0] as f64 - exact[0]).powi(2) + (q[1] as f64 - exact[1]).powi(2)).sqrt();
    // 1000 steps of f32 rounding on values of order 0.4 m.
    assert!(err < 2e-5, "f32 error {err:e} m");
}
