//! The closed loop in simulation: the controller driving an RK4 unicycle,
//! and the pieces a batch of scored runs is made of ([`ScoredRun`],
//! [`SharedReference`]).

use crate::controller::{Command, Controller};
use crate::encoder::EncoderFeedback;
use crate::error::Error;
use crate::kinematics::wheels_to_body;
use crate::math;
use crate::metrics::{Accumulator, Sample};
use crate::real::Real;
use crate::reference::Reference;
use crate::robot::Robot;
use crate::tracking::tracking_error;
use crate::trajectory::{RefPoint, Trajectory};
use crate::{BodySpeed, Pose, TrackingError};
use core::cell::Cell;
use nalgebra::Vector3;

/// One sample of a closed-loop run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepRecord<T> {
    /// Time t_k = k·Ts (s), the `f64` clock rounded to `T`
    /// ([`Controller::time_of`]).
    pub t: T,
    /// Robot pose q_k at t_k (θ not wrapped).
    pub q: Pose<T>,
    /// The controller's decision at (t_k, q_k).
    pub command: Command<T>,
    /// The body speeds the plant's wheels produce, held over [t_k, t_k+1).
    pub u: BodySpeed<T>,
}

/// A controller closing the loop around an RK4-integrated unicycle.
///
/// The plant has its own [`Robot`] so that a wheel-radius mismatch between
/// what the controller assumes and what the wheels do can be simulated.
/// Allocation-free: a caller that wants arrays writes each record itself.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Simulation<T, R = Trajectory<T>> {
    controller: Controller<T, R>,
    plant: Robot<T>,
    q: Pose<T>,
    k: u64,
}

impl<T: Real, R: Reference<T>> Simulation<T, R> {
    /// A run from pose `q0` whose plant is the controller's own robot model.
    pub fn new(controller: Controller<T, R>, q0: Pose<T>) -> Result<Self, Error> {
        let plant = *controller.robot();
        Self::with_plant(controller, plant, q0)
    }

    /// A run whose plant differs from the controller's robot model.
    pub fn with_plant(
        controller: Controller<T, R>,
        plant: Robot<T>,
        q0: Pose<T>,
    ) -> Result<Self, Error> {
        for (name, x) in [("q0.x", q0[0]), ("q0.y", q0[1]), ("q0.theta", q0[2])] {
            crate::error::finite(name, x)?;
        }
        Ok(Self {
            controller,
            plant,
            q: q0,
            k: 0,
        })
    }

    /// The current pose.
    pub fn pose(&self) -> Pose<T> {
        self.q
    }
    /// The index of the next step.
    pub fn step_index(&self) -> u64 {
        self.k
    }
    /// The controller.
    pub fn controller(&self) -> &Controller<T, R> {
        &self.controller
    }

    /// Decides the command at the current sample from the true pose, then
    /// integrates the plant over one period with it held. On error nothing
    /// advances.
    #[inline]
    pub fn step(&mut self) -> Result<StepRecord<T>, Error> {
        // The controller sees the true pose: the tracking error's sine and
        // cosine of θ are those of the RK4's first stage, computed once.
        let q = self.q;
        let heading = math::sin_cos(q[2]);
        let t = self.controller.time_of(self.k);
        let command = self.controller.step_at_with(&q, self.k, heading)?;
        let u = wheels_to_body(&self.plant, &command.wheel);
        self.q = unicycle_rk4_with(&q, heading, &u, self.controller.ts());
        self.k += 1;
        Ok(StepRecord { t, q, command, u })
    }

    /// As [`Simulation::step`], but the controller sees `measured` (an
    /// estimate such as odometry) instead of the true pose, which alone the
    /// plant integrates. The record's `q` is the true pose; its
    /// `command.e` is the error the controller acted on.
    #[inline]
    pub fn step_measured(&mut self, measured: &Pose<T>) -> Result<StepRecord<T>, Error> {
        let t = self.controller.time_of(self.k);
        let command = self.controller.step_at(measured, self.k)?;
        let u = wheels_to_body(&self.plant, &command.wheel);
        let record = StepRecord {
            t,
            q: self.q,
            command,
            u,
        };
        self.q = unicycle_rk4(&self.q, &u, self.controller.ts());
        self.k += 1;
        Ok(record)
    }
}

