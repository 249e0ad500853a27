//! ODrive's "CAN Simple" protocol (firmware 0.6 layout): the motor driver of
//! the robot's two wheel axes.
//!
//! Why in the core: a firmware that drives the wheels over CAN needs exactly
//! this codec, with fixed 8-byte buffers and no allocation; the Python
//! controller and the emulator use the same code, so what is tested on the
//! host is what would run on the robot.
//!
//! Layout: classic CAN, 11-bit ids `node_id << 5 | cmd_id` ([`ids`]),
//! little-endian, floats IEEE-754 binary32 in rev and rev/s; every message of
//! ODrive's 0.6 DBC ([`messages`]), packed by [`signals`], read and written by
//! [`codec`]; ODrive's enums in [`enums`]; the wheel loop's frames (velocity
//! command, feedback, arm, disarm) in [`driver`].
//!
//! Units: the core works in rad and rad/s; [`Message::set_input_vel_rad`]
//! and [`wheel_rad`] convert at the bus, through
//! [`kinematics::rad_to_rev`](crate::kinematics::rad_to_rev) and its inverse,
//! and the only rounding is the final one to f32 (nearest-even, Rust's `as`).

pub mod codec;
pub mod driver;
pub mod enums;
pub mod ids;
pub mod messages;
pub mod signals;

pub use driver::ODrive;
pub use ids::{arbitration_id, split_id, MAX_CMD_ID, MAX_NODE_ID};
pub use messages::{CmdId, Message, Spec};

use crate::kinematics::{rad_to_rev, rev_to_rad};
use crate::real::Real;

/// A core scalar rounded to the bus's f32 (nearest-even; exact for f32).
#[inline]
pub fn to_bus_f32<T: Real>(x: T) -> f32 {
    x.widen() as f32
}

/// A wheel angle or speed from the bus (rev or rev/s, f32) in rad or rad/s.
#[inline]
pub fn wheel_rad<T: Real>(rev: f32) -> T {
    rev_to_rad(T::of_f64(rev as f64))
}

impl Message {
    /// Set_Input_Vel for a wheel speed in rad/s: converted to rev/s in `T`
    /// ([`rad_to_rev`]), then rounded once to f32.
    pub fn set_input_vel_rad<T: Real>(wheel_rad_s: T, torque_ff: f32) -> Self {
        Message::SetInputVel {
            vel: to_bus_f32(rad_to_rev(wheel_rad_s)),
            torque_ff,
        }
    }
}
