//! ODrive "CAN Simple" frames (firmware 0.6 layout): the motor-driver
//! protocol of the robot's two wheel axes.
//!
//! Why in the core: a firmware that drives the wheels over CAN needs exactly
//! this codec, with fixed 8-byte buffers and no allocation; the Python
//! controller and the emulator use the same code, so what is tested on the
//! host is what would run on the robot.
//!
//! Layout: classic CAN, 11-bit ids `node_id << 5 | cmd_id`, little-endian,
//! floats IEEE-754 binary32 in rev and rev/s. A `Get_*` request is a remote
//! (RTR) frame on the message's own id; the axis answers on that id.
//!
//! Decoding never panics: a frame whose id, length or kind does not fit its
//! command is a [`CodecError`]. Lengths must match exactly (Clear_Errors
//! accepts 0 or 1 byte, as older hosts send it empty); a remote frame may
//! carry any DLC up to 8, since senders differ in what they put there.
//!
//! Units: the core works in rad and rad/s; [`Message::set_input_vel_rad`]
//! and [`wheel_rad`] convert at the bus, through
//! [`kinematics::rad_to_rev`](crate::kinematics::rad_to_rev) and its inverse,
//! and the only rounding is the final one to f32 (nearest-even, Rust's `as`).

use crate::kinematics::{rad_to_rev, rev_to_rad};
use crate::real::Real;
use core::fmt;

/// Largest node id: 6 bits.
pub const MAX_NODE_ID: u8 = 0x3F;
/// Largest command id: 5 bits.
pub const MAX_CMD_ID: u8 = 0x1F;
/// Largest 11-bit arbitration id.
pub const MAX_ID: u16 = 0x7FF;

/// The command ids this codec speaks (`cmd_id`, the low 5 bits of the id).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum CmdId {
    /// 0x01, drive → host, cyclic.
    Heartbeat = 0x01,
    /// 0x02, host → drive: disarm now.
    Estop = 0x02,
    /// 0x03, request/reply: active errors and disarm reason.
    GetError = 0x03,
    /// 0x07, host → drive: requested axis state.
    SetAxisState = 0x07,
    /// 0x09, drive → host, cyclic: position (rev) and velocity (rev/s).
    GetEncoderEstimates = 0x09,
    /// 0x0B, host → drive: control and input mode.
    SetControllerMode = 0x0B,
    /// 0x0D, host → drive: velocity setpoint (rev/s) and torque feed-forward (Nm).
    SetInputVel = 0x0D,
    /// 0x0F, host → drive: velocity limit (rev/s) and current limit (A).
    SetLimits = 0x0F,
    /// 0x17, request/reply: DC bus voltage (V) and current (A).
    GetBusVoltageCurrent = 0x17,
    /// 0x18, host → drive: clear errors.
    ClearErrors = 0x18,
}

impl CmdId {
    /// Every command, in id order.
    pub const ALL: [CmdId; 10] = [
        CmdId::Heartbeat,
        CmdId::Estop,
        CmdId::GetError,
        CmdId::SetAxisState,
        CmdId::GetEncoderEstimates,
        CmdId::SetControllerMode,
        CmdId::SetInputVel,
        CmdId::SetLimits,
        CmdId::GetBusVoltageCurrent,
        CmdId::ClearErrors,
    ];

    /// The command with this 5-bit id.
    pub fn from_u8(cmd: u8) -> Result<Self, CodecError> {
        for c in Self::ALL {
            if c as u8 == cmd {
                return Ok(c);
            }
        }
        Err(CodecError::UnknownCommand { cmd })
    }

