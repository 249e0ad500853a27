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

#[cfg(test)]
mod record_bits {
    extern crate std;
    use super::StepRecord;
    use crate::real::Real;

    impl<T: Real> StepRecord<T> {
        /// Every number of the record as bits (t, q, q_ref, u_ref, e, u_cmd,
        /// wheel, u), for the tests that compare two runs bit for bit.
        pub(crate) fn bits(&self) -> std::vec::Vec<u64> {
            let c = &self.command;
            let mut v = std::vec![self.t];
            v.extend(self.q.iter().chain(c.q_ref.iter()));
            v.extend([c.u_ref[0], c.u_ref[1]]);
            v.extend(c.e.iter().chain(c.u_cmd.iter()));
            v.extend(c.wheel.iter().chain(self.u.iter()));
            v.iter().map(|x| x.widen().to_bits()).collect()
        }
    }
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

    /// The first half of a step split where its sines and cosines are
    /// taken, so that [`step_lanes`] can take them for several runs at
    /// once: the command from `measured` (None: the true pose, whose sine
    /// and cosine the plant's first RK4 stage then shares), given `heading`
    /// = [`math::sin_cos`] of the heading the controller sees, written
    /// into `half` in place (a batch keeps its runs' halves in one array
    /// rather than moving them). Nothing advances; on error the step is
    /// refused as [`Simulation::step`] and [`Simulation::step_measured`]
    /// refuse it.
    #[inline(always)]
    fn begin_into(
        &self,
        measured: Option<&Pose<T>>,
        heading: (T, T),
        half: &mut HalfStep<T>,
    ) -> Result<(), Error> {
        let seen = measured.unwrap_or(&self.q);
        let r = &mut half.record;
        r.command = self.controller.step_at_with(seen, self.k, heading)?;
        r.t = self.controller.time_of(self.k);
        r.q = self.q;
        r.u = wheels_to_body(&self.plant, &r.command.wheel);
        half.k1 = match measured {
            Some(_) => None,
            None => Some(heading),
        };
        half.headings = unicycle_rk4_headings(&self.q, &r.u, self.controller.ts());
        Ok(())
    }

    /// The second half of a step begun by `begin_into`, given
    /// [`math::sin_cos`] of `half.headings` (`sc2` of the first, `sc4` of
    /// the second): the plant's RK4 step with the command held, in
    /// [`unicycle_rk4`]'s operation order.
    #[inline(always)]
    fn finish(&mut self, half: &HalfStep<T>, sc2: (T, T), sc4: (T, T)) {
        let q = &half.record.q;
        let sc1 = match half.k1 {
            Some(sc) => sc,
            None => math::sin_cos(q[2]),
        };
        self.q = unicycle_rk4_of(q, [sc1, sc2, sc4], &half.record.u, self.controller.ts());
        self.k += 1;
    }
}

/// A step decided but not yet integrated ([`step_lanes`]): its record,
/// and what the plant's RK4 needs the sines and cosines of.
#[derive(Debug, Clone, Copy)]
struct HalfStep<T> {
    record: StepRecord<T>,
    /// (sin θ, cos θ) of the start pose, when the controller saw it too.
    k1: Option<(T, T)>,
    /// RK4's second- and fourth-stage headings, θ + ω·h/2 and θ + ω·h
    /// ([`unicycle_rk4_headings`]).
    headings: [T; 2],
}

