//! The closed loop in simulation: the controller driving an RK4 unicycle.

use crate::controller::{Command, Controller};
use crate::error::Error;
use crate::integrate::rk4_step;
use crate::kinematics::{wheels_to_body, Unicycle};
use crate::real::Real;
use crate::reference::Reference;
use crate::robot::Robot;
use crate::trajectory::Trajectory;
use crate::{BodySpeed, Pose};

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
        let q = self.q;
        self.step_measured(&q)
    }

    /// As [`Simulation::step`], but the controller sees `measured` (an
    /// estimate such as odometry) instead of the true pose, which alone the
    /// plant integrates. The record's `q` is the true pose; its
    /// `command.error` is the error the controller acted on.
    #[inline]
    pub fn step_measured(&mut self, measured: &Pose<T>) -> Result<StepRecord<T>, Error> {
        let t = self.controller.time_of(self.k);
        let command = self.controller.step_at(measured, self.k)?;
        let u = wheels_to_body(&self.plant, &command.wheels);
        let record = StepRecord {
            t,
            q: self.q,
            command,
            u,
        };
        self.q = rk4_step(&Unicycle, &self.q, &u, self.controller.ts());
        self.k += 1;
        Ok(record)
    }
}
