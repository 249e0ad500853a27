//! A time-parametrised path through waypoints that the robot's wheels allow.
//!
//! The geometry is a natural cubic spline through the waypoints in x(s),
//! y(s), s the cumulative chord length (C² continuous, so the curvature and
//! with it ω_r have no jumps). The timing is a speed profile over a dense
//! resampling of the spline: at each sample the speed is capped by
//! `max_speed` and by the wheel limit at that sample's curvature,
//! |v|·(1 + b·|κ|)/r ≤ fraction·θ̇_max (both wheels within a fraction of the
//! limit, the rest left to feedback); a forward pass from rest and a
//! backward pass to rest cap it by `max_accel` (v² ≤ v_prev² + 2·a·Δℓ), the
//! trapezoidal profile generalised to varying caps. Time follows from
//! Δt = 2Δℓ/(v_j + v_{j+1}), exact for constant acceleration.
//!
//! No library: the core is `no_std` and allocation-free, and a spline here
//! must be bit-identical to the NumPy reference; SciPy's `CubicSpline` with
//! `bc_type="natural"` is the independent check in the tests. Every buffer
//! is the caller's.

use crate::descriptor::Allowed;
use crate::error::{positive, Error};
use crate::math;
use crate::real::Real;
use crate::robot::Robot;
use crate::tracking::wrap_angle;

/// Caller-owned scratch for [`plan`]: four columns of one entry a waypoint.
pub struct Scratch<'a, T> {
    /// Cumulative chord length at each waypoint (m).
    pub s: &'a mut [T],
    /// Second derivative d²x/ds² at each waypoint.
    pub mx: &'a mut [T],
    /// Second derivative d²y/ds² at each waypoint.
    pub my: &'a mut [T],
    /// The tridiagonal solve's modified upper diagonal.
    pub c: &'a mut [T],
}

/// The planned samples, written by [`plan`]: one entry a sample.
pub struct Plan<'a, T> {
    /// Time (s), from 0.
    pub t: &'a mut [T],
    /// x (m).
    pub x: &'a mut [T],
    /// y (m).
    pub y: &'a mut [T],
    /// Heading (rad), continuous.
    pub theta: &'a mut [T],
    /// Speed (m/s), ≥ 0; 0 at both ends.
    pub v: &'a mut [T],
    /// Turn rate ω = v·κ (rad/s).
    pub w: &'a mut [T],
}

/// Limits of the profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits<T> {
    /// Top speed (m/s), > 0.
    pub max_speed: T,
    /// Acceleration and deceleration bound (m/s²), > 0.
    pub max_accel: T,
    /// Share of the wheel-speed limit the feed-forward may use, in (0, 1].
    pub wheel_fraction: T,
}

/// Natural-spline second derivatives M of `p` over knots `s` (Thomas
/// algorithm; M_0 = M_{m−1} = 0). `c` is scratch.
///
/// Interior rows: h_{i−1}·M_{i−1} + 2(h_{i−1} + h_i)·M_i + h_i·M_{i+1}
/// = 6·((p_{i+1} − p_i)/h_i − (p_i − p_{i−1})/h_{i−1}).
fn second_derivatives<T: Real>(s: &[T], p: &[T], m: &mut [T], c: &mut [T]) {
    let n = s.len();
    m[0] = T::ZERO;
    m[n - 1] = T::ZERO;
    if n < 3 {
        return;
    }
    let six = T::of_f64(6.0);
    // Forward sweep over interior rows 1..n-1; m holds the modified rhs.
    c[0] = T::ZERO;
    for i in 1..n - 1 {
        let h0 = s[i] - s[i - 1];
        let h1 = s[i + 1] - s[i];
        let rhs = six * ((p[i + 1] - p[i]) / h1 - (p[i] - p[i - 1]) / h0);
        let diag = T::TWO * (h0 + h1) - h0 * c[i - 1];
        c[i] = h1 / diag;
        m[i] = (rhs - h0 * m[i - 1]) / diag;
    }
    // Back substitution (M_{n−1} = 0).
    for i in (1..n - 1).rev() {
        m[i] -= c[i] * m[i + 1];
    }
}

/// Position and its first two derivatives on spline segment i at local
/// coordinate u = σ − s_i, with h = s_{i+1} − s_i and A = (s_{i+1} − σ):
/// p = (M_i·A³ + M_{i+1}·u³)/(6h) + (p_i/h − M_i·h/6)·A + (p_{i+1}/h − M_{i+1}·h/6)·u.
#[inline]
fn eval<T: Real>(s: &[T], p: &[T], m: &[T], i: usize, sigma: T) -> (T, T, T) {
    let six = T::of_f64(6.0);
    let h = s[i + 1] - s[i];
    let a = s[i + 1] - sigma;
    let u = sigma - s[i];
    let ca = p[i] / h - m[i] * h / six;
    let cb = p[i + 1] / h - m[i + 1] * h / six;
    let val = (m[i] * (a * a * a) + m[i + 1] * (u * u * u)) / (six * h) + ca * a + cb * u;
    let d1 = (m[i + 1] * (u * u) - m[i] * (a * a)) / (T::TWO * h) + (cb - ca);
    let d2 = (m[i] * a + m[i + 1] * u) / h;
    (val, d1, d2)
}