    /// The protocol's name of the message (as in the DBC file).
    pub const fn name(self) -> &'static str {
        match self {
            CmdId::Heartbeat => "Heartbeat",
            CmdId::Estop => "Estop",
            CmdId::GetError => "Get_Error",
            CmdId::SetAxisState => "Set_Axis_State",
            CmdId::GetEncoderEstimates => "Get_Encoder_Estimates",
            CmdId::SetControllerMode => "Set_Controller_Mode",
            CmdId::SetInputVel => "Set_Input_Vel",
            CmdId::SetLimits => "Set_Limits",
            CmdId::GetBusVoltageCurrent => "Get_Bus_Voltage_Current",
            CmdId::ClearErrors => "Clear_Errors",
        }
    }

    /// The data length of the message's data frame.
    pub const fn data_len(self) -> u8 {
        match self {
            CmdId::Estop => 0,
            CmdId::SetAxisState => 4,
            CmdId::ClearErrors => 1,
            _ => 8,
        }
    }

    /// Whether a host may ask for this message with a remote frame.
    pub const fn requestable(self) -> bool {
        matches!(
            self,
            CmdId::Heartbeat
                | CmdId::GetError
                | CmdId::GetEncoderEstimates
                | CmdId::GetBusVoltageCurrent
        )
    }
}

/// Why a frame could not be built or read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CodecError {
    /// A node id above [`MAX_NODE_ID`].
    NodeOutOfRange {
        /// The node id given.
        node: u8,
    },
    /// An arbitration id above [`MAX_ID`] (not an 11-bit id).
    IdOutOfRange {
        /// The id given.
        id: u32,
    },
    /// A command id this codec does not speak.
    UnknownCommand {
        /// The 5-bit command id.
        cmd: u8,
    },
    /// A data length that does not fit the command, or above 8.
    BadLength {
        /// The command.
        cmd: CmdId,
        /// The length the command needs.
        expected: u8,
        /// The length received.
        got: u8,
    },
    /// A remote (RTR) frame for a command that cannot be requested.
    NotRequestable {
        /// The command.
        cmd: CmdId,
    },
}

impl fmt::Display for CodecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            CodecError::NodeOutOfRange { node } => {
                write!(f, "node_id must be in 0..={MAX_NODE_ID}, got {node}")
            }
            CodecError::IdOutOfRange { id } => {
                write!(f, "arbitration_id must be in 0..={MAX_ID:#x}, got {id:#x}")
            }
            CodecError::UnknownCommand { cmd } => write!(f, "unknown command id {cmd:#04x}"),
            CodecError::BadLength { cmd, expected, got } => write!(
                f,
                "{} frame must carry {expected} data bytes, got {got}",
                cmd.name()
            ),
            CodecError::NotRequestable { cmd } => {
                write!(f, "{} cannot be requested with a remote frame", cmd.name())
            }
        }
    }
}

impl core::error::Error for CodecError {}

/// `node_id << 5 | cmd_id`, checking the node id.
pub fn arbitration_id(node: u8, cmd: CmdId) -> Result<u16, CodecError> {
    if node > MAX_NODE_ID {
        return Err(CodecError::NodeOutOfRange { node });
    }
    Ok(((node as u16) << 5) | cmd as u16)
}

/// `(node_id, cmd_id)` of an 11-bit id; the command id is not checked.
pub fn split_id(id: u32) -> Result<(u8, u8), CodecError> {
    if id > MAX_ID as u32 {
        return Err(CodecError::IdOutOfRange { id });
    }
    Ok(((id >> 5) as u8, (id & MAX_CMD_ID as u32) as u8))
}

/// A classic CAN frame with an 11-bit id: what goes on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Frame {
    /// The 11-bit arbitration id.
    pub id: u16,
    /// The data bytes; those past `len` are zero.
    pub data: [u8; 8],
    /// The data length code, 0..=8.
    pub len: u8,
    /// Whether this is a remote (RTR) frame.
    pub rtr: bool,
}

impl Frame {
    /// The data bytes in use (none for a remote frame).
    pub fn payload(&self) -> &[u8] {
        if self.rtr {
            &[]
        } else {
            &self.data[..(self.len.min(8) as usize)]
        }
    }
}

