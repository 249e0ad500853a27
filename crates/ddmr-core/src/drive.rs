//! What a motor drive does between a velocity setpoint and the wheel, and
//! where the two wheels take the robot: the physics of the ODrive emulator.
//!
//! Why in the core: the emulator used to run this arithmetic in Python, one
//! 8 kHz substep at a time, holding the interpreter lock that the 100 Hz
//! controller in the same process waits for. Here a whole control tick of
//! both axes and the plant is a few hundred nanoseconds of code the binding
//! runs with the lock released; a hardware-in-the-loop firmware could run
//! the same model on the target.
//!
//! The velocity loop is ODrive's (firmware 0.5/0.6 `controller.cpp`): a PI
//! loop on the velocity error at the current-loop rate, its torque clamped
//! to what the current limit allows, ODrive's anti-windup (the integrator
//! decays while clamped), and the rotor with the wheel's inertia reflected
//! through the gearbox, integrated by semi-implicit Euler (exact for a
//! constant acceleration). The plant is the unicycle integrated by the
//! core's RK4 from the wheels' actual speeds, held over each span.
//!
//! Units: the drive's own (motor turns, turn/s, Nm, A, kg·m²) inside a
//! [`VelocityLoop`]; SI at the plant (rad/s at the wheels, m, rad).
//! Every formula keeps the operation order of the Python model it replaced
//! (`firmware_sim/drive.py`, `firmware_sim/plant.py`), so both give the
//! same bits.

use crate::error::{positive, Error};
use crate::integrate::rk4_step;
use crate::kinematics::{wheels_to_body, Unicycle};
use crate::real::Real;
use crate::robot::Robot;
use crate::{math, Pose, WheelSpeeds};

/// ODrive's integrator decay per current-loop cycle while the torque is limited.
pub const INTEGRATOR_DECAY: f64 = 0.99;

/// An axis's velocity-loop gains and the inertia it moves. Validated: every
/// value finite, gains and limits > 0, the integrator gain and the wheel's
/// inertia ≥ 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveParams<T> {
    vel_gain: T,
    vel_integrator_gain: T,
    torque_constant: T,
    rotor_inertia: T,
    wheel_inertia: T,
    gear_ratio: T,
    substep: T,
}

fn nonnegative<T: Real>(name: &'static str, x: T) -> Result<T, Error> {
    if x.finite() && x >= T::ZERO {
        Ok(x)
    } else {
        Err(Error::invalid(name, "finite and >= 0", x.widen()))
    }
}

impl<T: Real> DriveParams<T> {
    /// Gains in Nm per turn/s (and per turn), torque constant in Nm/A,
    /// inertias in kg·m² (the rotor's at the motor, the wheel's at the
    /// wheel), gear ratio in motor turns per wheel turn, substep in s.
    pub fn new(
        vel_gain: T,
        vel_integrator_gain: T,
        torque_constant: T,
        rotor_inertia: T,
        wheel_inertia: T,
        gear_ratio: T,
        substep: T,
    ) -> Result<Self, Error> {
        Ok(Self {
            vel_gain: positive("vel_gain", vel_gain)?,
            vel_integrator_gain: nonnegative("vel_integrator_gain", vel_integrator_gain)?,
            torque_constant: positive("torque_constant", torque_constant)?,
            rotor_inertia: positive("rotor_inertia", rotor_inertia)?,
            wheel_inertia: nonnegative("wheel_inertia", wheel_inertia)?,
            gear_ratio: positive("gear_ratio", gear_ratio)?,
            substep: positive("substep", substep)?,
        })
    }

    /// The current-loop period (s) a tick is cut into.
    pub fn substep(&self) -> T {
        self.substep
    }

    /// kg·m² seen by the motor: `rotor + wheel/(gear·gear)`.
    pub fn inertia(&self) -> T {
        self.rotor_inertia + self.wheel_inertia / (self.gear_ratio * self.gear_ratio)
    }
}

/// One axis's velocity loop and shaft: velocities in motor turn/s, positions
/// in turns, torques in Nm. Plain state, so a caller may set any of it (a
/// disarmed drive clears the loop, a braked shaft stops).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct VelocityLoop<T> {
    /// Shaft velocity (turn/s).
    pub vel: T,
    /// Shaft position (turns).
    pub pos: T,
    /// ODrive's `vel_integrator_torque` (Nm).
    pub integrator: T,
    /// The last torque commanded (Nm).
    pub torque: T,
    /// Whether that torque was clamped.
    pub limited: bool,
}

