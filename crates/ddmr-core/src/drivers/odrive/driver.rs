//! ODrive's wheel loop frames: velocity control over CAN Simple.
//!
//! Inherent methods, not a trait: the one motor-driver contract is the
//! host's (`ddmr.can.drivers.MotorDriver` in Python), and the firmware,
//! built for ODrive, calls these directly (CONTRIBUTING.md says why).

use super::enums::{axis_state, control_mode, input_mode};
use super::messages::Message;
use super::wheel_rad;
use crate::can::{CodecError, Frame};
use crate::drivers::{Feedback, Sequence};
use crate::real::Real;

/// ODrive axes run in velocity control with this input mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ODrive {
    /// [`input_mode::PASSTHROUGH`] (the setpoint is the command) or
    /// [`input_mode::VEL_RAMP`] (the drive ramps toward it).
    pub input_mode: u32,
}

impl Default for ODrive {
    fn default() -> Self {
        ODrive {
            input_mode: input_mode::PASSTHROUGH,
        }
    }
}

impl ODrive {
    /// The frame that sets axis `node`'s wheel speed to `wheel_rad_s` (rad/s).
    pub fn velocity_command<T: Real>(&self, node: u8, wheel_rad_s: T) -> Result<Frame, CodecError> {
        Message::set_input_vel_rad(wheel_rad_s, 0.0).encode(node)
    }

    /// What `frame` says about an axis; `Ok(None)` for a valid frame that
    /// carries no feedback (a command, a request).
    pub fn feedback<T: Real>(&self, frame: &Frame) -> Result<Option<Feedback<T>>, CodecError> {
        let (node, m) = Message::decode(frame)?;
        Ok(match m {
            Message::GetEncoderEstimates { pos, vel } => Some(Feedback::Wheel {
                node,
                angle: wheel_rad(pos),
                speed: wheel_rad(vel),
            }),
            Message::Heartbeat {
                axis_error,
                axis_state,
                ..
            } => Some(Feedback::Status {
                node,
                armed: axis_state == axis_state::CLOSED_LOOP_CONTROL,
                faults: axis_error,
            }),
            _ => None,
        })
    }

    /// Clear_Errors, Set_Controller_Mode (velocity, [`ODrive::input_mode`]),
    /// then Set_Axis_State CLOSED_LOOP_CONTROL: a drive refuses to arm with
    /// errors latched, and must be in velocity control before it runs.
    pub fn arm(&self, node: u8) -> Result<Sequence, CodecError> {
        let mut s = Sequence::new();
        s.push(Message::ClearErrors { identify: 0 }.encode(node)?)?;
        s.push(
            Message::SetControllerMode {
                control_mode: control_mode::VELOCITY_CONTROL,
                input_mode: self.input_mode,
            }
            .encode(node)?,
        )?;
        s.push(
            Message::SetAxisState {
                state: axis_state::CLOSED_LOOP_CONTROL as u32,
            }
            .encode(node)?,
        )?;
        Ok(s)
    }

    /// A zero velocity, then IDLE: the wheel stops under control before the
    /// power stage lets go of it.
    pub fn disarm(&self, node: u8) -> Result<Sequence, CodecError> {
        let mut s = Sequence::new();
        s.push(
            Message::SetInputVel {
                vel: 0.0,
                torque_ff: 0.0,
            }
            .encode(node)?,
        )?;
        s.push(
            Message::SetAxisState {
                state: axis_state::IDLE as u32,
            }
            .encode(node)?,
        )?;
        Ok(s)
    }
}