/// A decoded message of one axis; the node id travels beside it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Message {
    /// 0x01: axis error bits, state, procedure result, trajectory done.
    Heartbeat {
        /// Active axis error bits ([`errors`]).
        axis_error: u32,
        /// Current axis state ([`axis_state`]).
        axis_state: u8,
        /// Result of the last procedure ([`procedure_result`]).
        procedure_result: u8,
        /// Whether the last trajectory has finished (bit 0 of byte 6).
        trajectory_done: bool,
    },
    /// 0x02: emergency stop.
    Estop,
    /// 0x03 reply: active errors and the reason for the last disarm.
    Error {
        /// Active error bits.
        active_errors: u32,
        /// Error bits that caused the last disarm.
        disarm_reason: u32,
    },
    /// 0x07: requested axis state.
    SetAxisState {
        /// The requested state ([`axis_state`]).
        state: u32,
    },
    /// 0x09: encoder estimates.
    EncoderEstimates {
        /// Position (rev).
        pos: f32,
        /// Velocity (rev/s).
        vel: f32,
    },
    /// 0x0B: control and input mode.
    SetControllerMode {
        /// Control mode ([`control_mode`]).
        control_mode: u32,
        /// Input mode ([`input_mode`]).
        input_mode: u32,
    },
    /// 0x0D: velocity setpoint.
    SetInputVel {
        /// Velocity (rev/s).
        vel: f32,
        /// Torque feed-forward (Nm).
        torque_ff: f32,
    },
    /// 0x0F: limits.
    SetLimits {
        /// Velocity limit (rev/s).
        vel_limit: f32,
        /// Current limit (A).
        current_limit: f32,
    },
    /// 0x17 reply: DC bus voltage and current.
    BusVoltageCurrent {
        /// Bus voltage (V).
        voltage: f32,
        /// Bus current (A).
        current: f32,
    },
    /// 0x18: clear errors.
    ClearErrors {
        /// Whether to blink the LED (0 or 1).
        identify: u8,
    },
    /// A remote (RTR) frame asking for a requestable message.
    Request(CmdId),
}

/// Axis states (`Axis_State`).
pub mod axis_state {
    /// Motor off.
    pub const IDLE: u8 = 1;
    /// Velocity/position control running.
    pub const CLOSED_LOOP_CONTROL: u8 = 8;
}

/// Control modes (`Control_Mode`).
pub mod control_mode {
    /// Voltage control.
    pub const VOLTAGE: u32 = 0;
    /// Torque control.
    pub const TORQUE: u32 = 1;
    /// Velocity control.
    pub const VELOCITY: u32 = 2;
    /// Position control.
    pub const POSITION: u32 = 3;
}

/// Input modes (`Input_Mode`).
pub mod input_mode {
    /// Inputs ignored.
    pub const INACTIVE: u32 = 0;
    /// Setpoint = input.
    pub const PASSTHROUGH: u32 = 1;
    /// The velocity setpoint moves toward the input at a bounded rate.
    pub const VEL_RAMP: u32 = 2;
    /// Trapezoidal trajectory (position mode).
    pub const TRAP_TRAJ: u32 = 5;
}

/// Procedure results (`Procedure_Result`).
pub mod procedure_result {
    /// Success.
    pub const SUCCESS: u8 = 0;
    /// Busy.
    pub const BUSY: u8 = 1;
    /// Cancelled.
    pub const CANCELLED: u8 = 2;
    /// Disarmed.
    pub const DISARMED: u8 = 3;
}

/// Axis error bits (`Axis_Error`, `Active_Errors`, `Disarm_Reason`).
pub mod errors {
    /// The axis is still initialising.
    pub const INITIALIZING: u32 = 0x1;
    /// DC bus under voltage.
    pub const DC_BUS_UNDER_VOLTAGE: u32 = 0x200;
    /// Current limit violated.
    pub const CURRENT_LIMIT_VIOLATION: u32 = 0x1000;
    /// Velocity above the tolerated multiple of vel_limit.
    pub const VELOCITY_LIMIT_VIOLATION: u32 = 0x8000;
    /// No command within the watchdog timeout.
    pub const WATCHDOG_TIMER_EXPIRED: u32 = 0x0100_0000;
    /// Estop received.
    pub const ESTOP_REQUESTED: u32 = 0x0200_0000;
    /// Spinout detected.
    pub const SPINOUT_DETECTED: u32 = 0x0400_0000;
}