impl<T: Real> VelocityLoop<T> {
    /// Disarmed: the loop's state is cleared (the shaft keeps its momentum).
    pub fn reset(&mut self) {
        self.integrator = T::ZERO;
        self.torque = T::ZERO;
        self.limited = false;
    }

    /// Runs the loop for `dt` s toward `vel_setpoint` against a `load`
    /// torque (Nm) with the torque limited by `current_limit` (A); returns
    /// the shaft's velocity then.
    ///
    /// `dt` is split into `n = max(1, ceil(dt/substep − 1e-9))` equal
    /// substeps `h = dt/n`; `accel = 1/(2π·J)`, `t_max = current_limit·Kt`.
    /// Per substep, in this order: `v_err = setpoint − vel`;
    /// `torque = Kp·v_err + integrator`; if `|torque| > t_max` the torque is
    /// `±t_max` (its sign) and `integrator·0.99`, else
    /// `integrator + (Ki·h)·v_err`; then `vel + ((torque − load)·accel)·h`
    /// and `pos + vel·h` with the new velocity.
    pub fn step(
        &mut self,
        p: &DriveParams<T>,
        vel_setpoint: T,
        dt: T,
        load: T,
        current_limit: T,
    ) -> T {
        let n = math::ceil(dt / p.substep - T::of_f64(1e-9));
        let n = if n > T::ONE { n } else { T::ONE };
        let h = dt / n;
        let accel = T::ONE / (T::TAU * p.inertia());
        let t_max = current_limit * p.torque_constant;
        let decay = T::of_f64(INTEGRATOR_DECAY);
        let ki_h = p.vel_integrator_gain * h;
        // n is an exact integer below 2^24 (f32) or 2^53 (f64): dt is one
        // control tick, a handful of substeps.
        for _ in 0..(n.widen() as u64) {
            let v_err = vel_setpoint - self.vel;
            let mut torque = p.vel_gain * v_err + self.integrator;
            self.limited = math::abs(torque) > t_max;
            if self.limited {
                // |torque| > t_max > 0: torque is neither zero nor NaN, so its
                // sign is that of the comparison.
                torque = if torque < T::ZERO { -t_max } else { t_max };
                self.integrator *= decay;
            } else {
                self.integrator += ki_h * v_err;
            }
            self.torque = torque;
            self.vel += (torque - load) * accel * h;
            self.pos += self.vel * h;
        }
        self.vel
    }
}

/// The robot the two wheels move: its true pose and the path length driven.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundTruth<T> {
    robot: Robot<T>,
    /// The true pose (m, m, rad; the heading is not wrapped).
    pub pose: Pose<T>,
    radius_scale: (T, T),
    /// Path length driven (m).
    pub distance: T,
}

impl<T: Real> GroundTruth<T> {
    /// A robot at `start` whose true wheel radii are `radius_scale`
    /// (right, left) times the nominal one.
    pub fn new(robot: Robot<T>, start: Pose<T>, radius_scale: (T, T)) -> Result<Self, Error> {
        for (name, x) in [("start.x", start[0]), ("start.y", start[1])] {
            crate::error::finite(name, x)?;
        }
        crate::error::finite("start.theta", start[2])?;
        positive("radius_scale.right", radius_scale.0)?;
        positive("radius_scale.left", radius_scale.1)?;
        Ok(Self {
            robot,
            pose: start,
            radius_scale,
            distance: T::ZERO,
        })
    }

    /// Drives `dt` s with the wheels at (θ̇_R, θ̇_L) rad/s, held: nothing
    /// for `dt ≤ 0` or both wheels at rest, else one RK4 step of the
    /// unicycle at `wheels_to_body(θ̇_R·scale_R, θ̇_L·scale_L)`, and the
    /// distance grows by `|v|·dt`.
    pub fn advance(&mut self, w_right: T, w_left: T, dt: T) {
        if dt <= T::ZERO || (w_right == T::ZERO && w_left == T::ZERO) {
            return;
        }
        let (sr, sl) = self.radius_scale;
        let u = wheels_to_body(&self.robot, &WheelSpeeds::new(w_right * sr, w_left * sl));
        self.pose = rk4_step(&Unicycle, &self.pose, &u, dt);
        self.distance += math::abs(u[0]) * dt;
    }
}

