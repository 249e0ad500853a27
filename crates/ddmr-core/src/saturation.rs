//! Wheel-speed limits that keep the commanded curvature.
//!
//! Clipping each wheel on its own changes the ratio ω/v and so the arc the
//! robot drives: a saturated robot would leave the path it was told to
//! follow. Scaling both wheels by one factor keeps the ratio θ̇_R/θ̇_L, hence
//! the curvature, and only slows the robot down along the intended arc.

use crate::real::Real;
use crate::{math, WheelSpeeds};

/// Scales both wheels by `limit / max(|θ̇_R|, |θ̇_L|)` when that maximum
/// exceeds `limit`; returns the wheel speeds and whether it scaled.
///
/// Operation order: m = max(|θ̇_R|, |θ̇_L|); s = limit / m; (θ̇_R·s, θ̇_L·s).
#[inline]
pub fn saturate<T: Real>(wheels: &WheelSpeeds<T>, limit: Option<T>) -> (WheelSpeeds<T>, bool) {
    let Some(limit) = limit else {
        return (*wheels, false);
    };
    let m = math::max(math::abs(wheels[0]), math::abs(wheels[1]));
    if m > limit {
        let s = limit / m;
        (WheelSpeeds::new(wheels[0] * s, wheels[1] * s), true)
    } else {
        (*wheels, false)
    }
}