fn put_u32(d: &mut [u8; 8], at: usize, x: u32) {
    d[at..at + 4].copy_from_slice(&x.to_le_bytes());
}
fn put_f32(d: &mut [u8; 8], at: usize, x: f32) {
    d[at..at + 4].copy_from_slice(&x.to_le_bytes());
}
fn get_u32(d: &[u8; 8], at: usize) -> u32 {
    u32::from_le_bytes([d[at], d[at + 1], d[at + 2], d[at + 3]])
}
fn get_f32(d: &[u8; 8], at: usize) -> f32 {
    f32::from_bits(get_u32(d, at))
}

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
    /// The message's command id.
    pub fn cmd(&self) -> CmdId {
        match self {
            Message::Heartbeat { .. } => CmdId::Heartbeat,
            Message::Estop => CmdId::Estop,
            Message::Error { .. } => CmdId::GetError,
            Message::SetAxisState { .. } => CmdId::SetAxisState,
            Message::EncoderEstimates { .. } => CmdId::GetEncoderEstimates,
            Message::SetControllerMode { .. } => CmdId::SetControllerMode,
            Message::SetInputVel { .. } => CmdId::SetInputVel,
            Message::SetLimits { .. } => CmdId::SetLimits,
            Message::BusVoltageCurrent { .. } => CmdId::GetBusVoltageCurrent,
            Message::ClearErrors { .. } => CmdId::ClearErrors,
            Message::Request(c) => *c,
        }
    }

    /// Set_Input_Vel for a wheel speed in rad/s: converted to rev/s in `T`
    /// ([`rad_to_rev`]), then rounded once to f32.
    pub fn set_input_vel_rad<T: Real>(wheel_rad_s: T, torque_ff: f32) -> Self {
        Message::SetInputVel {
            vel: to_bus_f32(rad_to_rev(wheel_rad_s)),
            torque_ff,
        }
    }

    /// The frame that carries this message for axis `node`.
    pub fn encode(&self, node: u8) -> Result<Frame, CodecError> {
        let cmd = self.cmd();
        let id = arbitration_id(node, cmd)?;
        let mut data = [0u8; 8];
        let mut rtr = false;
        let len = cmd.data_len();
        match *self {
            Message::Heartbeat {
                axis_error,
                axis_state,
                procedure_result,
                trajectory_done,
            } => {
                put_u32(&mut data, 0, axis_error);
                data[4] = axis_state;
                data[5] = procedure_result;
                data[6] = trajectory_done as u8;
            }
            Message::Estop => {}
            Message::Error {
                active_errors,
                disarm_reason,
            } => {
                put_u32(&mut data, 0, active_errors);
                put_u32(&mut data, 4, disarm_reason);
            }
            Message::SetAxisState { state } => put_u32(&mut data, 0, state),
            Message::EncoderEstimates { pos, vel } => {
                put_f32(&mut data, 0, pos);
                put_f32(&mut data, 4, vel);
            }
            Message::SetControllerMode {
                control_mode,
                input_mode,
            } => {
                put_u32(&mut data, 0, control_mode);
                put_u32(&mut data, 4, input_mode);
            }
            Message::SetInputVel { vel, torque_ff } => {
                put_f32(&mut data, 0, vel);
                put_f32(&mut data, 4, torque_ff);
            }
            Message::SetLimits {
                vel_limit,
                current_limit,
            } => {
                put_f32(&mut data, 0, vel_limit);
                put_f32(&mut data, 4, current_limit);
            }
            Message::BusVoltageCurrent { voltage, current } => {
                put_f32(&mut data, 0, voltage);
                put_f32(&mut data, 4, current);
            }
            Message::ClearErrors { identify } => data[0] = identify,
            Message::Request(c) => {
                if !c.requestable() {
                    return Err(CodecError::NotRequestable { cmd: c });
                }
                // A remote frame's DLC is the length of the data frame it
                // asks for (the CAN convention); it carries no data.
                rtr = true;
            }
        }
        Ok(Frame { id, data, len, rtr })
    }

    /// Reads a frame: `(node_id, message)`. Bytes past `len` are ignored.
    pub fn decode(frame: &Frame) -> Result<(u8, Message), CodecError> {
        let (node, cmd) = split_id(frame.id as u32)?;
        let cmd = CmdId::from_u8(cmd)?;
        let len = frame.len;
        if len > 8 {
            return Err(CodecError::BadLength {
                cmd,
                expected: cmd.data_len(),
                got: len,
            });
        }
        if frame.rtr {
            if !cmd.requestable() {
                return Err(CodecError::NotRequestable { cmd });
            }
            return Ok((node, Message::Request(cmd)));
        }
        let ok_len = len == cmd.data_len() || (cmd == CmdId::ClearErrors && len == 0);
        if !ok_len {
            return Err(CodecError::BadLength {
                cmd,
                expected: cmd.data_len(),
                got: len,
            });
        }
        // Only the bytes in use count: a sender may leave junk past `len`.
        let mut d = [0u8; 8];
        d[..len as usize].copy_from_slice(&frame.data[..len as usize]);
        let msg = match cmd {
            CmdId::Heartbeat => Message::Heartbeat {
                axis_error: get_u32(&d, 0),
                axis_state: d[4],
                procedure_result: d[5],
                trajectory_done: d[6] & 1 == 1,
            },
            CmdId::Estop => Message::Estop,
            CmdId::GetError => Message::Error {
                active_errors: get_u32(&d, 0),
                disarm_reason: get_u32(&d, 4),
            },
            CmdId::SetAxisState => Message::SetAxisState {
                state: get_u32(&d, 0),
            },
            CmdId::GetEncoderEstimates => Message::EncoderEstimates {
                pos: get_f32(&d, 0),
                vel: get_f32(&d, 4),
            },
            CmdId::SetControllerMode => Message::SetControllerMode {
                control_mode: get_u32(&d, 0),
                input_mode: get_u32(&d, 4),
            },
            CmdId::SetInputVel => Message::SetInputVel {
                vel: get_f32(&d, 0),
                torque_ff: get_f32(&d, 4),
            },
            CmdId::SetLimits => Message::SetLimits {
                vel_limit: get_f32(&d, 0),
                current_limit: get_f32(&d, 4),
            },
            CmdId::GetBusVoltageCurrent => Message::BusVoltageCurrent {
                voltage: get_f32(&d, 0),
                current: get_f32(&d, 4),
            },
            CmdId::ClearErrors => Message::ClearErrors { identify: d[0] },
        };
        Ok((node, msg))
    }

    /// [`Message::decode`] from an id and a byte slice (a driver's view).
    pub fn decode_parts(id: u32, bytes: &[u8], rtr: bool) -> Result<(u8, Message), CodecError> {
        let (_, cmd) = split_id(id)?;
        let cmd = CmdId::from_u8(cmd)?;
        if bytes.len() > 8 {
            return Err(CodecError::BadLength {
                cmd,
                expected: cmd.data_len(),
                got: bytes.len().min(u8::MAX as usize) as u8,
            });
        }
        let mut data = [0u8; 8];
        data[..bytes.len()].copy_from_slice(bytes);
        Message::decode(&Frame {
            id: id as u16,
            data,
            len: bytes.len() as u8,
            rtr,
        })
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use std::vec;

    use super::*;
    use proptest::prelude::*;

    #[test]
    fn ids_are_node_shifted_by_five() {
        assert_eq!(arbitration_id(0, CmdId::SetInputVel), Ok(0x00D));
        assert_eq!(arbitration_id(1, CmdId::SetInputVel), Ok(0x02D));
        assert_eq!(arbitration_id(63, CmdId::ClearErrors), Ok(0x7F8));
        assert_eq!(
            arbitration_id(64, CmdId::Heartbeat),
            Err(CodecError::NodeOutOfRange { node: 64 })
        );
        assert_eq!(split_id(0x02D), Ok((1, 0x0D)));
        assert_eq!(split_id(0x800), Err(CodecError::IdOutOfRange { id: 0x800 }));
    }

    #[test]
    fn set_input_vel_layout_is_little_endian_f32() {
        let f = Message::SetInputVel {
            vel: 1.0,
            torque_ff: -2.0,
        }
        .encode(1)
        .unwrap();
        assert_eq!(f.id, 0x2D);
        assert_eq!(f.len, 8);
        assert!(!f.rtr);
        assert_eq!(f.data, [0, 0, 0x80, 0x3F, 0, 0, 0, 0xC0]);
    }

    #[test]
    fn heartbeat_layout() {
        let f = Message::Heartbeat {
            axis_error: errors::WATCHDOG_TIMER_EXPIRED,
            axis_state: axis_state::IDLE,
            procedure_result: procedure_result::DISARMED,
            trajectory_done: true,
        }
        .encode(0)
        .unwrap();
        assert_eq!(f.data, [0, 0, 0, 1, 1, 3, 1, 0]);
    }

    #[test]
    fn rad_per_s_goes_to_rev_per_s_rounded_once() {
        let w = 1.234_567_890_123_f64;
        match Message::set_input_vel_rad(w, 0.0) {
            Message::SetInputVel { vel, .. } => {
                assert_eq!(vel, (w / core::f64::consts::TAU) as f32)
            }
            m => panic!("{m:?}"),
        }
        let back: f64 = wheel_rad(0.5);
        assert_eq!(back, core::f64::consts::PI);
    }

    #[test]
    fn malformed_frames_are_errors() {
        let bad_len = Message::decode_parts(0x00D, &[0; 4], false);
        assert_eq!(
            bad_len,
            Err(CodecError::BadLength {
                cmd: CmdId::SetInputVel,
                expected: 8,
                got: 4
            })
        );
        assert_eq!(
            Message::decode_parts(0x00D, &[0; 9], false),
            Err(CodecError::BadLength {
                cmd: CmdId::SetInputVel,
                expected: 8,
                got: 9
            })
        );
        assert_eq!(
            Message::decode_parts(0x004, &[], false),
            Err(CodecError::UnknownCommand { cmd: 4 })
        );
        assert_eq!(
            Message::decode_parts(0x00D, &[], true),
            Err(CodecError::NotRequestable {
                cmd: CmdId::SetInputVel
            })
        );
        let f = Frame {
            id: 0x001,
            data: [0; 8],
            len: 200,
            rtr: false,
        };
        assert!(Message::decode(&f).is_err());
        assert_eq!(
            Message::Request(CmdId::Estop).encode(0),
            Err(CodecError::NotRequestable { cmd: CmdId::Estop })
        );
    }

    #[test]
    fn requests_are_remote_frames() {
        let f = Message::Request(CmdId::GetEncoderEstimates)
            .encode(1)
            .unwrap();
        assert!(f.rtr);
        assert_eq!((f.id, f.len, f.payload()), (0x29, 8, &[][..]));
        // Any DLC is accepted on a remote frame.
        let (n, m) = Message::decode_parts(0x29, &[0; 8], true).unwrap();
        assert_eq!((n, m), (1, Message::Request(CmdId::GetEncoderEstimates)));
    }

    #[test]
    fn clear_errors_accepts_an_empty_frame() {
        assert_eq!(
            Message::decode_parts(0x018, &[], false),
            Ok((0, Message::ClearErrors { identify: 0 }))
        );
    }

    fn any_message() -> impl Strategy<Value = Message> {
        let f = any::<f32>();
        prop_oneof![
            (any::<u32>(), any::<u8>(), any::<u8>(), any::<bool>()).prop_map(|(e, s, p, d)| {
                Message::Heartbeat {
                    axis_error: e,
                    axis_state: s,
                    procedure_result: p,
                    trajectory_done: d,
                }
            }),
            Just(Message::Estop),
            (any::<u32>(), any::<u32>()).prop_map(|(a, d)| Message::Error {
                active_errors: a,
                disarm_reason: d
            }),
            any::<u32>().prop_map(|s| Message::SetAxisState { state: s }),
            (f, f).prop_map(|(pos, vel)| Message::EncoderEstimates { pos, vel }),
            (any::<u32>(), any::<u32>()).prop_map(|(c, i)| Message::SetControllerMode {
                control_mode: c,
                input_mode: i
            }),
            (f, f).prop_map(|(vel, torque_ff)| Message::SetInputVel { vel, torque_ff }),
            (f, f).prop_map(|(vel_limit, current_limit)| Message::SetLimits {
                vel_limit,
                current_limit
            }),
            (f, f).prop_map(|(voltage, current)| Message::BusVoltageCurrent { voltage, current }),
            (0u8..=1).prop_map(|identify| Message::ClearErrors { identify }),
            prop::sample::select(vec![
                CmdId::Heartbeat,
                CmdId::GetError,
                CmdId::GetEncoderEstimates,
                CmdId::GetBusVoltageCurrent
            ])
            .prop_map(Message::Request),
        ]
    }

    /// Bitwise equality (NaN payloads included), through the encoded frame.
    fn same_bits(a: &Message, b: &Message, node: u8) -> bool {
        a.encode(node).unwrap() == b.encode(node).unwrap()
    }

    proptest! {
        #[test]
        fn encode_decode_round_trips(m in any_message(), node in 0u8..=MAX_NODE_ID) {
            let f = m.encode(node).unwrap();
            let (n, back) = Message::decode(&f).unwrap();
            prop_assert_eq!(n, node);
            prop_assert!(same_bits(&m, &back, node));
            // And through the slice form a driver hands over.
            let (n2, back2) = Message::decode_parts(f.id as u32, f.payload(), f.rtr).unwrap();
            prop_assert_eq!(n2, node);
            prop_assert!(same_bits(&m, &back2, node));
        }

        #[test]
        fn decode_never_panics(id in 0u32..0x1000, bytes in prop::collection::vec(any::<u8>(), 0..12), rtr in any::<bool>()) {
            let _ = Message::decode_parts(id, &bytes, rtr);
        }

        #[test]
        fn bytes_past_len_are_ignored(junk in any::<[u8; 8]>()) {
            let f = Frame { id: 0x018, data: junk, len: 0, rtr: false };
            prop_assert_eq!(Message::decode(&f), Ok((0, Message::ClearErrors { identify: 0 })));
        }

        #[test]
        fn wheel_speed_rounds_to_nearest_f32(w in -1.0e3f64..1.0e3) {
            match Message::set_input_vel_rad(w, 0.0) {
                Message::SetInputVel { vel, .. } => {
                    let exact = w / core::f64::consts::TAU;
                    let err = (vel as f64 - exact).abs();
                    // Nearest: no f32 neighbour is closer.
                    for b in [vel.to_bits().wrapping_add(1), vel.to_bits().wrapping_sub(1)] {
                        let n = f32::from_bits(b);
                        if n.is_finite() && n.is_sign_positive() == vel.is_sign_positive() {
                            prop_assert!(err <= (n as f64 - exact).abs());
                        }
                    }
                }
                m => prop_assert!(false, "{:?}", m),
            }
        }
    }
}
