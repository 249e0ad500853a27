//! A reference sampled N steps ahead of the loop that asks for it.
//!
//! Why: a closed loop asks its reference for one sample a step, at the
//! clock k·Ts. An analytic trajectory's sample does not depend on the robot,
//! so the next N can be taken together, their phases' sines and cosines in
//! lanes ([`crate::lanes`]), instead of one scalar `sincos` call after
//! another. [`Lookahead`] does this behind the [`Reference`] trait, so a
//! [`Controller`](crate::Controller) or a [`Simulation`](crate::Simulation)
//! takes it unchanged.
//!
//! Bits: a sample is served from the block only when the clock asked for
//! is, bit for bit, one the block was computed at
//! ([`Reference::sample_clock_lanes`], lane for lane `sample_clock`'s bits);
//! any other time is sampled on the spot. So the results are the wrapped
//! reference's whatever the caller's clock, and a clock that is not
//! k·period (another period, a jump back) costs speed, never bits.

use crate::real::Real;
use crate::reference::Reference;
use crate::trajectory::RefPoint;
use core::cell::Cell;

/// What fills a block: [`Reference::sample_clock_lanes`] of the wrapped
/// reference at the block's N clock times.
pub type Sampler<T, R, const N: usize> = fn(&R, [f64; N]) -> [RefPoint<T>; N];

/// [`Reference::sample_clock_lanes`] as a [`Sampler`], compiled for the
/// target's baseline features.
pub fn sample_clock_lanes<T: Real, R: Reference<T>, const N: usize>(
    r: &R,
    t: [f64; N],
) -> [RefPoint<T>; N] {
    r.sample_clock_lanes(t)
}

/// `inner`, sampled in blocks of `N` steps of the clock k·`period`.
///
/// The block lives in cells (the [`Reference`] trait samples through a
/// shared reference), so a `Lookahead` is `Clone` but not `Copy`, and not
/// `Sync`: one per loop.
#[derive(Debug, Clone)]
pub struct Lookahead<T: Copy, R, const N: usize = 8> {
    inner: R,
    period: f64,
    sampler: Sampler<T, R, N>,
    /// The step k of the block's first sample.
    first: Cell<u64>,
    /// The next sample the loop is expected to ask for (N when the block is
    /// used up or was never filled).
    cursor: Cell<usize>,
    times: [Cell<f64>; N],
    points: [Cell<RefPoint<T>>; N],
}

impl<T: Real, R: Reference<T>, const N: usize> Lookahead<T, R, N> {
    /// `inner`, looked ahead on the clock k·`period` (s): the controller's
    /// own [`period`](crate::Controller::period), for the block to be used.
    pub fn new(inner: R, period: f64) -> Self {
        Self::with_sampler(inner, period, sample_clock_lanes::<T, R, N>)
    }

    /// [`Lookahead::new`] whose blocks `sampler` fills: the same function,
    /// [`sample_clock_lanes`], compiled for wider vectors than the target's
    /// baseline (the binding passes one built with
    /// `#[target_feature(enable = "avx2")]` when the CPU has AVX2, which
    /// `no_std` code cannot detect). It must return
    /// `inner.sample_clock_lanes(t)`'s bits: vector width changes no IEEE
    /// operation's result, FMA would (see [`crate::lanes`]).
    pub fn with_sampler(inner: R, period: f64, sampler: Sampler<T, R, N>) -> Self {
        let zero = RefPoint {
            pose: crate::Pose::new(T::ZERO, T::ZERO, T::ZERO),
            v: T::ZERO,
            w: T::ZERO,
        };
        Self {
            inner,
            period,
            sampler,
            first: Cell::new(0),
            cursor: Cell::new(N),
            times: core::array::from_fn(|_| Cell::new(f64::NAN)),
            points: core::array::from_fn(|_| Cell::new(zero)),
        }
    }

    /// The wrapped reference.
    pub fn inner(&self) -> &R {
        &self.inner
    }

    /// Samples the block of steps k, …, k+N−1.
    #[inline(never)]
    fn fill(&self, k: u64) {
        let times: [f64; N] = core::array::from_fn(|j| (k + j as u64) as f64 * self.period);
        let points = (self.sampler)(&self.inner, times);
        for j in 0..N {
            self.times[j].set(times[j]);
            self.points[j].set(points[j]);
        }
        self.first.set(k);
        self.cursor.set(0);
    }

    /// The step k whose clock k·period is `t` bit for bit, if there is one.
    fn step_of(&self, t: f64) -> Option<u64> {
        let k = libm::round(t / self.period);
        // 2^53: below it every step count is exact in f64.
        if !(0.0..9_007_199_254_740_992.0).contains(&k) {
            return None;
        }
        let k = k as u64;
        ((k as f64 * self.period).to_bits() == t.to_bits()).then_some(k)
    }
}

impl<T: Real, R: Reference<T>, const N: usize> Reference<T> for Lookahead<T, R, N> {
    #[inline]
    fn sample(&self, t: T) -> RefPoint<T> {
        self.inner.sample(t)
    }

    #[inline]
    fn sample_clock(&self, t: f64) -> RefPoint<T> {
        let i = self.cursor.get();
        if i < N && self.times[i].get().to_bits() == t.to_bits() {
            self.cursor.set(i + 1);
            return self.points[i].get();
        }
        // The step after the block, the common case, without a division.
        let next = self.first.get() + N as u64;
        let k = if i == N && (next as f64 * self.period).to_bits() == t.to_bits() {
            Some(next)
        } else {
            self.step_of(t)
        };
        match k {
            Some(k) if N > 0 => {
                self.fill(k);
                self.cursor.set(1);
                self.points[0].get()
            }
            _ => self.inner.sample_clock(t),
        }
    }

