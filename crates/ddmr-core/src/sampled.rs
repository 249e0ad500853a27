//! References from data: a path given as samples (t, x, y, θ, v, ω), as a
//! planner or a recorded run produces it.
//!
//! The core never owns the samples: [`Sampled`] borrows the caller's
//! buffers (a firmware's static arrays, the Python binding's vectors), so
//! nothing allocates. [`derive`](fn@derive) fills in the heading and the feed-forward
//! speeds when the data has only positions.
//!
//! The rule at the ends: before the first sample the reference waits at the
//! first pose with v_r = ω_r = 0 (the path has not started); from the first
//! to the last sample's time it interpolates linearly in t between
//! neighbouring samples, every channel alike (exactly the sample at a sample
//! time); after the last sample it stands at the last pose with
//! v_r = ω_r = 0 (the path is over, the robot comes to rest).

use crate::error::Error;
use crate::real::Real;
use crate::tracking::wrap_angle;
use crate::trajectory::RefPoint;
use crate::{math, Pose};
use core::cmp::Ordering;

/// A sampled reference borrowing six equally long columns. θ is continuous
/// (unwrapped: consecutive samples differ by less than π), so that linear
/// interpolation turns the short way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sampled<'a, T> {
    t: &'a [T],
    x: &'a [T],
    y: &'a [T],
    theta: &'a [T],
    v: &'a [T],
    w: &'a [T],
}

fn all_finite<T: Real>(name: &'static str, c: &[T]) -> Result<(), Error> {
    match c.iter().find(|x| !x.finite()) {
        Some(x) => Err(Error::invalid(name, "finite at every sample", x.widen())),
        None => Ok(()),
    }
}

/// Checks the time column: at least 2 samples, finite, strictly increasing.
fn check_times<T: Real>(t: &[T]) -> Result<(), Error> {
    if t.len() < 2 {
        return Err(Error::invalid("t", "at least 2 samples", t.len() as f64));
    }
    all_finite("t", t)?;
    // All finite here, so "not increasing" is plain <=.
    if let Some(w) = t.windows(2).find(|w| w[1] <= w[0]) {
        return Err(Error::invalid(
            "t",
            "strictly increasing (no repeated times)",
            w[1].widen(),
        ));
    }
    Ok(())
}

impl<'a, T: Real> Sampled<'a, T> {
    /// A reference over the given columns: the same length (≥ 2), every
    /// value finite, `t` strictly increasing (s); x, y in m, θ in rad
    /// (continuous), v in m/s, ω in rad/s.
    pub fn new(
        t: &'a [T],
        x: &'a [T],
        y: &'a [T],
        theta: &'a [T],
        v: &'a [T],
        w: &'a [T],
    ) -> Result<Self, Error> {
        check_times(t)?;
        for (name, c) in [("x", x), ("y", y), ("theta", theta), ("v", v), ("w", w)] {
            if c.len() != t.len() {
                return Err(Error::invalid(name, "as many samples as t", c.len() as f64));
            }
            all_finite(name, c)?;
        }
        Ok(Self {
            t,
            x,
            y,
            theta,
            v,
            w,
        })
    }

    /// The same columns, checking only their lengths (O(1)): for columns
    /// [`Sampled::new`] has accepted once and that cannot have changed since
    /// (the binding validates when a path is made and then steps it at every
    /// tick). On columns that break `new`'s rules it samples wrongly but never
    /// panics.
    pub fn prevalidated(
        t: &'a [T],
        x: &'a [T],
        y: &'a [T],
        theta: &'a [T],
        v: &'a [T],
        w: &'a [T],
    ) -> Result<Self, Error> {
        if t.len() < 2 {
            return Err(Error::invalid("t", "at least 2 samples", t.len() as f64));
        }
        for (name, c) in [("x", x), ("y", y), ("theta", theta), ("v", v), ("w", w)] {
            if c.len() != t.len() {
                return Err(Error::invalid(name, "as many samples as t", c.len() as f64));
            }
        }
        Ok(Self {
            t,
            x,
            y,
            theta,
            v,
            w,
        })
    }

    /// The number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// Never true: a sampled reference has at least two samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// The columns (t, x, y, θ, v, ω).
    pub fn columns(&self) -> [&'a [T]; 6] {
        [self.t, self.x, self.y, self.theta, self.v, self.w]
    }

    fn at_index(&self, i: usize, still: bool) -> RefPoint<T> {
        let (v, w) = if still {
            (T::ZERO, T::ZERO)
        } else {
            (self.v[i], self.w[i])
        };
        RefPoint {
            pose: Pose::new(self.x[i], self.y[i], self.theta[i]),
            v,
            w,
        }
    }

    /// The reference at time `t` (s), by the rule of the module doc.
    ///
    /// Segment i is the last with t_i ≤ t (a binary search); with
    /// f = (t − t_i)/(t_{i+1} − t_i) each channel is c_i + (c_{i+1} − c_i)·f.
    pub fn sample(&self, t: T) -> RefPoint<T> {
        let n = self.t.len();
        // Before the first sample, or NaN (which a controller refuses first).
        if matches!(t.partial_cmp(&self.t[0]), None | Some(Ordering::Less)) {
            return self.at_index(0, true);
        }
        if t > self.t[n - 1] {
            return self.at_index(n - 1, true);
        }
        if t == self.t[n - 1] {
            return self.at_index(n - 1, false);
        }
        // 1 <= p <= n - 1 because t_0 <= t < t_{n-1} (clamped all the same,
        // so that columns breaking the rules cannot index out of bounds).
        let i = self
            .t
            .partition_point(|&ti| ti <= t)
            .saturating_sub(1)
            .min(n - 2);
        let f = (t - self.t[i]) / (self.t[i + 1] - self.t[i]);
        self.lerp(i, f)
    }

