//! Reference trajectories against their defining equations, and the
//! unicycle: a reference the robot can follow exactly must satisfy eq. (9).

// The truth is computed independently, with std's own float functions:
// the core's float rules (clippy.toml) bind the core, not its checks.
#![allow(clippy::disallowed_methods)]

use core::f64::consts::PI;
use ddmr_core::integrate::rk4_step;
use ddmr_core::kinematics::Unicycle;
use ddmr_core::tracking::wrap_angle;
use ddmr_core::{BodySpeed, Pose, Trajectory};

fn all() -> Vec<(&'static str, Trajectory<f64>)> {
    vec![
        (
            "constant",
            Trajectory::constant(0.3, -0.4, Pose::new(1.0, 2.0, 0.5)).unwrap(),
        ),
        ("line", Trajectory::line(0.2, 2.0, -1.0, 0.5).unwrap()),
        (
            "circle",
            Trajectory::circle(1.5, 0.25, 0.3, -0.2, 1.0, false).unwrap(),
        ),
        (
            "circle cw",
            Trajectory::circle(0.8, 0.2, 0.0, 0.0, 0.0, true).unwrap(),
        ),
        (
            "circle reverse",
            Trajectory::circle(0.8, -0.2, 0.0, 0.0, 0.3, false).unwrap(),
        ),
        ("figure-eight", Trajectory::klancar_figure_eight()),
        (
            "lemniscate",
            Trajectory::lemniscate(1.2, 40.0, 0.5, -0.5).unwrap(),
        ),
    ]
}

/// Central differences of the sampled pose equal (v cos θ, v sin θ, ω).
#[test]
fn every_reference_is_a_unicycle_motion() {
    let h = 1e-5;
    for (name, traj) in all() {
        for i in 0..200 {
            let t = 0.37 * i as f64;
            let (a, b, m) = (traj.sample(t - h), traj.sample(t + h), traj.sample(t));
            let dx = (b.pose[0] - a.pose[0]) / (2.0 * h);
            let dy = (b.pose[1] - a.pose[1]) / (2.0 * h);
            let dth = wrap_angle(b.pose[2] - a.pose[2]) / (2.0 * h);
            let th = m.pose[2];
            let tol = 1e-6;
            assert!(
                (dx - m.v * th.cos()).abs() < tol,
                "{name} t={t}: ẋ {dx} vs {}",
                m.v * th.cos()
            );
            assert!(
                (dy - m.v * th.sin()).abs() < tol,
                "{name} t={t}: ẏ {dy} vs {}",
                m.v * th.sin()
            );
            assert!((dth - m.w).abs() < tol, "{name} t={t}: θ̇ {dth} vs {}", m.w);
        }
    }
}

#[test]
fn figure_eight_is_klancars() {
    let traj = Trajectory::klancar_figure_eight();
    for i in 0..100 {
        let t = 0.61 * i as f64;
        let r = traj.sample(t);
        let om = 2.0 * PI / 30.0;
        assert!((r.pose[0] - (1.1 + 0.7 * (om * t).sin())).abs() < 1e-14);
        assert!((r.pose[1] - (0.9 + 0.7 * (2.0 * om * t).sin())).abs() < 1e-14);
    }
    // Peak speed 0.7·Ω·√5 = 0.328 m/s at t = 0.
    let v0 = traj.sample(0.0).v;
    assert!((v0 - 0.7 * 2.0 * PI / 30.0 * 5f64.sqrt()).abs() < 1e-15);
}

#[test]
fn lemniscate_satisfies_gerono_equation() {
    let a = 1.2;
    let traj = Trajectory::lemniscate(a, 40.0, 0.5, -0.5).unwrap();
    for i in 0..100 {
        let r = traj.sample(0.53 * i as f64);
        let (x, y) = (r.pose[0] - 0.5, r.pose[1] + 0.5);
        assert!((x.powi(4) - a * a * (x * x - y * y)).abs() < 1e-13);
    }
}

