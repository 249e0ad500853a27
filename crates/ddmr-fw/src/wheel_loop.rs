//! The wheel loop: feedback in, odometry, controller, commands out,
//! supervised by the core's [`ddmr_core::supervision`] (the host loop's
//! checks, counted in ticks). This module only routes frames and ticks.

use crate::config;
use ddmr_core::can::{CodecError, ExtendedId, Frame, Id};
use ddmr_core::drivers::odrive::{Message, ODrive};
use ddmr_core::drivers::Feedback;
use ddmr_core::kinematics::rad_to_rev;
use ddmr_core::reference::Source;
use ddmr_core::supervision::{self, Supervisor};
use ddmr_core::{Controller, Error, Odometry, Pose};

/// The frame that makes a tick in lockstep: an extended id (ODrive's CAN
/// Simple uses only 11-bit ids, so no drive can send it) with no data. The
/// emulator sends it after each period's feedback; the firmware computes
/// that period's commands from the frames before it.
pub const TICK_ID: u32 = 0x1DD_0000;

/// Whether `frame` is the lockstep tick.
pub fn is_tick(frame: &Frame) -> bool {
    matches!(frame.id(), Id::Extended(e) if e == ExtendedId::new(TICK_ID).unwrap())
        && frame.dlc() == 0
}

/// Why a run ended; the values are `ddmr run`'s exit statuses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Fault {
    /// The trajectory ran to its end.
    Finished = 0,
    /// A heartbeat reported an axis error or a state other than closed loop.
    DriveError = 3,
    /// An axis's heartbeat stopped for the heartbeat timeout.
    HeartbeatLost = 4,
    /// No new encoder estimate from an axis for the stale-ticks limit.
    StaleFeedback = 5,
    /// A wheel's encoder velocity stayed off its command.
    NotFollowing = 6,
    /// An encoder estimate no wheel can produce.
    ImplausibleFeedback = 7,
    /// The controller (or the odometry) refused the feedback.
    Controller = 10,
}

impl Fault {
    /// Every fault, for [`Fault::from_status`].
    pub const ALL: [Fault; 7] = [
        Fault::Finished,
        Fault::DriveError,
        Fault::HeartbeatLost,
        Fault::StaleFeedback,
        Fault::NotFollowing,
        Fault::ImplausibleFeedback,
        Fault::Controller,
    ];

    /// The fault whose exit status is `status` (`fault as u8`), if any: how a
    /// fault stored as a number (an atomic between two tasks) reads back.
    pub fn from_status(status: u8) -> Option<Fault> {
        Fault::ALL.into_iter().find(|f| *f as u8 == status)
    }
}

impl From<supervision::Fault> for Fault {
    fn from(f: supervision::Fault) -> Self {
        match f {
            supervision::Fault::DriveError => Fault::DriveError,
            supervision::Fault::HeartbeatLost => Fault::HeartbeatLost,
            supervision::Fault::StaleFeedback => Fault::StaleFeedback,
            supervision::Fault::NotFollowing => Fault::NotFollowing,
            supervision::Fault::ImplausibleFeedback => Fault::ImplausibleFeedback,
        }
    }
}

/// One axis as the loop sees it: where it is on the bus and how its motor
/// turns its wheel; what it reported goes to the supervisor.
#[derive(Debug, Clone, Copy)]
struct Axis {
    node: u8,
    direction: i8,
    /// The newest finite encoder position (motor rev).
    pos: Option<f32>,
}

impl Axis {
    fn new((node, direction): (u8, i8)) -> Self {
        Axis {
            node,
            direction,
            pos: None,
        }
    }

    /// The wheel's turns for the motor's: turns·direction/gear, in f64 as the
    /// host's `Gearing.wheel_turns`.
    fn wheel_turns(&self, motor_rev: f32) -> f64 {
        motor_rev as f64 * self.direction as f64 / config::GEAR_RATIO
    }

    /// The motor's turn/s for a wheel speed (rad/s): ω/2π·gear·direction in
    /// the controller's f32, the host's `Gearing.motor_vel` order.
    fn motor_vel(&self, wheel_rad_s: f32) -> f32 {
        rad_to_rev(wheel_rad_s) * config::GEAR_RATIO as f32 * self.direction as f32
    }
}

/// Counters a run reports.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counters {
    /// Ticks run.
    pub ticks: u64,
    /// Frames received.
    pub rx: u32,
    /// Frames sent.
    pub tx: u32,
    /// Frames that did not decode (counted, ignored).
    pub malformed: u32,
    /// Axis-ticks without a new encoder estimate (both axes summed).
    pub stale: u64,
    /// The node of the axis supervision stopped the run for, if it did.
    pub fault_node: Option<u8>,
}

/// What a tick decided.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Decision {
    /// Keep running: these are the (right, left) Set_Input_Vel frames.
    Run([Frame; 2]),
    /// Stop: both axes to zero and IDLE with these frames, for this reason.
    Stop(Fault, [Frame; 4]),
}

/// The application state between ticks.
pub struct WheelLoop {
    controller: Controller<f32, Source<'static, f32>>,
    odometry: Odometry<f64>,
    driver: ODrive,
    /// Right (the supervisor's axis 0), left (1).
    axes: [Axis; 2],
    supervisor: Supervisor,
    steps: u64,
    /// What the run has counted.
    pub counters: Counters,
}