impl<T: Real> HalfStep<T> {
    /// A slot for `begin_into` to fill.
    fn vacant() -> Self {
        let z = T::ZERO;
        let two = BodySpeed::new(z, z);
        let three = Pose::new(z, z, z);
        HalfStep {
            record: StepRecord {
                t: z,
                q: three,
                command: Command {
                    q_ref: three,
                    u_ref: two,
                    e: TrackingError::new(z, z, z),
                    u_cmd: two,
                    wheel: crate::WheelSpeeds::new(z, z),
                    saturated: false,
                },
                u: two,
            },
            k1: None,
            headings: [z; 2],
        }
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
pub fn unicycle_rk4_with<T: Real>(q: &Pose<T>, sc1: (T, T), u: &BodySpeed<T>, h: T) -> Pose<T> {
    let [a2, a4] = unicycle_rk4_headings(q, u, h);
    unicycle_rk4_of(q, [sc1, math::sin_cos(a2), math::sin_cos(a4)], u, h)
}

/// The headings of [`unicycle_rk4`]'s second (and third) and fourth
/// stages, θ + ω·(h·½) and θ + ω·h, as it computes them.
#[inline(always)]
pub fn unicycle_rk4_headings<T: Real>(q: &Pose<T>, u: &BodySpeed<T>, h: T) -> [T; 2] {
    let half = h * T::HALF;
    let w = u[1];
    // x + k1·half and x + k2·half have the same heading, since k1[2] = k2[2] = ω;
    // k4's is x + k3·h with k3[2] = ω.
    [q[2] + w * half, q[2] + w * h]
}

/// [`unicycle_rk4`] given [`math::sin_cos`] of its three headings: θ
/// (k1's) and the two of [`unicycle_rk4_headings`], in the same operation
/// order, so that a caller may take those sines and cosines elsewhere (in
/// lanes, for several runs at once).
#[inline(always)]
pub fn unicycle_rk4_of<T: Real>(
    q: &Pose<T>,
    [(s1, c1), (s2, c2), (s4, c4)]: [(T, T); 3],
    u: &BodySpeed<T>,
    h: T,
) -> Pose<T> {
    let sixth = h / T::of_f64(6.0);
    let (v, w) = (u[0], u[1]);
    let k1 = Vector3::new(v * c1, v * s1, w);
    let k2 = Vector3::new(v * c2, v * s2, w);
    let k3 = k2;
    let k4 = Vector3::new(v * c4, v * s4, w);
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
        self.score(&r)
    }

    /// The rest of a step once the plant has moved: the sample scored
    /// against the true pose, the encoders advanced.
    #[inline(always)]
    fn score(&mut self, r: &StepRecord<T>) -> Result<ScoredStep<T>, Error> {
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

    /// The heading the controller sees this step: the true pose's, or with
    /// encoders the odometry's ([`step_lanes`] takes its sine and cosine).
    #[inline]
    pub fn seen_heading(&self) -> T {
        match &self.feedback {
            Some(f) => f.pose()[2],
            None => self.sim.pose()[2],
        }
    }

    /// [`Simulation::begin_into`] for this run, given `heading` =
    /// [`math::sin_cos`] of [`ScoredRun::seen_heading`]. On error the run
    /// is over.
    #[inline(always)]
    fn begin_into(&self, heading: (T, T), half: &mut HalfStep<T>) -> Result<(), Error> {
        match &self.feedback {
            Some(f) => self.sim.begin_into(Some(&f.pose()), heading, half),
            None => self.sim.begin_into(None, heading, half),
        }
    }

    /// The second half of a step begun by `begin_into` on this run: the
    /// plant's step, the sample scored, the encoders advanced. On error
    /// (the encoders' odometry) the run is over.
    #[inline(always)]
    fn finish(
        &mut self,
        half: &HalfStep<T>,
        sc2: (T, T),
        sc4: (T, T),
    ) -> Result<ScoredStep<T>, Error> {
        self.sim.finish(half, sc2, sc4);
        self.score(&half.record)
    }

    /// The metrics so far.
    pub fn metrics(&self) -> crate::metrics::RunMetrics {
        self.acc.finish()
    }
}

/// One step of every run in `runs` (`None`: a run that is over), each
/// bit for bit its [`ScoredRun::step_scored`], with the step's sines and
/// cosines taken N runs at a time by `sincos` (the controller's heading,
/// then RK4's two others): `sincos` must give [`math::sin_cos`] of every
/// lane, as [`math::sin_cos_lanes`] does, and a caller passes that
/// function compiled for the widest vectors the CPU has.
///
/// Each run's own operations and their order are those of `step_scored`;
/// only the runs' steps interleave, and runs share nothing but a
/// [`SharedReference`] set before the call, so no run's bits depend on
/// another's, nor on which runs are over. `done(i, result)` gets run `i`'s
/// step; a run whose step fails is set to `None` after its `done`. Lanes
/// without a live run take the argument zero.
#[inline]
pub fn step_lanes<T, R, const N: usize>(
    runs: &mut [Option<ScoredRun<T, R>>],
    sincos: impl Fn([T; N]) -> ([T; N], [T; N]),
    mut done: impl FnMut(usize, Result<ScoredStep<T>, Error>),
) where
    T: Real,
    R: Reference<T>,
{
    // Filled in place by each chunk's live runs (what a slot held before
    // is never read).
    let mut halves = [HalfStep::vacant(); N];
    for (chunk, runs) in runs.chunks_mut(N).enumerate() {
        let mut x = [T::ZERO; N];
        for (x, run) in x.iter_mut().zip(runs.iter()) {
            if let Some(r) = run {
                *x = r.seen_heading();
            }
        }
        let (s, c) = sincos(x);
        // A refused command ends its run here; `done` hears of it below, in
        // the one loop that calls it (so that it is inlined once).
        let mut refused = [None; N];
        let (mut a2, mut a4) = ([T::ZERO; N], [T::ZERO; N]);
        for (j, run) in runs.iter_mut().enumerate() {
            let Some(r) = run else { continue };
            match r.begin_into((s[j], c[j]), &mut halves[j]) {
                Ok(()) => [a2[j], a4[j]] = halves[j].headings,
                Err(e) => {
                    refused[j] = Some(e);
                    *run = None;
                }
            }
        }
        let (s2, c2) = sincos(a2);
        let (s4, c4) = sincos(a4);
        for (j, (run, half)) in runs.iter_mut().zip(&halves).enumerate() {
            let res = match (run.as_mut(), refused[j]) {
                (_, Some(e)) => Err(e),
                (Some(r), None) => r.finish(half, (s2[j], c2[j]), (s4[j], c4[j])),
                (None, None) => continue,
            };
            let failed = res.is_err();
            done(chunk * N + j, res);
            if failed {
                *run = None;
            }
        }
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
                        assert_eq!(ra.bits(), rb.bits());
                        assert_eq!(ra.command.saturated, rb.command.saturated);
                    }
                    assert_eq!(a.pose()[2].widen().to_bits(), b.pose()[2].widen().to_bits());
                }
            }
        }
        run::<f64>();
        run::<f32>();
    }

    /// `step_lanes` gives every run the bits of its own `step_scored`, step
    /// for step: groups that fill the lanes and groups that do not, runs
    /// with and without encoders, three laws, a run that is over from the
    /// start, and a run whose command overflows at its first step (it stops
    /// alone). In f64 (the lane-wise sincos) and f32 (scalar lane by lane).
    #[test]
    fn step_lanes_is_each_runs_step_scored_bit_for_bit() {
        use crate::encoder::Encoder;
        use crate::{Controller, Gains, Law, Robot};
        fn run<T: Real, const N: usize>() {
            let c = T::of_f64;
            let laws: [Law<T>; 3] = [
                Gains::scheduled(c(0.9), c(85.0)).unwrap().into(),
                Law::kanayama(c(2.0), c(30.0), c(5.0)).unwrap(),
                Law::ramsete(c(2.0), c(0.7)).unwrap(),
            ];
            let traj = Trajectory::<T>::klancar_figure_eight();
            let shared = SharedReference::<T>::new();
            let robot = Robot::turtlebot3_burger();
            let encoder = Encoder::new(1024.0, 0.5).unwrap();
            let make = |i: usize| {
                // Near the type's largest float: the law's command overflows.
                let big = if c(1.7e308).finite() { 1.7e308 } else { 3.0e38 };
                let x = if i == 5 { big } else { 1.1 + 0.01 * i as f64 };
                let q0 = Pose::new(c(x), c(0.8), c(0.3 * i as f64 - 1.0));
                let ctl = Controller::with_period(robot, laws[i % 3], &shared, 0.01).unwrap();
                let feedback = (i % 4 == 1)
                    .then(|| EncoderFeedback::new(encoder, i as u64, robot, q0).unwrap());
                ScoredRun::new(Simulation::new(ctl, q0).unwrap(), feedback)
            };
            for size in [N - 1, N, 2 * N + 1, 11] {
                let mut lanes: std::vec::Vec<_> = (0..size).map(|i| Some(make(i))).collect();
                let mut alone: std::vec::Vec<_> = (0..size).map(|i| Some(make(i))).collect();
                lanes[2] = None;
                alone[2] = None;
                for k in 0..3_000u64 {
                    shared.set(traj.sample_clock(k as f64 * 0.01));
                    let mut got = std::vec![None; size];
                    step_lanes::<T, _, N>(&mut lanes, math::sin_cos_lanes, |i, r| {
                        assert!(got[i].is_none());
                        got[i] = Some(r);
                    });
                    for (i, run) in alone.iter_mut().enumerate() {
                        let Some(r) = run else {
                            assert!(got[i].is_none() && lanes[i].is_none(), "{i} at {k}");
                            continue;
                        };
                        let want = r.step_scored();
                        let have = got[i].take().expect("a live run steps");
                        assert_eq!(want.is_err(), have.is_err(), "{i} at {k}");
                        match (want, have) {
                            (Ok(a), Ok(b)) => {
                                let bits = |s: &ScoredStep<T>| {
                                    let mut v: std::vec::Vec<u64> =
                                        s.q.iter()
                                            .chain(s.e.iter())
                                            .map(|x| x.widen().to_bits())
                                            .collect();
                                    v.extend([
                                        s.sample.position.to_bits(),
                                        s.sample.heading.to_bits(),
                                    ]);
                                    v
                                };
                                assert_eq!(bits(&a), bits(&b), "{i} at {k}");
                            }
                            _ => {
                                assert!(i == 5 && k == 0, "{i} at {k}");
                                *run = None;
                                assert!(lanes[i].is_none());
                            }
                        }
                    }
                }
                if size > 5 {
                    assert!(lanes[5].is_none() && alone[5].is_none(), "run 5 stops");
                }
                for (a, b) in alone.iter().zip(&lanes) {
                    match (a, b) {
                        (Some(a), Some(b)) => assert_eq!(a.metrics(), b.metrics()),
                        (a, b) => assert!(a.is_none() && b.is_none()),
                    }
                }
            }
        }
        run::<f64, 4>();
        run::<f64, 8>();
        run::<f32, 4>();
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
