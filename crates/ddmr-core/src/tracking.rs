//! The error model, eq. (10): the reference seen from the robot's frame.

use crate::real::Real;
use crate::{math, Pose, TrackingError};

/// Wraps an angle to (−π, π] using only exact IEEE operations.
///
/// No atan2(sin, cos): that would cost two transcendentals and, through
/// their rounding, move angles that are already in range. An angle in
/// (−π, π] comes back bit for bit; any other finite input lands in
/// (−π, π] (the last two branches catch the rounding of `2π·n` for large
/// inputs). Non-finite input comes back NaN.
#[inline]
pub fn wrap_angle<T: Real>(a: T) -> T {
    if a > -T::PI && a <= T::PI {
        return a;
    }
    let n = math::ceil((a - T::PI) / T::TAU);
    let w = a - T::TAU * n;
    if w > T::PI {
        w - T::TAU
    } else if w <= -T::PI {
        w + T::TAU
    } else {
        w
    }
}

/// Eq. (10): e = R(θ_c)·(q_r − q_c), with e3 wrapped to (−π, π].
///
/// e1 = cos θ·Δx + sin θ·Δy (along the robot), e2 = cos θ·Δy − sin θ·Δx
/// (to its left), e3 = wrap(θ_r − θ).
#[inline]
pub fn tracking_error<T: Real>(q_ref: &Pose<T>, q: &Pose<T>) -> TrackingError<T> {
    // One argument reduction for both: the same bits as cos and sin.
    tracking_error_with(q_ref, q, math::sin_cos(q[2]))
}

/// [`tracking_error`] given `(sin θ, cos θ)` of the robot's heading θ =
/// `q[2]`, as [`math::sin_cos`] returns them.
///
/// Why: a simulation step needs the same sine and cosine again for its RK4
/// plant's first stage ([`crate::sim::unicycle_rk4_with`]); passed in, they
/// are computed once. Same operation order as [`tracking_error`]:
/// Δ = q_r − q elementwise, e1 = c·Δx + s·Δy, e2 = c·Δy − s·Δx,
/// e3 = wrap(Δθ).
#[inline]
pub fn tracking_error_with<T: Real>(
    q_ref: &Pose<T>,
    q: &Pose<T>,
    (s, c): (T, T),
) -> TrackingError<T> {
    let dx = q_ref[0] - q[0];
    let dy = q_ref[1] - q[1];
    let dth = q_ref[2] - q[2];
    TrackingError::new(c * dx + s * dy, c * dy - s * dx, wrap_angle(dth))
}