impl WheelLoop {
    /// The loop of [`config`], starting at pose `q0` (the pose the reference
    /// is tracked from; odometry counts from there).
    pub fn new(q0: Pose<f64>) -> Result<Self, Error> {
        let controller = Controller::with_period(
            config::robot()?,
            config::law()?,
            config::trajectory()?,
            config::period(),
        )?;
        Ok(WheelLoop {
            controller,
            odometry: Odometry::new(config::robot_f64()?, q0)?,
            driver: ODrive::default(),
            axes: [Axis::new(config::RIGHT), Axis::new(config::LEFT)],
            supervisor: Supervisor::new(config::limits()?),
            steps: config::steps(),
            counters: Counters::default(),
        })
    }

    /// The frames that arm both axes (right, then left), 3 each.
    pub fn arm(&self) -> Result<[Frame; 6], CodecError> {
        let [r, l] = self.axes.map(|a| self.driver.arm(a.node));
        let (r, l) = (r?, l?);
        let mut out = [Frame::EMPTY; 6];
        for (o, f) in out.iter_mut().zip(r.frames().iter().chain(l.frames())) {
            *o = *f;
        }
        Ok(out)
    }

    /// Takes in one received frame (feedback, or anything else on the bus):
    /// a heartbeat or an estimate of one of the two axes goes to the
    /// supervisor; a frame that does not decode is counted and ignored.
    pub fn on_frame(&mut self, frame: &Frame) {
        self.counters.rx += 1;
        let fb = match self.driver.feedback::<f32>(frame) {
            Ok(Some(fb)) => fb,
            Ok(None) => return,
            Err(_) => {
                self.counters.malformed += 1;
                return;
            }
        };
        let node = match fb {
            Feedback::Wheel { node, .. } | Feedback::Status { node, .. } => node,
        };
        let Some(i) = self.axes.iter().position(|a| a.node == node) else {
            return;
        };
        match fb {
            // The driver's seam gives rad; supervision and the odometry want
            // the bus's rev as sent, so the estimate is decoded once more.
            Feedback::Wheel { .. } => {
                if let Ok((_, Message::GetEncoderEstimates { pos, vel })) = Message::decode(frame) {
                    self.supervisor.estimate(i, pos, vel);
                    if pos.is_finite() && vel.is_finite() {
                        self.axes[i].pos = Some(pos);
                    }
                }
            }
            Feedback::Status { armed, faults, .. } => self.supervisor.heartbeat(i, armed, faults),
        }
    }

    /// The frames that stop both axes: zero, then IDLE, right then left.
    fn stop(&self, fault: Fault) -> Result<Decision, CodecError> {
        let [r, l] = self.axes.map(|a| self.driver.disarm(a.node));
        let (r, l) = (r?, l?);
        let mut out = [Frame::EMPTY; 4];
        for (o, f) in out.iter_mut().zip(r.frames().iter().chain(l.frames())) {
            *o = *f;
        }
        Ok(Decision::Stop(fault, out))
    }

    /// One period: supervision first (`ddmr_core::supervision`, the host's
    /// checks), then odometry and the controller at t = k·Ts, k the ticks
    /// run so far.
    pub fn tick(&mut self) -> Result<Decision, CodecError> {
        let k = self.counters.ticks;
        self.counters.ticks += 1;
        let trip = self.supervisor.check();
        self.counters.stale = self.supervisor.stale_ticks();
        if let Some(t) = trip {
            self.counters.fault_node = Some(self.axes[t.axis].node);
            return self.stop(t.fault.into());
        }
        if k >= self.steps {
            return self.stop(Fault::Finished);
        }
        let [Axis { pos: Some(pr), .. }, Axis { pos: Some(pl), .. }] = self.axes else {
            return self.stop(Fault::StaleFeedback);
        };
        let [right, left] = self.axes;
        let q = match self
            .odometry
            .update(right.wheel_turns(pr), left.wheel_turns(pl))
        {
            Ok(q) => q,
            Err(_) => return self.stop(Fault::Controller),
        };
        let q32 = Pose::new(q[0] as f32, q[1] as f32, q[2] as f32);
        let cmd = match self.controller.step_at(&q32, k) {
            Ok(c) => c,
            Err(_) => return self.stop(Fault::Controller),
        };
        let mut frames = [Frame::EMPTY; 2];
        let wheels = [cmd.wheel[0], cmd.wheel[1]];
        for (i, (a, w)) in self.axes.iter().zip(wheels).enumerate() {
            let vel = a.motor_vel(w);
            frames[i] = Message::SetInputVel {
                vel,
                torque_ff: 0.0,
            }
            .encode(a.node)?;
            self.supervisor.commanded(i, vel as f64);
        }
        Ok(Decision::Run(frames))
    }

    /// Sends `frames` on `can`, counting them; a refused send is an error.
    /// `can` may use any frame type of `embedded_can`: a peripheral's own
    /// (bxCAN's) or the core's (SLCAN's).
    pub fn send<C>(&mut self, can: &mut C, frames: &[Frame]) -> Result<(), C::Error>
    where
        C: embedded_can::nb::Can,
    {
        for f in frames {
            // Every core frame has a valid id and at most 8 bytes, so it
            // converts to any embedded_can frame.
            if let Some(out) = convert::<_, C::Frame>(f) {
                nb::block!(can.transmit(&out))?;
                self.counters.tx += 1;
            }
        }
        Ok(())
    }
}

/// The same frame in another `embedded_can` frame type (`None` only when the
/// target cannot hold it).
pub fn convert<A: embedded_can::Frame, B: embedded_can::Frame>(f: &A) -> Option<B> {
    if f.is_remote_frame() {
        B::new_remote(f.id(), f.dlc())
    } else {
        B::new(f.id(), f.data())
    }
}
