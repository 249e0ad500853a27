//! Wheel odometry: the pose from the two wheels' encoder positions.
//!
//! Why in the core: this is what closes the loop on a real robot (the
//! controller never sees ground truth), and a firmware would run it next to
//! [`Controller::step`](crate::Controller::step).
//!
//! Each update takes the wheels' absolute positions, so a lost or late
//! encoder frame costs only the shape of one arc, never accumulated wheel
//! travel. Between two updates the robot is taken to have driven an exact
//! arc (constant v and ω): the chord `Δs·sinc(Δθ/2)` along the mean heading
//! `θ + Δθ/2`, the same form as [`Trajectory::Constant`](crate::Trajectory),
//! exact for any turn rate and well-conditioned as Δθ → 0.

use crate::error::{finite, Error};
use crate::kinematics::rev_to_rad;
use crate::real::Real;
use crate::robot::Robot;
use crate::trajectory::exact_arc;
use crate::Pose;

/// The pose after the wheels turned by `d_right`, `d_left` (rad) from `q`,
/// along an exact arc.
///
/// Operation order (mirrored by a reference): Δs_R = r·Δφ_R, Δs_L = r·Δφ_L,
/// Δs = (Δs_R + Δs_L)·½, Δθ = (Δs_R − Δs_L)/(b·2), then
/// [`exact_arc`]\(q, Δs, Δθ).
#[inline]
pub fn arc_step<T: Real>(robot: &Robot<T>, q: &Pose<T>, d_right: T, d_left: T) -> Pose<T> {
    let r = robot.wheel_radius();
    let b = robot.half_track();
    let ds_r = r * d_right;
    let ds_l = r * d_left;
    let ds = (ds_r + ds_l) * T::HALF;
    let dtheta = (ds_r - ds_l) / (b * T::TWO);
    exact_arc(q, ds, dtheta)
}

/// Dead reckoning from absolute wheel positions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Odometry<T> {
    robot: Robot<T>,
    pose: Pose<T>,
    /// The last wheel positions (right, left) in rev; `None` until the first
    /// update, which only sets the origin.
    last: Option<(T, T)>,
}

impl<T: Real> Odometry<T> {
    /// Odometry starting at pose `q0` (finite).
    pub fn new(robot: Robot<T>, q0: Pose<T>) -> Result<Self, Error> {
        finite("q0.x", q0[0])?;
        finite("q0.y", q0[1])?;
        finite("q0.theta", q0[2])?;
        Ok(Self {
            robot,
            pose: q0,
            last: None,
        })
    }

    /// The current pose estimate (θ not wrapped).
    pub fn pose(&self) -> Pose<T> {
        self.pose
    }

    /// The robot model used.
    pub fn robot(&self) -> &Robot<T> {
        &self.robot
    }

    /// The wheel positions (right, left; rev) of the last update, if any.
    pub fn last_positions(&self) -> Option<(T, T)> {
        self.last
    }

    /// Restarts at pose `q`; the next update sets the wheel origin again.
    pub fn reset(&mut self, q: Pose<T>) -> Result<(), Error> {
        *self = Self::new(self.robot, q)?;
        Ok(())
    }

    /// Advances with the wheels' absolute positions in rev (right, left), as
    /// a motor driver reports them; returns the new pose.
    ///
    /// The first call only records the positions. Non-finite positions are
    /// refused with [`Error::NonFinite`] and change nothing.
    pub fn update(&mut self, right_rev: T, left_rev: T) -> Result<Pose<T>, Error> {
        if !(right_rev.finite() && left_rev.finite()) {
            return Err(Error::NonFinite {
                what: "wheel position",
            });
        }
        if let Some((r0, l0)) = self.last {
            // Differences in rev first: close positions subtract exactly.
            let next = arc_step(
                &self.robot,
                &self.pose,
                rev_to_rad(right_rev - r0),
                rev_to_rad(left_rev - l0),
            );
            if !(next[0].finite() && next[1].finite() && next[2].finite()) {
                return Err(Error::NonFinite {
                    what: "odometry pose",
                });
            }
            self.pose = next;
        }
        self.last = Some((right_rev, left_rev));
        Ok(self.pose)
    }
}

#[cfg(test)]
mod tests {
    extern crate std;

