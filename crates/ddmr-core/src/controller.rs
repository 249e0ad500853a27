//! The fixed-rate control step a firmware calls every Ts.

use crate::error::{positive, Error};
use crate::kinematics::body_to_wheels;
use crate::law::Law;
use crate::math;
use crate::real::Real;
use crate::reference::Reference;
use crate::robot::Robot;
use crate::saturation::saturate;
use crate::tracking::tracking_error_with;
use crate::trajectory::{RefPoint, Trajectory};
use crate::{BodySpeed, Pose, TrackingError, WheelSpeeds};

/// The default control period Ts (s): a 100 Hz loop.
pub const DEFAULT_TS: f64 = 0.01;

/// What one control step decides, with the intermediate values a log or a
/// test wants to see.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command<T> {
    /// The reference pose (x_r, y_r, θ_r) at this step's time.
    pub q_ref: Pose<T>,
    /// The reference's body speeds (v_r, ω_r): the feed-forward.
    pub u_ref: BodySpeed<T>,
    /// The tracking error (e1, e2, e3), eq. (10).
    pub e: TrackingError<T>,
    /// The law's body-speed demand (v, ω), before saturation.
    pub u_cmd: BodySpeed<T>,
    /// The wheel-speed command (θ̇_R, θ̇_L) in rad/s, after saturation.
    pub wheel: WheelSpeeds<T>,
    /// Whether the wheel-speed limit scaled this command down.
    pub saturated: bool,
}

/// Reference, law and robot, ready to be stepped.
///
/// Stateless between steps (time comes in as an argument), so a firmware
/// can hold it in a `static`, and a missed tick cannot desynchronise it.
///
/// The loop's clock is the step count `k` with the period held exactly in
/// `f64` (see [`Controller::clock`]): a `f32` time `k·Ts` would stop
/// advancing after 36 h at 100 Hz (its spacing exceeds Ts), and a `f32` Ts
/// (0.01 is 0.009999999776) drifts 2.2e-8 s a second.
///
/// `R` is what it tracks: an analytic [`Trajectory`] by default, or any
/// [`Reference`] (a sampled path borrowing the caller's buffers).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Controller<T, R = Trajectory<T>> {
    robot: Robot<T>,
    law: Law<T>,
    trajectory: R,
    ts: T,
    period: f64,
}

impl<T: Real, R: Reference<T>> Controller<T, R> {
    /// A controller running every `ts` seconds (finite and > 0), the clock's
    /// period being `ts` itself. A `f32` firmware that wants its clock
    /// exact passes the period as `f64` to [`Controller::with_period`].
    pub fn new(robot: Robot<T>, law: Law<T>, trajectory: R, ts: T) -> Result<Self, Error> {
        Self::with_period(robot, law, trajectory, positive("dt", ts)?.widen())
    }

    /// A controller running every `ts` seconds (finite and > 0, and still
    /// > 0 in `T`), the clock counting periods of exactly `ts`.
    pub fn with_period(
        robot: Robot<T>,
        law: Law<T>,
        trajectory: R,
        ts: f64,
    ) -> Result<Self, Error> {
        let period = positive("dt", ts)?;
        Ok(Self {
            robot,
            law,
            trajectory,
            ts: positive("dt", T::of_f64(period))?,
            period,
        })
    }

    /// The robot model the controller assumes.
    pub fn robot(&self) -> &Robot<T> {
        &self.robot
    }
    /// The tracking law.
    pub fn law(&self) -> &Law<T> {
        &self.law
    }
    /// The reference trajectory.
    pub fn trajectory(&self) -> &R {
        &self.trajectory
    }
    /// The control period Ts (s), in `T` (the RK4 step of a simulation).
    pub fn ts(&self) -> T {
        self.ts
    }
    /// The control period Ts (s) the clock counts, exactly as given.
    pub fn period(&self) -> f64 {
        self.period
    }

    /// The time of step `k`, t = k·Ts in `f64`: a product, not a running
    /// sum, so the clock never drifts, and exact to 1 ulp of `f64` (0.3 ns
    /// after 30 days) while `k < 2^53`.
    #[inline]
    pub fn clock(&self, k: u64) -> f64 {
        k as f64 * self.period
    }

    /// The time of step `k` in `T`, as a record shows it: the clock rounded
    /// once. Only a label: the reference is sampled from the `f64` clock.
    #[inline]
    pub fn time_of(&self, k: u64) -> T {
        T::of_f64(self.clock(k))
    }

    /// One control step for measured pose `q` at time `t`.
    ///
    /// Non-finite input, or a command that overflows, is refused with
    /// [`Error::NonFinite`]: the caller keeps its last safe command. A loop
    /// should prefer [`Controller::step_at`], whose time cannot run out of
    /// precision.
    #[inline]
    pub fn step(&self, q: &Pose<T>, t: T) -> Result<Command<T>, Error> {
        let reference = self.trajectory.sample(t);
        self.decide(q, t, reference, None)
    }

