//! The wheel loop: feedback in, odometry, controller, commands out, supervised.

use crate::config;
use ddmr_core::can::{CodecError, ExtendedId, Frame, Id};
use ddmr_core::drivers::odrive::{Message, ODrive};
use ddmr_core::drivers::Feedback;
use ddmr_core::kinematics::rad_to_rev;
use ddmr_core::reference::Source;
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
    /// The controller (or the odometry) refused the feedback.
    Controller = 10,
}

/// One axis as the loop sees it.
#[derive(Debug, Clone, Copy)]
struct Axis {
    node: u8,
    direction: i8,
    /// The newest encoder position (motor rev) not yet used by a tick.
    fresh: Option<f32>,
    /// The last position used (motor rev).
    pos: Option<f32>,
    ticks_without_estimate: u32,
    ticks_without_heartbeat: u32,
    /// A heartbeat's verdict since the last tick: Some(true) healthy.
    healthy: Option<bool>,
}

impl Axis {
    fn new((node, direction): (u8, i8)) -> Self {
        Axis {
            node,
            direction,
            fresh: None,
            pos: None,
            ticks_without_estimate: 0,
            ticks_without_heartbeat: 0,
            healthy: None,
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
    right: Axis,
    left: Axis,
    steps: u64,
    heartbeat_ticks: u32,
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
            right: Axis::new(config::RIGHT),
            left: Axis::new(config::LEFT),
            steps: config::steps(),
            heartbeat_ticks: config::heartbeat_ticks(),
            counters: Counters::default(),
        })
    }

    /// The frames that arm both axes (right, then left), 3 each.
    pub fn arm(&self) -> Result<[Frame; 6], CodecError> {
        let (r, l) = (
            self.driver.arm(self.right.node)?,
            self.driver.arm(self.left.node)?,
        );
        let mut out = [Frame::EMPTY; 6];
        for (o, f) in out.iter_mut().zip(r.frames().iter().chain(l.frames())) {
            *o = *f;
        }
        Ok(out)
    }

    /// Takes in one received frame (feedback, or anything else on the bus).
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
        let axis = if node == self.right.node {
            &mut self.right
        } else if node == self.left.node {
            &mut self.left
        } else {
            return;
        };
        match fb {
            // The driver's seam gives rad; the odometry wants the bus's rev
            // as sent, so the estimate is decoded once more, by the codec.
            Feedback::Wheel { .. } => {
                if let Ok((_, Message::GetEncoderEstimates { pos, .. })) = Message::decode(frame) {
                    axis.fresh = Some(pos);
                }
            }
            Feedback::Status { armed, faults, .. } => {
                let ok = armed && faults == 0;
                axis.healthy = Some(axis.healthy.unwrap_or(true) && ok);
            }
        }
    }

    /// The frames that stop both axes: zero, then IDLE, right then left.
    fn stop(&self, fault: Fault) -> Result<Decision, CodecError> {
        let (r, l) = (
            self.driver.disarm(self.right.node)?,
            self.driver.disarm(self.left.node)?,
        );
        let mut out = [Frame::EMPTY; 4];
        for (o, f) in out.iter_mut().zip(r.frames().iter().chain(l.frames())) {
            *o = *f;
        }
        Ok(Decision::Stop(fault, out))
    }

    /// The host `Supervisor`'s checks on what arrived since the last tick:
    /// a heartbeat with an error or out of closed loop, a heartbeat silent
    /// for the timeout, an encoder stream silent for the stale limit.
    fn supervise(&mut self) -> Option<Fault> {
        let hb_limit = self.heartbeat_ticks;
        for axis in [&mut self.right, &mut self.left] {
            match axis.healthy.take() {
                Some(true) => axis.ticks_without_heartbeat = 0,
                Some(false) => return Some(Fault::DriveError),
                None => axis.ticks_without_heartbeat += 1,
            }
            if axis.ticks_without_heartbeat >= hb_limit {
                return Some(Fault::HeartbeatLost);
            }
            match axis.fresh.take() {
                Some(p) => {
                    axis.pos = Some(p);
                    axis.ticks_without_estimate = 0;
                }
                None => axis.ticks_without_estimate += 1,
            }
            if axis.ticks_without_estimate >= config::STALE_TICKS {
                return Some(Fault::StaleFeedback);
            }
        }
        None
    }

    /// One period: supervision first (as the host's `Supervisor`), then
    /// odometry and the controller at t = k·Ts, k the ticks run so far.
    pub fn tick(&mut self) -> Result<Decision, CodecError> {
        let k = self.counters.ticks;
        self.counters.ticks += 1;
        if let Some(fault) = self.supervise() {
            return self.stop(fault);
        }
        if k >= self.steps {
            return self.stop(Fault::Finished);
        }
        let (Some(pr), Some(pl)) = (self.right.pos, self.left.pos) else {
            return self.stop(Fault::StaleFeedback);
        };
        let q = match self
            .odometry
            .update(self.right.wheel_turns(pr), self.left.wheel_turns(pl))
        {
            Ok(q) => q,
            Err(_) => return self.stop(Fault::Controller),
        };
        let q32 = Pose::new(q[0] as f32, q[1] as f32, q[2] as f32);
        let cmd = match self.controller.step_at(&q32, k) {
            Ok(c) => c,
            Err(_) => return self.stop(Fault::Controller),
        };
        let frame = |a: &Axis, w: f32| {
            Message::SetInputVel {
                vel: a.motor_vel(w),
                torque_ff: 0.0,
            }
            .encode(a.node)
        };
        Ok(Decision::Run([
            frame(&self.right, cmd.wheel[0])?,
            frame(&self.left, cmd.wheel[1])?,
        ]))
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