    use super::*;
    use crate::integrate::rk4_step;
    use crate::kinematics::{rad_to_rev, wheels_to_body, Unicycle};
    use crate::{BodySpeed, WheelSpeeds};
    use proptest::prelude::*;

    fn robot() -> Robot<f64> {
        Robot::new(0.033, 0.08, None).unwrap()
    }

    #[test]
    fn first_update_only_sets_the_origin() {
        let mut o = Odometry::new(robot(), Pose::new(1.0, 2.0, 0.5)).unwrap();
        assert_eq!(o.update(10.0, -3.0).unwrap(), Pose::new(1.0, 2.0, 0.5));
        assert_eq!(o.last_positions(), Some((10.0, -3.0)));
    }

    #[test]
    fn straight_line_and_spin_in_place() {
        let r = robot();
        let mut o = Odometry::new(r, Pose::new(0.0, 0.0, 0.0)).unwrap();
        o.update(0.0, 0.0).unwrap();
        let q = o.update(1.0, 1.0).unwrap();
        let d = core::f64::consts::TAU * 0.033;
        assert!((q[0] - d).abs() < 1e-15 && q[1] == 0.0 && q[2] == 0.0);
        // Opposite wheels: turn in place by 2·r·Δφ/(2b).
        let mut o = Odometry::new(r, Pose::new(0.0, 0.0, 0.0)).unwrap();
        o.update(0.0, 0.0).unwrap();
        let q = o.update(0.25, -0.25).unwrap();
        let turn = 0.033 * core::f64::consts::FRAC_PI_2 / 0.08;
        assert!(q[0].abs() < 1e-15 && q[1].abs() < 1e-15);
        assert!((q[2] - turn).abs() < 1e-15);
    }

    #[test]
    fn non_finite_positions_change_nothing() {
        let mut o = Odometry::new(robot(), Pose::new(0.0, 0.0, 0.0)).unwrap();
        o.update(0.0, 0.0).unwrap();
        o.update(0.1, 0.2).unwrap();
        let before = o;
        assert!(o.update(f64::NAN, 0.0).is_err());
        assert_eq!(o, before);
        assert!(Odometry::new(robot(), Pose::new(f64::INFINITY, 0.0, 0.0)).is_err());
    }

    proptest! {
        /// One arc step equals integrating the unicycle with the wheel speeds
        /// held (RK4 with many sub-steps), whatever the turn.
        #[test]
        fn arc_matches_integrated_unicycle(
            wr in -10.0f64..10.0, wl in -10.0f64..10.0, th in -3.2f64..3.2, dt in 0.001f64..0.5
        ) {
            let r = robot();
            let mut o = Odometry::new(r, Pose::new(0.3, -0.2, th)).unwrap();
            o.update(0.0, 0.0).unwrap();
            let q = o.update(rad_to_rev(wr * dt), rad_to_rev(wl * dt)).unwrap();
            let u: BodySpeed<f64> = wheels_to_body(&r, &WheelSpeeds::new(wr, wl));
            let mut p = Pose::new(0.3, -0.2, th);
            let n = 200;
            for _ in 0..n {
                p = rk4_step(&Unicycle, &p, &u, dt / n as f64);
            }
            prop_assert!((q - p).norm() < 1e-9, "{:?} vs {:?}", q, p);
        }

        /// Splitting a constant-speed arc into several updates changes
        /// nothing but rounding: arcs compose.
        #[test]
        fn arcs_compose(wr in -10.0f64..10.0, wl in -10.0f64..10.0, k in 1usize..20) {
            let r = robot();
            let total = (rad_to_rev(wr), rad_to_rev(wl));
            let mut one = Odometry::new(r, Pose::new(0.0, 0.0, 0.0)).unwrap();
            one.update(0.0, 0.0).unwrap();
            let a = one.update(total.0, total.1).unwrap();
            let mut many = Odometry::new(r, Pose::new(0.0, 0.0, 0.0)).unwrap();
            many.update(0.0, 0.0).unwrap();
            let mut b = many.pose();
            for i in 1..=k {
                let f = i as f64 / k as f64;
                b = many.update(total.0 * f, total.1 * f).unwrap();
            }
            prop_assert!((a - b).norm() < 1e-12);
        }
    }
}