#[test]
fn circle_stays_on_its_circle() {
    let traj = Trajectory::circle(1.5, 0.25, 0.3, -0.2, 1.0, true).unwrap();
    for i in 0..100 {
        let r = traj.sample(1.7 * i as f64);
        let d = ((r.pose[0] - 0.3).powi(2) + (r.pose[1] + 0.2).powi(2)).sqrt();
        assert!((d - 1.5).abs() < 1e-14);
        assert_eq!((r.v, r.w), (0.25, -0.25 / 1.5));
    }
}

/// The constant reference is the exact arc: RK4 at a fine step lands on it.
#[test]
fn constant_reference_is_the_integrated_unicycle() {
    let start = Pose::new(1.0, 2.0, 0.5);
    let traj = Trajectory::constant(0.3, -0.4, start).unwrap();
    let u = BodySpeed::new(0.3, -0.4);
    let mut q = start;
    for _ in 0..10_000 {
        q = rk4_step(&Unicycle, &q, &u, 0.01);
    }
    let r = traj.sample(100.0);
    assert!((q - r.pose).norm() < 1e-11, "{:?} vs {:?}", q, r.pose);
    // ω = 0 and tiny ω are well-conditioned (the chord form has no 1/ω,
    // where (v/ω)(sin(θ0 + ωt) − sin θ0) would lose 7 digits at ω = 1e-9).
    let line = Trajectory::constant(0.3, 0.0, start).unwrap().sample(10.0);
    assert!((line.pose[0] - (1.0 + 3.0 * 0.5f64.cos())).abs() < 1e-15);
    let tiny = Trajectory::constant(0.3, 1e-9, start).unwrap().sample(10.0);
    // sinc(5e-9) = 1 − 4e-18: the chord is v·t along θ0 + ωt/2.
    let mid: f64 = 0.5 + 5e-9;
    assert!((tiny.pose[0] - (1.0 + 3.0 * mid.cos())).abs() < 1e-15);
    assert!((tiny.pose[1] - (2.0 + 3.0 * mid.sin())).abs() < 1e-15);
}

#[test]
fn constructors_validate() {
    use ddmr_core::Error;
    let name = |e: Error| match e {
        Error::InvalidParameter { name, .. } => name,
        other => panic!("{other:?}"),
    };
    assert_eq!(
        name(Trajectory::circle(0.0, 0.1, 0.0, 0.0, 0.0, false).unwrap_err()),
        "radius"
    );
    assert_eq!(
        name(Trajectory::circle(1.0, f64::NAN, 0.0, 0.0, 0.0, false).unwrap_err()),
        "speed"
    );
    assert_eq!(
        name(Trajectory::figure_eight(0.0, 0.0, 1.0, 1.0, -3.0).unwrap_err()),
        "period"
    );
    assert_eq!(
        name(Trajectory::figure_eight(0.0, 0.0, 0.0, 1.0, 3.0).unwrap_err()),
        "amplitude.x"
    );
    assert_eq!(
        name(Trajectory::lemniscate(1.0, 0.0, 0.0, 0.0).unwrap_err()),
        "period"
    );
    assert_eq!(
        name(Trajectory::lemniscate(-1.0, 10.0, 0.0, 0.0).unwrap_err()),
        "a"
    );
    assert_eq!(
        name(Trajectory::constant(f64::INFINITY, 0.0, Pose::zeros()).unwrap_err()),
        "v"
    );
    assert_eq!(
        name(Trajectory::constant(0.1, 0.0, Pose::new(0.0, f64::NAN, 0.0)).unwrap_err()),
        "start.y"
    );
    // f32 sees its own overflow.
    let big = Trajectory::figure_eight(1e39, 0.0, 1.0, 1.0, 3.0).unwrap();
    assert_eq!(name(big.cast::<f32>().unwrap_err()), "center.x");
}