/// One RK4 step of the unicycle, eq. (9), with `u` held: bit for bit
/// [`rk4_step`](crate::integrate::rk4_step)`(&Unicycle, q, u, h)`, in its
/// operation order, with k3 taken equal to k2.
///
/// Why not the generic step: θ̇ = ω does not depend on the state, so k2
/// and k3 are both evaluated at the heading θ + ω·(h/2), the same bits, and
/// are equal; the generic RK4 cannot know it and spends a sine and a cosine
/// on k3 (two of the fifteen transcendentals of a closed-loop step). The
/// sine and cosine of each heading come from one [`math::sin_cos`] (the
/// same bits as `sin` and `cos`, one argument reduction instead of two). The
/// operation order: half = h·½, sixth = h/6, f(φ) = (v·cos φ, v·sin φ, ω),
/// k1 = f(θ), k2 = k3 = f(θ + ω·half), k4 = f(θ + ω·h), then
/// q + (((k1 + k2·2) + k3·2) + k4)·sixth elementwise.
#[inline]
pub fn unicycle_rk4<T: Real>(q: &Pose<T>, u: &BodySpeed<T>, h: T) -> Pose<T> {
    unicycle_rk4_with(q, math::sin_cos(q[2]), u, h)
}

/// [`unicycle_rk4`] given `(sin θ, cos θ)` of the start heading θ = `q[2]`
/// as [`math::sin_cos`] returns them (k1's), in the same operation order:
/// a closed-loop step has just computed them for the tracking error.
#[inline]
pub fn unicycle_rk4_with<T: Real>(
    q: &Pose<T>,
    (s1, c1): (T, T),
    u: &BodySpeed<T>,
    h: T,
) -> Pose<T> {
    let half = h * T::HALF;
    let sixth = h / T::of_f64(6.0);
    let (v, w) = (u[0], u[1]);
    let f = |theta: T| {
        let (s, c) = math::sin_cos(theta);
        Vector3::new(v * c, v * s, w)
    };
    let k1 = Vector3::new(v * c1, v * s1, w);
    // x + k1·half and x + k2·half have the same heading, since k1[2] = k2[2] = ω.
    let k2 = f(q[2] + w * half);
    let k3 = k2;
    let k4 = f(q[2] + k3[2] * h);
    let q: Vector3<T> = (*q).into();
    Pose::from(q + (k1 + k2 * T::TWO + k3 * T::TWO + k4) * sixth)
}

/// A reference sampled once per step for a group of runs that track the
/// same trajectory with the same period, so that each step samples it once
/// for all of them instead of once a run.
///
/// The group's driver sets it to `trajectory.sample_clock(k·Ts)` before
/// stepping the runs at sample k; a controller built on `&SharedReference`
/// then gets exactly those bits, as if it had sampled the trajectory itself.
#[derive(Debug)]
pub struct SharedReference<T: Copy> {
    current: Cell<RefPoint<T>>,
}

impl<T: Real> Default for SharedReference<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Real> SharedReference<T> {
    /// A shared reference, to be [`set`](Self::set) before the first step.
    pub fn new() -> Self {
        Self {
            current: Cell::new(RefPoint {
                pose: Pose::new(T::ZERO, T::ZERO, T::ZERO),
                v: T::ZERO,
                w: T::ZERO,
            }),
        }
    }

    /// The reference every run of the group sees until the next `set`.
    #[inline]
    pub fn set(&self, r: RefPoint<T>) {
        self.current.set(r);
    }
}

impl<T: Real> Reference<T> for &SharedReference<T> {
    #[inline]
    fn sample(&self, _t: T) -> RefPoint<T> {
        self.current.get()
    }
    #[inline]
    fn sample_clock(&self, _t: f64) -> RefPoint<T> {
        self.current.get()
    }
}

/// What one step of a [`ScoredRun`] gives back besides its sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScoredStep<T> {
    /// The sample's error values ([`Accumulator::push`]).
    pub sample: Sample,
    /// The true pose the step started from (row `k` of a simulation's `q`).
    pub q: Pose<T>,
    /// The tracking error at that sample, against the true pose.
    pub e: TrackingError<T>,
}

/// A simulated run scored as it goes: the closed loop, optionally fed back
/// through wheel encoders and odometry, and the metrics accumulator.
///
/// Metrics always compare the reference with the *true* pose, whatever the
/// controller believed. Without encoders the controller's own tracking error
/// is that comparison and is used as is; with encoders it is computed once
/// from the record.
#[derive(Debug, Clone)]
pub struct ScoredRun<T, R> {
    sim: Simulation<T, R>,
    feedback: Option<EncoderFeedback<T>>,
    acc: Accumulator,
}