/// Plans a path through waypoints (`px`, `py`, at least 2, consecutive
/// points distinct) into `out` (every column the same length n ≥ 3: the
/// samples, evenly spaced in the spline's chord-length parameter).
///
/// Returns the path's duration (s). The robot's `max_wheel_speed`, when
/// set, caps the speed at each sample's curvature.
pub fn plan<T: Real>(
    px: &[T],
    py: &[T],
    robot: &Robot<T>,
    limits: Limits<T>,
    scratch: Scratch<'_, T>,
    out: Plan<'_, T>,
) -> Result<T, Error> {
    let m = px.len();
    if m < 2 {
        return Err(Error::invalid("points", "at least 2 waypoints", m as f64));
    }
    if py.len() != m {
        return Err(Error::invalid("points", "pairs (x, y)", py.len() as f64));
    }
    let vmax = positive("max_speed", limits.max_speed)?;
    let amax = positive("max_accel", limits.max_accel)?;
    let frac = Allowed::Fraction.check("wheel_fraction", limits.wheel_fraction)?;
    let n = out.t.len();
    if n < 3 {
        // Both ends are at rest, so two samples would never move.
        return Err(Error::invalid("samples", "at least 3", n as f64));
    }
    for len in [
        out.x.len(),
        out.y.len(),
        out.theta.len(),
        out.v.len(),
        out.w.len(),
    ] {
        if len != n {
            return Err(Error::invalid(
                "samples",
                "one length for every column",
                len as f64,
            ));
        }
    }
    for len in [
        scratch.s.len(),
        scratch.mx.len(),
        scratch.my.len(),
        scratch.c.len(),
    ] {
        if len != m {
            return Err(Error::invalid(
                "scratch",
                "one entry a waypoint",
                len as f64,
            ));
        }
    }
    if let Some(p) = px.iter().chain(py).find(|p| !p.finite()) {
        return Err(Error::invalid("points", "finite", p.widen()));
    }
    let Scratch { s, mx, my, c } = scratch;
    s[0] = T::ZERO;
    for i in 1..m {
        let dx = px[i] - px[i - 1];
        let dy = py[i] - py[i - 1];
        let d = math::sqrt(dx * dx + dy * dy);
        if d <= T::ZERO {
            return Err(Error::invalid(
                "points",
                "distinct consecutive waypoints",
                i as f64,
            ));
        }
        s[i] = s[i - 1] + d;
    }
    second_derivatives(s, px, mx, c);
    second_derivatives(s, py, my, c);

    // Geometry at n samples evenly spaced in s; v holds the speed cap for now.
    let total = s[m - 1];
    let last = T::of_count((n - 1) as u64);
    let mut seg = 0;
    let mut prev_theta = T::ZERO;
    for j in 0..n {
        let sigma = if j == n - 1 {
            total
        } else {
            total * T::of_count(j as u64) / last
        };
        while seg < m - 2 && sigma > s[seg + 1] {
            seg += 1;
        }
        let (x, dx, ddx) = eval(s, px, mx, seg, sigma);
        let (y, dy, ddy) = eval(s, py, my, seg, sigma);
        let speed2 = dx * dx + dy * dy;
        let kappa = (dx * ddy - dy * ddx) / (speed2 * math::sqrt(speed2));
        let heading = math::atan2(dy, dx);
        let theta = if j == 0 {
            heading
        } else {
            prev_theta + wrap_angle(heading - prev_theta)
        };
        prev_theta = theta;
        out.x[j] = x;
        out.y[j] = y;
        out.theta[j] = theta;
        out.w[j] = kappa; // curvature for now; ω = v·κ below
        let mut cap = vmax;
        if let Some(wheel) = robot.max_wheel_speed() {
            let wcap = frac * wheel * robot.wheel_radius()
                / (T::ONE + robot.half_track() * math::abs(kappa));
            cap = if wcap < cap { wcap } else { cap };
        }
        out.v[j] = cap;
    }
    // Arc length between samples: the chord of the dense samples, in t[1..].
    out.t[0] = T::ZERO;
    for j in 1..n {
        let dx = out.x[j] - out.x[j - 1];
        let dy = out.y[j] - out.y[j - 1];
        out.t[j] = math::sqrt(dx * dx + dy * dy);
    }
    // Forward from rest, backward to rest: v² ≤ v_prev² + 2·a·Δℓ.
    let two_a = T::TWO * amax;
    out.v[0] = T::ZERO;
    for j in 1..n {
        let reach = math::sqrt(out.v[j - 1] * out.v[j - 1] + two_a * out.t[j]);
        if reach < out.v[j] {
            out.v[j] = reach;
        }
    }
    out.v[n - 1] = T::ZERO;
    for j in (0..n - 1).rev() {
        let reach = math::sqrt(out.v[j + 1] * out.v[j + 1] + two_a * out.t[j + 1]);
        if reach < out.v[j] {
            out.v[j] = reach;
        }
    }
    // Time: Δt = 2·Δℓ/(v_{j−1} + v_j); ω = v·κ.
    for j in 1..n {
        let dl = out.t[j];
        out.t[j] = out.t[j - 1] + T::TWO * dl / (out.v[j - 1] + out.v[j]);
    }
    for j in 0..n {
        out.w[j] = out.v[j] * out.w[j];
    }
    Ok(out.t[n - 1])
}