    /// The reference at the controller's `f64` clock `t` (k·Ts): the rule
    /// of [`Sampled::sample`] with the segment found and the fraction
    /// f = (t − t_i)/(t_{i+1} − t_i) computed in `f64` (the samples' times
    /// widened exactly), f rounded to `T` once. Rounding `t` itself to
    /// `f32` first would make the reference stand still for two ticks out
    /// of three past 2^17 s (36.4 h at 10 ms), however fine the path; in
    /// `f64` this is [`Sampled::sample`], bit for bit.
    pub fn sample_clock(&self, t: f64) -> RefPoint<T> {
        let n = self.t.len();
        let (first, last) = (self.t[0].widen(), self.t[n - 1].widen());
        if matches!(t.partial_cmp(&first), None | Some(Ordering::Less)) {
            return self.at_index(0, true);
        }
        if t > last {
            return self.at_index(n - 1, true);
        }
        if t == last {
            return self.at_index(n - 1, false);
        }
        let i = self
            .t
            .partition_point(|&ti| ti.widen() <= t)
            .saturating_sub(1)
            .min(n - 2);
        let (t0, t1) = (self.t[i].widen(), self.t[i + 1].widen());
        self.lerp(i, T::of_f64((t - t0) / (t1 - t0)))
    }

    /// Each channel at fraction `f` of segment `i`: c_i + (c_{i+1} − c_i)·f.
    fn lerp(&self, i: usize, f: T) -> RefPoint<T> {
        let lerp = |c: &[T]| c[i] + (c[i + 1] - c[i]) * f;
        RefPoint {
            pose: Pose::new(lerp(self.x), lerp(self.y), lerp(self.theta)),
            v: lerp(self.v),
            w: lerp(self.w),
        }
    }
}

/// (c_{i+1} − c_{i−1})/(t_{i+1} − t_{i−1}) inside, one-sided at the ends.
#[inline]
fn slope<T: Real>(t: &[T], c: &[T], i: usize) -> T {
    let n = t.len();
    let (a, b) = if i == 0 {
        (0, 1)
    } else if i == n - 1 {
        (n - 2, n - 1)
    } else {
        (i - 1, i + 1)
    };
    (c[b] - c[a]) / (t[b] - t[a])
}

/// Fills in heading and feed-forward speeds from positions over time.
///
/// `theta` is read when given (and written back unwrapped); when missing it
/// is the direction of the velocity (ẋ, ẏ) (the previous heading where the
/// robot stands still, 0 if it never moves). Rates are central differences
/// (one-sided at the two ends): ẋ_i = slope(x, i),
/// v_i = cos θ_i·ẋ_i + sin θ_i·ẏ_i (negative when driving backwards along a
/// given heading), ω_i = slope(θ, i). Unwrapping:
/// θ_i = θ_{i−1} + wrap(θ_i − θ_{i−1}).
///
/// Operation order as written; `slope` is (c_b − c_a)/(t_b − t_a).
pub fn derive<T: Real>(
    t: &[T],
    x: &[T],
    y: &[T],
    theta: &mut [T],
    given_theta: bool,
    v: Option<&mut [T]>,
    w: Option<&mut [T]>,
) -> Result<(), Error> {
    check_times(t)?;
    let n = t.len();
    for (name, len) in [("x", x.len()), ("y", y.len()), ("theta", theta.len())] {
        if len != n {
            return Err(Error::invalid(name, "as many samples as t", len as f64));
        }
    }
    all_finite("x", x)?;
    all_finite("y", y)?;
    if given_theta {
        all_finite("theta", theta)?;
    } else {
        let mut prev = T::ZERO;
        for (i, th) in theta.iter_mut().enumerate() {
            let (dx, dy) = (slope(t, x, i), slope(t, y, i));
            *th = if dx == T::ZERO && dy == T::ZERO {
                prev
            } else {
                math::atan2(dy, dx)
            };
            prev = *th;
        }
    }
    for i in 1..n {
        theta[i] = theta[i - 1] + wrap_angle(theta[i] - theta[i - 1]);
    }
    if let Some(v) = v {
        if v.len() != n {
            return Err(Error::invalid("v", "as many samples as t", v.len() as f64));
        }
        for (i, (vi, th)) in v.iter_mut().zip(theta.iter()).enumerate() {
            let (dx, dy) = (slope(t, x, i), slope(t, y, i));
            *vi = math::cos(*th) * dx + math::sin(*th) * dy;
        }
    }
    if let Some(w) = w {
        if w.len() != n {
            return Err(Error::invalid("w", "as many samples as t", w.len() as f64));
        }
        for (i, wi) in w.iter_mut().enumerate() {
            *wi = slope(t, theta, i);
        }
    }
    Ok(())
}
