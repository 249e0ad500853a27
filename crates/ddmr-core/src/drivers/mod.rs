//! Motor drivers' codecs: each vendor's frames, without allocation.
//!
//! A vendor's module (one folder: ids, messages, enums, codec, driver) packs
//! and reads its frames; the host (through the binding) and the firmware
//! call it. The wheel loop's seam, what it needs from any drive, is one
//! contract, the host's `ddmr.can.drivers.MotorDriver`; the firmware is
//! built for one vendor and calls that vendor's methods directly, so the
//! core holds no second trait that only its own tests would implement.
//! [`Feedback`] and [`Sequence`] are the vendor-neutral shapes those
//! methods return.
//!
//! Units: the core's rad and rad/s; each vendor converts to its bus units.

pub mod odrive;

use crate::can::{CodecError, Frame};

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