    /// The step's checks and arithmetic, given the reference at `t` and,
    /// if the caller has them, (sin θ, cos θ) of `q`'s heading from
    /// [`math::sin_cos`] (the same bits this would compute).
    #[inline]
    fn decide(
        &self,
        q: &Pose<T>,
        t: T,
        reference: RefPoint<T>,
        heading: Option<(T, T)>,
    ) -> Result<Command<T>, Error> {
        if !(q[0].finite() && q[1].finite() && q[2].finite()) {
            return Err(Error::NonFinite {
                what: "measured pose",
            });
        }
        if !t.finite() {
            return Err(Error::NonFinite { what: "time" });
        }
        let sc = match heading {
            Some(sc) => sc,
            None => math::sin_cos(q[2]),
        };
        let e = tracking_error_with(&reference.pose, q, sc);
        let u_cmd = self.law.command(&e, reference.v, reference.w);
        let (wheel, saturated) = saturate(
            &body_to_wheels(&self.robot, &u_cmd),
            self.robot.max_wheel_speed(),
        );
        if !(wheel[0].finite() && wheel[1].finite()) {
            return Err(Error::NonFinite {
                what: "wheel-speed command",
            });
        }
        Ok(Command {
            q_ref: reference.pose,
            u_ref: BodySpeed::new(reference.v, reference.w),
            e,
            u_cmd,
            wheel,
            saturated,
        })
    }

    /// [`Controller::step`] at step `k`: the reference at the `f64` clock
    /// k·Ts, a periodic trajectory's phase wrapped there before anything is
    /// rounded to `T` ([`Trajectory::sample_clock`]), so a `f32` loop's
    /// reference neither repeats nor drifts over days.
    #[inline]
    pub fn step_at(&self, q: &Pose<T>, k: u64) -> Result<Command<T>, Error> {
        self.step_clock(q, self.clock(k))
    }

    /// [`Controller::step`] at a time `t` the caller keeps in `f64` (its own
    /// clock, e.g. k·Ts): the reference is sampled as [`Controller::step_at`]
    /// samples it, so a `f32` controller on a host's `f64` clock neither
    /// repeats nor drifts over days either.
    #[inline]
    pub fn step_clock(&self, q: &Pose<T>, t: f64) -> Result<Command<T>, Error> {
        if !t.is_finite() {
            return Err(Error::NonFinite { what: "time" });
        }
        self.decide(q, T::of_f64(t), self.trajectory.sample_clock(t), None)
    }

    /// [`Controller::step_at`] given `(sin θ, cos θ)` of `q`'s heading as
    /// [`math::sin_cos`] returns them: a simulation, which needs them again
    /// for its plant's RK4, computes them once. The same bits as
    /// [`Controller::step_at`] when `heading` is `math::sin_cos(q[2])`.
    #[inline]
    pub fn step_at_with(&self, q: &Pose<T>, k: u64, heading: (T, T)) -> Result<Command<T>, Error> {
        let t = self.clock(k);
        if !t.is_finite() {
            return Err(Error::NonFinite { what: "time" });
        }
        self.decide(
            q,
            T::of_f64(t),
            self.trajectory.sample_clock(t),
            Some(heading),
        )
    }
}

/// A loop's own state beside a stateless [`Controller`]: how many steps it
/// has accepted (its clock's `k`) and the last accepted command, which it
/// keeps sending when a step is refused.
///
/// Kept apart from the controller so that the controller stays `Copy` and
/// stateless (a firmware's `static`), while a host loop that wants the
/// bookkeeping gets it from the core rather than writing its own.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ticks<T> {
    k: u64,
    last: Option<(T, Command<T>)>,
}

impl<T: Real> Default for Ticks<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Real> Ticks<T> {
    /// No step taken yet.
    pub const fn new() -> Self {
        Ticks { k: 0, last: None }
    }

    /// Steps accepted since [`Ticks::new`] or [`Ticks::reset`].
    pub fn k(&self) -> u64 {
        self.k
    }

    /// The last accepted command and its time (as the record shows it).
    pub fn last(&self) -> Option<&(T, Command<T>)> {
        self.last.as_ref()
    }

    /// One step of `c` for pose `q`: at the caller's `f64` time `t`
    /// ([`Controller::step_clock`]) or, without one, at the own clock
    /// ([`Controller::step_at`] at `k`). Accepted, it counts and becomes
    /// [`Ticks::last`]; refused, nothing changes.
    pub fn step<R: Reference<T>>(
        &mut self,
        c: &Controller<T, R>,
        q: &Pose<T>,
        t: Option<f64>,
    ) -> Result<(T, Command<T>), Error> {
        let stepped = match t {
            Some(t) => (T::of_f64(t), c.step_clock(q, t)?),
            None => (c.time_of(self.k), c.step_at(q, self.k)?),
        };
        self.accepted(1, Some(stepped));
        Ok(stepped)
    }

    /// Counts `n` steps accepted elsewhere (a batch), the last of them
    /// `last` (None keeps the previous one).
    pub fn accepted(&mut self, n: u64, last: Option<(T, Command<T>)>) {
        self.k += n;
        if last.is_some() {
            self.last = last;
        }
    }

