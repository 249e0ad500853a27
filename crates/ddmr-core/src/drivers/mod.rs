//! Motor drivers behind one seam: what the wheel loop needs from a drive,
//! whatever its vendor.
//!
//! The controller needs three things from a drive: a frame that commands a
//! wheel speed, the wheel's angle and speed (and the drive's health) out of
//! the frames it sends, and the frames that arm and disarm it. [`MotorDriver`]
//! is exactly that; a vendor's module (one folder: ids, messages, enums,
//! codec, driver) implements it, so a second vendor is one new folder.
//!
//! Units: the seam speaks the core's rad and rad/s; each driver converts to
//! its bus units itself.

pub mod odrive;

use crate::can::{CodecError, Frame};
use crate::real::Real;

/// The most frames an arm or disarm sequence holds.
pub const MAX_SEQUENCE: usize = 4;

/// What a drive's frame says about its axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Feedback<T> {
    /// The wheel's angle (rad) and speed (rad/s).
    Wheel {
        /// The axis (node id).
        node: u8,
        /// Wheel angle (rad), absolute since power-on or the last reset.
        angle: T,
        /// Wheel speed (rad/s).
        speed: T,
    },
    /// The drive's health.
    Status {
        /// The axis (node id).
        node: u8,
        /// Whether the axis runs closed-loop control.
        armed: bool,
        /// The vendor's error bits; 0 when healthy.
        faults: u32,
    },
}

/// A short, fixed-capacity list of frames to send in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sequence {
    frames: [Frame; MAX_SEQUENCE],
    len: usize,
}

impl Sequence {
    /// No frames.
    pub fn new() -> Self {
        Sequence {
            frames: [Frame::EMPTY; MAX_SEQUENCE],
            len: 0,
        }
    }

    /// Appends a frame; refuses past [`MAX_SEQUENCE`].
    pub fn push(&mut self, f: Frame) -> Result<(), CodecError> {
        match self.frames.get_mut(self.len) {
            Some(slot) => {
                *slot = f;
                self.len += 1;
                Ok(())
            }
            None => Err(CodecError::TooManyFrames {
                max: MAX_SEQUENCE as u8,
            }),
        }
    }

    /// The frames, in order.
    pub fn frames(&self) -> &[Frame] {
        &self.frames[..self.len]
    }
}

impl Default for Sequence {
    fn default() -> Self {
        Sequence::new()
    }
}

/// What a wheel loop needs from a motor driver.
pub trait MotorDriver {
    /// The frame that sets axis `node`'s wheel speed to `wheel_rad_s` (rad/s).
    fn velocity_command<T: Real>(&self, node: u8, wheel_rad_s: T) -> Result<Frame, CodecError>;

    /// What `frame` says about an axis; `Ok(None)` for a valid frame that
    /// carries no feedback (a command, a request).
    fn feedback<T: Real>(&self, frame: &Frame) -> Result<Option<Feedback<T>>, CodecError>;

    /// The frames that take axis `node` from power-on (or a fault) to
    /// velocity control, in order.
    fn arm(&self, node: u8) -> Result<Sequence, CodecError>;

    /// The frames that stop axis `node` and drop it out of closed loop.
    fn disarm(&self, node: u8) -> Result<Sequence, CodecError>;
}
