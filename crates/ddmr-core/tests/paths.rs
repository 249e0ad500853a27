//! References from data: the sampled path's end rules and the waypoint
//! planner against closed-form answers.

use ddmr_core::sampled::{derive, Sampled};
use ddmr_core::waypoints::{plan, Limits, Plan, Scratch};
use ddmr_core::Robot;

#[test]
fn sampled_path_waits_interpolates_and_rests() {
    let t = [0.0, 1.0, 3.0];
    let (x, y, th) = ([0.0, 1.0, 2.0], [0.0, 0.0, 1.0], [0.0, 0.5, 1.0]);
    let (v, w) = ([1.0, 1.0, 0.5], [0.5, 0.2, 0.0]);
    let p = Sampled::new(&t, &x, &y, &th, &v, &w).unwrap();
    let before = p.sample(-1.0);
    assert_eq!((before.pose[0], before.v, before.w), (0.0, 0.0, 0.0));
    let after = p.sample(5.0);
    assert_eq!((after.pose[0], after.pose[1], after.v), (2.0, 1.0, 0.0));
    let at = p.sample(3.0);
    assert_eq!((at.v, at.w), (0.5, 0.0));
    let mid = p.sample(2.0);
    assert_eq!(
        (mid.pose[0], mid.pose[1], mid.pose[2], mid.v),
        (1.5, 0.5, 0.75, 0.75)
    );
    assert!(Sampled::new(&[0.0, 0.0], &x[..2], &y[..2], &th[..2], &v[..2], &w[..2]).is_err());
}

#[test]
fn derive_on_a_straight_line_at_constant_speed() {
    let t: Vec<f64> = (0..20).map(|k| f64::from(k) * 0.5).collect();
    let x: Vec<f64> = t.iter().map(|t| 0.3 * t * 0.6).collect(); // along (0.6, 0.8)
    let y: Vec<f64> = t.iter().map(|t| 0.3 * t * 0.8).collect();
    let mut th = vec![0.0f64; t.len()];
    let (mut v, mut w) = (vec![0.0f64; t.len()], vec![0.0f64; t.len()]);
    derive(&t, &x, &y, &mut th, false, Some(&mut v), Some(&mut w)).unwrap();
    for i in 0..t.len() {
        assert!((th[i] - libm::atan2(0.8, 0.6)).abs() < 1e-12);
        assert!((v[i] - 0.3).abs() < 1e-12);
        assert!(w[i].abs() < 1e-12);
    }
}

#[test]
fn a_straight_path_gets_the_trapezoidal_profile() {
    // 3 m at up to 0.5 m/s with 0.25 m/s²: 2 s up, 2 s down, 4 s cruising
    // over the remaining 2 m: 8 s in all.
    let (px, py) = ([0.0, 1.0, 3.0], [0.0, 0.0, 0.0]);
    let robot = Robot::new(0.05, 0.1, None).unwrap();
    let n = 3001;
    let mut cols = vec![vec![0.0f64; n]; 6];
    let mut scratch = vec![vec![0.0f64; 3]; 4];
    let [s, mx, my, c] = &mut scratch[..] else {
        unreachable!()
    };
    let [t, x, y, th, v, w] = &mut cols[..] else {
        unreachable!()
    };
    let lim = Limits {
        max_speed: 0.5,
        max_accel: 0.25,
        wheel_fraction: 1.0,
    };
    let total = plan(
        &px,
        &py,
        &robot,
        lim,
        Scratch { s, mx, my, c },
        Plan {
            t,
            x,
            y,
            theta: th,
            v,
            w,
        },
    )
    .unwrap();
    assert!((total - 8.0).abs() < 1e-3, "{total}");
    let vmax = v.iter().copied().fold(0.0, f64::max);
    assert!((vmax - 0.5).abs() < 1e-12);
    assert!(w.iter().all(|w| w.abs() < 1e-12) && y.iter().all(|y| y.abs() < 1e-12));
    assert_eq!((v[0], v[n - 1], x[n - 1]), (0.0, 0.0, 3.0));
}