impl<T: Real, R: Reference<T>> ScoredRun<T, R> {
    /// Scores `sim` from its first step; `feedback` (built for the same
    /// start pose) closes the loop through encoders.
    pub fn new(sim: Simulation<T, R>, feedback: Option<EncoderFeedback<T>>) -> Self {
        let dt = sim.controller().period();
        Self {
            sim,
            feedback,
            acc: Accumulator::new(dt),
        }
    }

    /// One control step and plant step; the sample's error values. On error
    /// the run is over (nothing advances).
    #[inline]
    pub fn step(&mut self) -> Result<Sample, Error> {
        self.step_scored().map(|s| s.sample)
    }

    /// [`ScoredRun::step`], also handing back the pose the step started
    /// from and its tracking error against it: what a caller that records
    /// poses, or reports a run's final error, keeps.
    #[inline]
    pub fn step_scored(&mut self) -> Result<ScoredStep<T>, Error> {
        let r = match &self.feedback {
            Some(f) => {
                let measured = f.pose();
                self.sim.step_measured(&measured)?
            }
            // The true pose: the step shares its heading's sine and cosine.
            None => self.sim.step()?,
        };
        let c = &r.command;
        let e = match self.feedback {
            Some(_) => tracking_error(&c.q_ref, &r.q),
            None => c.e,
        };
        let sample = self
            .acc
            .push(r.t, &e, &c.q_ref, &r.q, &c.wheel, c.saturated);
        if let Some(f) = self.feedback.as_mut() {
            f.advance(&c.wheel, self.sim.controller().period())?;
        }
        Ok(ScoredStep { sample, q: r.q, e })
    }

    /// The metrics so far.
    pub fn metrics(&self) -> crate::metrics::RunMetrics {
        self.acc.finish()
    }
}

#[cfg(test)]
mod tests {
    extern crate std;

    use super::*;
    use crate::integrate::rk4_step;
    use crate::kinematics::Unicycle;
    use proptest::prelude::*;

    proptest! {
        /// The unicycle's own RK4 is the generic one, bit for bit.
        #[test]
        fn unicycle_rk4_is_the_generic_rk4(
            x in -1e3f64..1e3, y in -1e3f64..1e3, th in -1e4f64..1e4,
            v in -5.0f64..5.0, w in -50.0f64..50.0, h in 1e-4f64..1.0,
        ) {
            let q = Pose::new(x, y, th);
            let u = BodySpeed::new(v, w);
            let a = unicycle_rk4(&q, &u, h);
            let b = rk4_step(&Unicycle, &q, &u, h);
            for i in 0..3 {
                prop_assert_eq!(a[i].to_bits(), b[i].to_bits());
            }
            let (q, u, h) = (Pose::from(q.cast::<f32>()), BodySpeed::from(u.cast::<f32>()), h as f32);
            let a = unicycle_rk4(&q, &u, h);
            let b = rk4_step(&Unicycle, &q, &u, h);
            for i in 0..3 {
                prop_assert_eq!(a[i].to_bits(), b[i].to_bits());
            }
        }
    }

