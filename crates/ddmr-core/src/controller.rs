//! The fixed-rate control step a firmware calls every Ts.

use crate::error::{positive, Error};
use crate::kinematics::body_to_wheels;
use crate::law::Law;
use crate::real::Real;
use crate::reference::Reference;
use crate::robot::Robot;
use crate::saturation::saturate;
use crate::tracking::tracking_error;
use crate::trajectory::{RefPoint, Trajectory};
use crate::{BodySpeed, Pose, TrackingError, WheelSpeeds};

/// The default control period Ts (s): a 100 Hz loop.
pub const DEFAULT_TS: f64 = 0.01;

/// What one control step decides, with the intermediate values a log or a
/// test wants to see.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command<T> {
    /// The reference at this step's time.
    pub reference: RefPoint<T>,
    /// The tracking error, eq. (10).
    pub error: TrackingError<T>,
    /// The law's body-speed demand (v, ω), before saturation.
    pub demand: BodySpeed<T>,
    /// The wheel-speed command (θ̇_R, θ̇_L) in rad/s, after saturation.
    pub wheels: WheelSpeeds<T>,
    /// Whether the wheel-speed limit scaled this command down.
    pub saturated: bool,
}

/// Reference, law and robot, ready to be stepped.
///
/// Stateless between steps (time comes in as an argument), so a firmware
/// can hold it in a `static`, and a missed tick cannot desynchronise it.
/// `R` is what it tracks: an analytic [`Trajectory`] by default, or any
/// [`Reference`] (a sampled path borrowing the caller's buffers).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Controller<T, R = Trajectory<T>> {
    robot: Robot<T>,
    law: Law<T>,
    trajectory: R,
    ts: T,
}

impl<T: Real, R: Reference<T>> Controller<T, R> {
    /// A controller running every `ts` seconds (finite and > 0).
    pub fn new(robot: Robot<T>, law: Law<T>, trajectory: R, ts: T) -> Result<Self, Error> {
        Ok(Self {
            robot,
            law,
            trajectory,
            ts: positive("dt", ts)?,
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
    /// The control period Ts (s).
    pub fn ts(&self) -> T {
        self.ts
    }

    /// The time of step `k`, t = k·Ts: a product, not a running sum, so
    /// the clock never drifts however long the loop runs.
    #[inline]
    pub fn time_of(&self, k: u64) -> T {
        T::of_count(k) * self.ts
    }

    /// One control step for measured pose `q` at time `t`.
    ///
    /// Non-finite input, or a command that overflows, is refused with
    /// [`Error::NonFinite`]: the caller keeps its last safe command.
    #[inline]
    pub fn step(&self, q: &Pose<T>, t: T) -> Result<Command<T>, Error> {
        if !(q[0].finite() && q[1].finite() && q[2].finite()) {
            return Err(Error::NonFinite {
                what: "measured pose",
            });
        }
        if !t.finite() {
            return Err(Error::NonFinite { what: "time" });
        }
        let reference = self.trajectory.sample(t);
        let error = tracking_error(&reference.pose, q);
        let demand = self.law.command(&error, reference.v, reference.w);
        let (wheels, saturated) = saturate(
            &body_to_wheels(&self.robot, &demand),
            self.robot.max_wheel_speed(),
        );
        if !(wheels[0].finite() && wheels[1].finite()) {
            return Err(Error::NonFinite {
                what: "wheel-speed command",
            });
        }
        Ok(Command {
            reference,
            error,
            demand,
            wheels,
            saturated,
        })
    }

    /// [`Controller::step`] at step `k` (t = k·Ts).
    #[inline]
    pub fn step_at(&self, q: &Pose<T>, k: u64) -> Result<Command<T>, Error> {
        self.step(q, self.time_of(k))
    }
}
