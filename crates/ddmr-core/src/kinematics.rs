//! The DDMR kinematic model, eq. (9), and the wheel/body conversions,
//! eqs. (2)–(7).
//!
//! The paper's eq. (2) divides by 2πr, which gives revolutions per second,
//! while eq. (7) uses rad/s. The core works in rad/s; [`rad_to_rev`] is
//! eq. (2)'s 1/(2π) factor, applied only where a motor driver wants turns.

use crate::integrate::Dynamics;
use crate::real::Real;
use crate::robot::Robot;
use crate::{math, BodySpeed, WheelSpeeds};
use nalgebra::Vector3;

/// Wheel speeds (rad/s) for body speeds `(v, ω)`: eqs. (3) and (7),
/// θ̇_R = (v + bω)/r, θ̇_L = (v − bω)/r.
#[inline]
pub fn body_to_wheels<T: Real>(robot: &Robot<T>, u: &BodySpeed<T>) -> WheelSpeeds<T> {
    let (v, w) = (u[0], u[1]);
    let b = robot.half_track();
    let r = robot.wheel_radius();
    let bw = b * w;
    WheelSpeeds::new((v + bw) / r, (v - bw) / r)
}

/// Body speeds for wheel speeds (rad/s): eqs. (7) and (4),
/// v = (v_R + v_L)/2, ω = (v_R − v_L)/(2b) with v_R = r·θ̇_R.
#[inline]
pub fn wheels_to_body<T: Real>(robot: &Robot<T>, wheels: &WheelSpeeds<T>) -> BodySpeed<T> {
    let r = robot.wheel_radius();
    let b = robot.half_track();
    let v_r = r * wheels[0];
    let v_l = r * wheels[1];
    BodySpeed::new((v_r + v_l) * T::HALF, (v_r - v_l) / (b * T::TWO))
}

/// Radians to revolutions (or rad/s to rev/s): eq. (2)'s 1/(2π).
#[inline]
pub fn rad_to_rev<T: Real>(x: T) -> T {
    x / T::TAU
}

/// Revolutions to radians (or rev/s to rad/s).
#[inline]
pub fn rev_to_rad<T: Real>(x: T) -> T {
    x * T::TAU
}

/// The unicycle, eq. (9): ẋ = v cos θ, ẏ = v sin θ, θ̇ = ω.
#[derive(Debug, Clone, Copy, Default)]
pub struct Unicycle;

impl<T: Real> Dynamics<T, 3> for Unicycle {
    type Input = BodySpeed<T>;

    #[inline]
    /// q̇ = (v·cos θ, v·sin θ, ω): a rate of the pose, not a pose.
    fn derivative(&self, q: &Vector3<T>, u: &BodySpeed<T>) -> Vector3<T> {
        let (v, w) = (u[0], u[1]);
        let theta = q[2];
        Vector3::new(v * math::cos(theta), v * math::sin(theta), w)
    }
}