    #[inline(always)]
    fn sample_clock_lanes<const M: usize>(&self, t: [f64; M]) -> [RefPoint<T>; M] {
        self.inner.sample_clock_lanes(t)
    }
}

#[cfg(test)]
mod tests {
    extern crate std;

    use super::*;
    use crate::{Controller, Gains, Law, Pose, Robot, Simulation, Trajectory};
    use proptest::prelude::*;
    use std::vec::Vec;

    fn trajectories<T: Real>() -> [Trajectory<T>; 6] {
        let c = T::of_f64;
        [
            Trajectory::klancar_figure_eight(),
            Trajectory::figure_eight(c(-0.3), c(2.0), c(1.5), c(0.4), c(7.3)).unwrap(),
            Trajectory::circle(c(0.5), c(0.15), c(0.2), c(-0.1), c(0.3), true).unwrap(),
            Trajectory::lemniscate(c(1.2), c(40.0), c(0.1), c(0.2)).unwrap(),
            Trajectory::constant(c(0.2), c(0.4), Pose::new(c(0.1), c(0.0), c(1.0))).unwrap(),
            Trajectory::line(c(0.3), c(0.5), c(0.0), c(0.0)).unwrap(),
        ]
    }

    fn bits<T: Real>(r: &RefPoint<T>) -> [u64; 5] {
        let b = |x: T| x.widen().to_bits();
        [b(r.pose[0]), b(r.pose[1]), b(r.pose[2]), b(r.v), b(r.w)]
    }

    proptest! {
        /// `sample_clock_lanes` is `sample_clock` lane for lane, in f64 and
        /// f32, over every kind and clock times from 0 to a few cycles.
        #[test]
        fn lanes_are_sample_clock_bit_for_bit(
            t in proptest::array::uniform8(0.0f64..200.0),
            k in proptest::array::uniform8(0u64..50_000),
        ) {
            let ts: [f64; 8] = core::array::from_fn(|i| if i % 2 == 0 { t[i] } else { k[i] as f64 * 0.01 });
            fn check<T: Real>(ts: [f64; 8]) -> Result<(), TestCaseError> {
                for traj in trajectories::<T>() {
                    let lanes = traj.sample_clock_lanes(ts);
                    for (i, r) in lanes.iter().enumerate() {
                        prop_assert_eq!(bits(r), bits(&traj.sample_clock(ts[i])), "{:?} at {}", traj, ts[i]);
                    }
                }
                Ok(())
            }
            check::<f64>(ts)?;
            check::<f32>(ts)?;
        }
    }

    /// A simulation on a `Lookahead` reference gives the records of one on
    /// the trajectory itself, bit for bit, over 10 000 steps (past a cycle
    /// of the clock) for every kind, in f64 and f32; and so does a
    /// controller asked at times out of the block's order (a repeated step,
    /// a jump back, a time off the clock), which samples them on the spot.
    #[test]
    fn a_simulation_looking_ahead_is_the_plain_one_bit_for_bit() {
        fn reference<T: Real>(c: &crate::Command<T>) -> Vec<u64> {
            c.q_ref
                .iter()
                .chain(c.u_ref.iter())
                .map(|x| x.widen().to_bits())
                .collect()
        }
        fn run<T: Real>() {
            let c = T::of_f64;
            let law: Law<T> = Gains::scheduled(c(0.9), c(85.0)).unwrap().into();
            for traj in trajectories::<T>() {
                let robot = Robot::turtlebot3_burger();
                let q0 = Pose::new(c(1.3), c(0.6), c(-2.5));
                let plain = Controller::new(robot, law, traj, c(0.01)).unwrap();
                let ahead = Controller::with_period(
                    robot,
                    law,
                    Lookahead::<T, _, 8>::new(traj, plain.period()),
                    plain.period(),
                )
                .unwrap();
                let mut a = Simulation::new(plain, q0).unwrap();
                let mut b = Simulation::new(ahead.clone(), q0).unwrap();
                for _ in 0..10_000 {
                    assert_eq!(
                        a.step().unwrap().bits(),
                        b.step().unwrap().bits(),
                        "{traj:?}"
                    );
                }
                // The samples came from blocks (steps 0, 8, …, 9 992), not
                // from the fallback.
                let served = b.controller().trajectory();
                assert_eq!((served.first.get(), served.cursor.get()), (9_992, 8));
                let q = Pose::new(c(1.0), c(1.0), c(0.5));
                for k in [0u64, 1, 2, 2, 9, 3, 100_000, 7, 8, 16, 15, 1 << 40] {
                    let x = plain.step_at(&q, k).unwrap();
                    let y = ahead.step_at(&q, k).unwrap();
                    assert_eq!(reference(&x), reference(&y), "{traj:?} k = {k}");
                }
                for t in [0.005, 1e-300, 0.0199999, 3.3e7] {
                    let x = plain.step_clock(&q, t).unwrap();
                    let y = ahead.step_clock(&q, t).unwrap();
                    assert_eq!(reference(&x), reference(&y), "{traj:?} t = {t}");
                }
            }
        }
        run::<f64>();
        run::<f32>();
    }
}