    /// `sin_cos` is `(sin, cos)` bit for bit: on random arguments of every
    /// magnitude, and on the edges of libm's branches (tiny, ±0, subnormal,
    /// around the multiples of π/4 where the reduction changes, huge,
    /// non-finite).
    #[test]
    fn sin_cos_is_sin_and_cos_bit_for_bit() {
        let mut seed = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        let mut xs: std::vec::Vec<f64> = std::vec![
            0.0,
            -0.0,
            1e-310,
            -1e-310,
            1e-9,
            3.7e-9,
            1.4e-8,
            1e300,
            -1e300,
            f64::MAX,
            f64::MIN_POSITIVE,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for k in -40..=40 {
            let m = k as f64 * core::f64::consts::FRAC_PI_4;
            let b = m.to_bits();
            for d in 0..4u64 {
                xs.extend([
                    f64::from_bits(b + d),
                    f64::from_bits(b.saturating_sub(d)),
                    m,
                ]);
            }
        }
        for _ in 0..200_000 {
            // Uniform in the bits: every exponent, both signs.
            xs.push(f64::from_bits(next()));
            // And the headings a robot has.
            xs.push((next() >> 11) as f64 / (1u64 << 53) as f64 * 200.0 - 100.0);
        }
        for &x in &xs {
            let (s, c) = math::sin_cos(x);
            let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
            assert!(same(s, math::sin(x)) && same(c, math::cos(x)), "{x:e}");
            let y = x as f32;
            let (s, c) = math::sin_cos(y);
            let same = |a: f32, b: f32| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
            assert!(same(s, math::sin(y)) && same(c, math::cos(y)), "{y:e}");
        }
        // f32 over the headings a robot has (|x| <= 64): one float in 7 of
        // the range (one in 1009 in a debug build, to keep it quick).
        let stride = if cfg!(debug_assertions) { 1009 } else { 7 };
        let mut b = 0u32;
        while b < 0x4280_0000 {
            for y in [f32::from_bits(b), -f32::from_bits(b)] {
                let (s, c) = math::sin_cos(y);
                assert_eq!(s.to_bits(), math::sin(y).to_bits(), "{y:e}");
                assert_eq!(c.to_bits(), math::cos(y).to_bits(), "{y:e}");
            }
            b += stride;
        }
    }

    /// `Simulation::step` (sin/cos θ computed once, shared by the tracking
    /// error and RK4's k1) gives the bits of `step_measured` with the true
    /// pose (each computes its own), record for record, in f64 and f32.
    #[test]
    fn step_with_the_shared_heading_is_step_measured_bit_for_bit() {
        use crate::{Controller, Gains, Law, Robot};
        fn run<T: Real>() {
            let c = T::of_f64;
            let laws: [Law<T>; 3] = [
                Gains::scheduled(c(0.9), c(85.0)).unwrap().into(),
                Law::kanayama(c(2.0), c(30.0), c(5.0)).unwrap(),
                Law::ramsete(c(2.0), c(0.7)).unwrap(),
            ];
            let trajs = [
                Trajectory::klancar_figure_eight(),
                Trajectory::circle(c(0.5), c(0.15), c(0.2), c(-0.1), c(0.3), true).unwrap(),
            ];
            for law in laws {
                for traj in trajs {
                    let ctl = Controller::new(Robot::turtlebot3_burger(), law, traj, c(0.01));
                    let q0 = Pose::new(c(1.3), c(0.6), c(-2.5));
                    let mut a = Simulation::new(ctl.unwrap(), q0).unwrap();
                    let mut b = a;
                    // 10 000 steps: past two cycles of the figure-eight's clock.
                    for _ in 0..10_000 {
                        let ra = a.step().unwrap();
                        let q = b.pose();
                        let rb = b.step_measured(&q).unwrap();
                        let bits = |r: &StepRecord<T>| {
                            let c = &r.command;
                            let mut v = std::vec![r.t];
                            v.extend(r.q.iter().chain(c.q_ref.iter()));
                            v.extend([c.u_ref[0], c.u_ref[1]]);
                            v.extend(c.e.iter().chain(c.u_cmd.iter()));
                            v.extend(c.wheel.iter().chain(r.u.iter()));
                            v.iter()
                                .map(|x| x.widen().to_bits())
                                .collect::<std::vec::Vec<_>>()
                        };
                        assert_eq!(bits(&ra), bits(&rb));
                        assert_eq!(ra.command.saturated, rb.command.saturated);
                    }
                    assert_eq!(a.pose()[2].widen().to_bits(), b.pose()[2].widen().to_bits());
                }
            }
        }
        run::<f64>();
        run::<f32>();
    }

    #[test]
    fn unicycle_rk4_keeps_non_finite_inputs_as_the_generic_rk4() {
        for (v, w) in [(f64::NAN, 1.0), (1.0, f64::INFINITY), (f64::INFINITY, 0.0)] {
            let q = Pose::new(0.5, -0.5, 1.0);
            let u = BodySpeed::new(v, w);
            let a = unicycle_rk4(&q, &u, 0.01);
            let b = rk4_step(&Unicycle, &q, &u, 0.01);
            for i in 0..3 {
                assert_eq!(a[i].is_nan(), b[i].is_nan());
                if !a[i].is_nan() {
                    assert_eq!(a[i].to_bits(), b[i].to_bits());
                }
            }
        }
    }
}