    /// Back to no step taken.
    pub fn reset(&mut self) {
        *self = Self::new();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gains::Gains;

    /// 30 days at 100 Hz.
    const K: u64 = 30 * 86_400 * 100;

    fn controller(traj: Trajectory<f64>) -> Controller<f32> {
        let law = Law::Linear(Gains::pole_placement_with_guard(0.6, 2.0, 0.01).unwrap());
        Controller::with_period(
            Robot::<f64>::turtlebot3_burger().cast().unwrap(),
            law.cast().unwrap(),
            traj.cast().unwrap(),
            DEFAULT_TS,
        )
        .unwrap()
    }

    /// The f32 reference after 30 days against the f64 evaluation of the
    /// same (f32-rounded) parameters at the exact time: the clock alone is
    /// under test. Measured: ≤ 1.1e-7 m and 2.9e-7 rad; a f32 time k·Ts
    /// gave 8–10 mm there.
    #[test]
    fn f32_reference_after_30_days_is_within_a_micrometre_of_the_f64_truth() {
        let trajs = [
            Trajectory::klancar_figure_eight(),
            Trajectory::lemniscate(1.0, 40.0, 0.0, 0.0).unwrap(),
            Trajectory::circle(1.0, 0.2, 0.5, -0.5, 0.3, true).unwrap(),
            Trajectory::constant(0.1, 0.2, Pose::new(1.0, 2.0, 0.5)).unwrap(),
        ];
        for traj in trajs {
            let ctl = controller(traj);
            let truth_traj = ctl.trajectory().cast::<f64>().unwrap();
            for k in [K, K + 1, K + 12_345] {
                let got = ctl.trajectory().sample_clock(ctl.clock(k));
                let truth = truth_traj.sample(k as f64 * DEFAULT_TS);
                let dx = got.pose[0].widen() - truth.pose[0];
                let dy = got.pose[1].widen() - truth.pose[1];
                let dth = crate::tracking::wrap_angle(got.pose[2].widen() - truth.pose[2]);
                assert!(libm::sqrt(dx * dx + dy * dy) < 1e-6, "{traj:?} at {k}");
                assert!(libm::fabs(dth) < 1e-6, "{traj:?} at {k}: {dth}");
                assert!(libm::fabs(got.v.widen() - truth.v) < 1e-6);
                assert!(libm::fabs(got.w.widen() - truth.w) < 1e-6);
            }
        }
    }

    /// The loop's state counts accepted steps only, keeps the last one
    /// through a refusal, and steps at its own clock k·Ts when given no
    /// time: the same command as `step_at(q, k)`.
    #[test]
    fn ticks_count_accepted_steps_and_keep_the_last_through_a_refusal() {
        let ctl = controller(Trajectory::circle(1.0, 0.2, 0.0, 0.0, 0.0, false).unwrap());
        let q = Pose::new(0.9, 0.1, 1.5);
        let mut ticks = Ticks::new();
        for k in 0..3 {
            let (t, c) = ticks.step(&ctl, &q, None).unwrap();
            assert_eq!(c, ctl.step_at(&q, k).unwrap());
            assert_eq!(t, ctl.time_of(k));
        }
        let good = *ticks.last().unwrap();
        let bad = Pose::new(f32::NAN, 0.0, 0.0);
        assert!(ticks.step(&ctl, &bad, None).is_err());
        assert!(ticks.step(&ctl, &q, Some(f64::INFINITY)).is_err());
        assert_eq!((ticks.k(), ticks.last()), (3, Some(&good)));
        let (t, c) = ticks.step(&ctl, &q, Some(2.5)).unwrap();
        assert_eq!((t, c), (2.5, ctl.step_clock(&q, 2.5).unwrap()));
        assert_eq!(ticks.k(), 4);
        ticks.accepted(10, None);
        assert_eq!((ticks.k(), ticks.last()), (14, Some(&(t, c))));
        ticks.reset();
        assert_eq!((ticks.k(), ticks.last()), (0, None));
    }

    /// A f32 t = k·Ts stops advancing after 2^17 s (its spacing exceeds
    /// 10 ms); the f64 clock still moves the reference by speed·Ts a step.
    #[test]
    fn the_clock_still_advances_one_period_a_step_after_30_days() {
        let ctl = controller(Trajectory::circle(1.0, 0.2, 0.0, 0.0, 0.0, false).unwrap());
        let a = ctl.trajectory().sample_clock(ctl.clock(K));
        let b = ctl.trajectory().sample_clock(ctl.clock(K + 1));
        let step = libm::hypot(
            (b.pose[0] - a.pose[0]).widen(),
            (b.pose[1] - a.pose[1]).widen(),
        );
        // 0.2 m/s · 10 ms = 2 mm, to f32's resolution of a unit circle.
        assert!(libm::fabs(step - 0.002) < 1e-6, "{step}");
        assert!(ctl.clock(K + 1) > ctl.clock(K));
    }
}