/// What an axis does in one tick, as its state machine decided it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisTick<T> {
    /// The velocity setpoint after the input mode (turn/s).
    pub setpoint: T,
    /// Whether the axis is in closed-loop control.
    pub armed: bool,
    /// The current limit in force (A).
    pub current_limit: T,
}

/// An axis's motion over one tick: its velocity then and the turns it made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisMotion<T> {
    /// Velocity at the end of the tick (turn/s).
    pub vel: T,
    /// Turns made during the tick (0 when it did not move).
    pub turns: T,
}

/// Moves one axis for `dt`: without a drive model the shaft turns at the
/// setpoint at once (`turns = vel·dt`); with one, an armed axis runs its
/// loop (`turns = pos_after − pos_before`), and a disarmed one is braked to
/// a stop with its loop cleared.
pub fn move_axis<T: Real>(
    drive: Option<(&DriveParams<T>, &mut VelocityLoop<T>)>,
    cmd: &AxisTick<T>,
    dt: T,
) -> AxisMotion<T> {
    match drive {
        None => AxisMotion {
            vel: cmd.setpoint,
            turns: cmd.setpoint * dt,
        },
        Some((p, lp)) if cmd.armed => {
            let before = lp.pos;
            let vel = lp.step(p, cmd.setpoint, dt, T::ZERO, cmd.current_limit);
            AxisMotion {
                vel,
                turns: lp.pos - before,
            }
        }
        Some((_, lp)) => {
            lp.reset();
            lp.vel = T::ZERO;
            AxisMotion {
                vel: T::ZERO,
                turns: T::ZERO,
            }
        }
    }
}

/// Motor speeds held over a span of ticks, integrated as one RK4 step when
/// they change: held speeds make the same motion however the span is cut,
/// and one step per change keeps the plant's cost off the 1 kHz tick.
///
/// The span's length is counted, not summed: `n` ticks of `dt` are the
/// product `n·dt` in `f64`, rounded to `T` once. A running sum of `dt` in
/// `f32` stops growing after 2^24 ticks of equal size (4.7 h at 1 kHz) and
/// drifts long before; in `f64` it drifts by the rounding of every addition.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeldSpan<T> {
    held: Option<(T, T)>,
    /// Ticks held, each `tick` s long.
    ticks: u64,
    tick: T,
    /// Wheel rad/s per motor turn/s, (right, left): `direction·(2π/gear)`.
    wheel_per_motor: (T, T),
}

impl<T: Real> HeldSpan<T> {
    /// `gear_ratio` motor turns per wheel turn (> 0), `directions` ±1
    /// (−1: a motor mounted mirrored).
    pub fn new(gear_ratio: T, directions: (i8, i8)) -> Result<Self, Error> {
        positive("gear_ratio", gear_ratio)?;
        let k = T::TAU / gear_ratio;
        let dir = |name, d: i8| match d {
            1 => Ok(T::ONE),
            -1 => Ok(-T::ONE),
            _ => Err(Error::invalid(name, "1 or -1", f64::from(d))),
        };
        Ok(Self {
            held: None,
            ticks: 0,
            tick: T::ZERO,
            wheel_per_motor: (
                dir("directions.right", directions.0)? * k,
                dir("directions.left", directions.1)? * k,
            ),
        })
    }

    /// Adds a tick of `dt` at motor speeds (right, left) turn/s; the span
    /// before a change of speeds (or of the tick's length) is driven first.
    pub fn add(&mut self, truth: &mut GroundTruth<T>, speeds: (T, T), dt: T) {
        if self.held != Some(speeds) || self.tick != dt {
            self.flush(truth);
            self.held = Some(speeds);
            self.tick = dt;
        }
        self.ticks += 1;
    }

    /// The span held so far (s): `ticks·dt`, a product in `f64` rounded to
    /// `T` once.
    pub fn span(&self) -> T {
        T::of_f64(self.ticks as f64 * self.tick.widen())
    }

    /// Drives the pending span, if any: the robot is where the ticks so far
    /// took it.
    pub fn flush(&mut self, truth: &mut GroundTruth<T>) {
        if let Some((r, l)) = self.held {
            let span = self.span();
            if span > T::ZERO {
                let (kr, kl) = self.wheel_per_motor;
                truth.advance(r * kr, l * kl, span);
            }
        }
        self.held = None;
        self.ticks = 0;
    }
}
