//! Metrics against closed forms.

// The truth is computed independently, with std's own float functions:
// the core's float rules (clippy.toml) bind the core, not its checks.
#![allow(clippy::disallowed_methods)]

use ddmr_core::metrics::{settling_time, Accumulator};
use ddmr_core::{Pose, TrackingError, WheelSpeeds};

#[test]
fn integrals_of_a_linear_ramp_are_exact_under_the_trapezoid_rule() {
    // Position error s(t) = t on [0, 2] (e1 = t, e2 = 0): IAE = 2, ITAE = 8/3
    // (the trapezoid rule is exact for IAE on a ramp, and ITAE = ∫t² picks up
    // dt²/6 per unit length).
    let dt = 0.01;
    let mut acc = Accumulator::new(dt);
    for k in 0..=200 {
        let t = k as f64 * dt;
        let e = TrackingError::new(t, 0.0, -0.5 * t);
        acc.push(
            t,
            &e,
            &Pose::new(1.0, 2.0, 0.0),
            &Pose::new(1.0 - t, 2.0, 0.5 * t),
            &WheelSpeeds::new(t, -3.0 * t),
            k % 4 == 0,
        );
    }
    let m = acc.finish();
    assert!((m.position.iae - 2.0).abs() < 1e-12);
    assert!(
        (m.position.itae - (8.0 / 3.0 + 2.0 * dt * dt / 6.0)).abs() < 1e-9,
        "{}",
        m.position.itae
    );
    assert!((m.position.ise - (8.0 / 3.0 + 2.0 * dt * dt / 6.0)).abs() < 1e-9);
    assert!((m.heading.iae - 1.0).abs() < 1e-12);
    assert!((m.position.max - 2.0).abs() < 1e-15 && (m.final_position - 2.0).abs() < 1e-15);
    assert!((m.mean_e[0] - 1.0).abs() < 1e-12 && (m.mean_e[2] + 0.5).abs() < 1e-12);
    assert!((m.mean_world[0] - 1.0).abs() < 1e-12 && (m.mean_world[2] + 0.5).abs() < 1e-12);
    // RMS of t over 201 uniform samples on [0, 2]: sqrt(Σt²/201).
    let rms = ((0..=200).map(|k| (k as f64 * dt).powi(2)).sum::<f64>() / 201.0).sqrt();
    assert!((m.rms_position() - rms).abs() < 1e-12);
    assert_eq!(m.samples, 201);
    // 51 saturated samples (k = 0, 4, …, 200), but the last one's command is
    // never held within the run: 50 intervals of dt.
    assert!((m.time_saturated - 50.0 * dt).abs() < 1e-12);
    assert!((m.peak_wheel_speed - 6.0).abs() < 1e-12);
}

#[test]
fn settling_is_the_last_exit_from_the_band() {
    let dt = 0.1;
    // Peak 1.0 → band 0.02; the last sample above it is index 5.
    let s = [0.5, 1.0, 0.3, 0.01, 0.05, 0.03, 0.019, 0.0];
    assert!((settling_time(&s, dt, 0.02, 0.0) - 0.6).abs() < 1e-12);
    assert_eq!(settling_time(&[0.0; 5], dt, 0.02, 1e-9), 0.0);
    assert_eq!(
        settling_time(&[1.0, 0.5, 0.4], dt, 0.02, 0.0),
        f64::INFINITY
    );
    // The floor keeps rounding noise after convergence from counting.
    let noisy = [1e-12, 3e-12, 2e-12];
    assert_eq!(settling_time(&noisy, dt, 0.02, 1e-9), 0.0);
}

#[test]
fn a_run_saturated_throughout_is_saturated_for_its_duration() {
    // 1.0 s at dt = 0.01: 101 samples, 100 hold intervals.
    let dt = 0.01;
    let mut acc = Accumulator::new(dt);
    let zero = TrackingError::new(0.0, 0.0, 0.0);
    let q = Pose::new(0.0, 0.0, 0.0);
    for k in 0..=100 {
        acc.push(
            k as f64 * dt,
            &zero,
            &q,
            &q,
            &WheelSpeeds::new(1.0, 1.0),
            true,
        );
    }
    assert!((acc.finish().time_saturated - 1.0).abs() < 1e-12);
    // One sample: no interval at all.
    let mut one = Accumulator::new(dt);
    one.push(0.0, &zero, &q, &q, &WheelSpeeds::new(1.0, 1.0), true);
    assert_eq!(one.finish().time_saturated, 0.0);
}

#[test]
fn time_saturated_after_a_day_is_the_count_times_dt() {
    // Counted, then one product: a running f64 sum of 10 ms drifts from it
    // (by 6.6 µs over this day). One day only: a push costs a microsecond
    // in a debug build.
    let dt = 0.01;
    let zero = TrackingError::new(0.0, 0.0, 0.0);
    let q = Pose::new(0.0, 0.0, 0.0);
    for n in [86_400 * 100u64] {
        let mut acc = Accumulator::new(dt);
        for k in 0..n {
            acc.push(
                k as f64 * dt,
                &zero,
                &q,
                &q,
                &WheelSpeeds::new(1.0, 1.0),
                true,
            );
        }
        assert_eq!(
            acc.finish().time_saturated,
            (n - 1) as f64 * dt,
            "{n} samples"
        );
    }
}
