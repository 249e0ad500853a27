//! What a controller tracks: anything that gives the reference at time t.
//!
//! The analytic [`Trajectory`] is a plain `Copy` value; a [`Sampled`] path
//! borrows caller-owned buffers. [`Reference`] lets the controller and the
//! simulation take either without allocation or dynamic dispatch, and
//! [`Source`] holds either where one type must serve both (the binding).

use crate::real::Real;
use crate::sampled::Sampled;
use crate::trajectory::{RefPoint, Trajectory};

/// The reference pose and feed-forward speeds at time t (s).
pub trait Reference<T: Real> {
    /// The reference at time `t`.
    fn sample(&self, t: T) -> RefPoint<T>;

    /// The reference at the controller's `f64` clock `t`: what a loop that
    /// runs for days samples ([`Trajectory::sample_clock`] wraps a periodic
    /// trajectory's time before rounding it to `T`). By default `t` is
    /// rounded to `T` once and sampled.
    #[inline]
    fn sample_clock(&self, t: f64) -> RefPoint<T> {
        self.sample(T::of_f64(t))
    }

    /// [`Reference::sample_clock`] at N clock times, lane for lane the same
    /// bits: an analytic trajectory takes the N phases' sines and cosines
    /// together; by default each time is sampled on its own.
    #[inline(always)]
    fn sample_clock_lanes<const N: usize>(&self, t: [f64; N]) -> [RefPoint<T>; N] {
        core::array::from_fn(|i| self.sample_clock(t[i]))
    }
}

impl<T: Real> Reference<T> for Trajectory<T> {
    #[inline]
    fn sample(&self, t: T) -> RefPoint<T> {
        Trajectory::sample(self, t)
    }
    #[inline]
    fn sample_clock(&self, t: f64) -> RefPoint<T> {
        Trajectory::sample_clock(self, t)
    }
    #[inline(always)]
    fn sample_clock_lanes<const N: usize>(&self, t: [f64; N]) -> [RefPoint<T>; N] {
        Trajectory::sample_clock_lanes(self, t)
    }
}

impl<T: Real> Reference<T> for Sampled<'_, T> {
    #[inline]
    fn sample(&self, t: T) -> RefPoint<T> {
        Sampled::sample(self, t)
    }
    #[inline]
    fn sample_clock(&self, t: f64) -> RefPoint<T> {
        Sampled::sample_clock(self, t)
    }
}

/// An analytic trajectory or a sampled path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Source<'a, T> {
    /// One of the analytic shapes.
    Analytic(Trajectory<T>),
    /// Samples in caller-owned buffers.
    Sampled(Sampled<'a, T>),
}

impl<T: Real> Reference<T> for Source<'_, T> {
    #[inline]
    fn sample(&self, t: T) -> RefPoint<T> {
        match self {
            Source::Analytic(a) => a.sample(t),
            Source::Sampled(s) => s.sample(t),
        }
    }
    #[inline]
    fn sample_clock(&self, t: f64) -> RefPoint<T> {
        match self {
            Source::Analytic(a) => a.sample_clock(t),
            Source::Sampled(s) => Reference::sample_clock(s, t),
        }
    }
    #[inline(always)]
    fn sample_clock_lanes<const N: usize>(&self, t: [f64; N]) -> [RefPoint<T>; N] {
        match self {
            Source::Analytic(a) => a.sample_clock_lanes(t),
            Source::Sampled(s) => Reference::sample_clock_lanes(s, t),
        }
    }
}
