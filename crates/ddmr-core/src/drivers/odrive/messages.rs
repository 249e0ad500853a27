//! Every message of ODrive's CAN Simple 0.6 DBC (`odrive-cansimple-0.6.10`),
//! as one table.
//!
//! Why a table: the command ids, the typed [`Message`] enum, the lengths and
//! the bit layout of each signal all come from the single `messages!` list
//! below, so the encoder, the decoder, the Python binding and the DBC file
//! generated from it cannot disagree. The layout (start bit, width, kind) is
//! copied from ODrive's DBC; the tests compare it with that file.

use super::signals::{FromValue, Kind, Signal, Value, MAX_SIGNALS};
use crate::can::CodecError;

/// What the table knows about one message.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spec {
    /// The message's name in ODrive's DBC, without the `AxisN_` prefix.
    pub name: &'static str,
    /// The data length of the message's data frame (the DBC's DLC).
    pub len: u8,
    /// The fewest data bytes a drive accepts (see [`CmdId::SetAxisState`]).
    pub min_len: u8,
    /// Whether a host may ask for it with a remote frame (or an empty one).
    pub requestable: bool,
    /// Its signals, in order of start bit.
    pub signals: &'static [Signal],
}

macro_rules! rust_ty {
    (Bit) => {
        bool
    };
    (U8) => {
        u8
    };
    (U16) => {
        u16
    };
    (U32) => {
        u32
    };
    (U48) => {
        u64
    };
    (F32) => {
        f32
    };
    (Milli16) => {
        f32
    };
}

macro_rules! messages {
    ($(
        $(#[doc = $doc:literal])*
        $variant:ident = $cmd:literal, $name:literal, len $len:literal, min $min:literal,
        request $req:literal {
            $( $field:ident: $kind:ident @ $start:literal = $dbc:literal, $unit:literal; )*
        }
    )*) => {
        /// The command ids of CAN Simple (`cmd_id`, the low 5 bits of an id).
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        #[repr(u8)]
        pub enum CmdId {
            $( $(#[doc = $doc])* $variant = $cmd, )*
        }

        impl CmdId {
            /// Every command, in id order.
            pub const ALL: &'static [CmdId] = &[$(CmdId::$variant),*];

            /// The command with this 5-bit id.
            pub fn from_u8(cmd: u8) -> Result<Self, CodecError> {
                match cmd {
                    $( $cmd => Ok(CmdId::$variant), )*
                    _ => Err(CodecError::UnknownCommand { cmd }),
                }
            }

            /// The message's row of the table.
            pub const fn spec(self) -> &'static Spec {
                match self {
                    $( CmdId::$variant => &Spec {
                        name: $name,
                        len: $len,
                        min_len: $min,
                        requestable: $req,
                        signals: &[$(Signal {
                            field: stringify!($field),
                            dbc: $dbc,
                            start: $start,
                            kind: Kind::$kind,
                            unit: $unit,
                        }),*],
                    }, )*
                }
            }
        }

        /// A decoded message of one axis; the node id travels beside it.
        /// Units are the bus's: rev, rev/s, Nm, A, V, °C, W.
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub enum Message {
            $(
                $(#[doc = $doc])*
                $variant {
                    $(
                        #[doc = concat!("DBC signal `", $dbc, "` ", $unit)]
                        $field: rust_ty!($kind),
                    )*
                },
            )*
            /// A request (a remote frame, or an empty data frame) for a
            /// requestable message.
            Request(CmdId),
        }

        impl Message {
            /// The message's command id.
            pub fn cmd(&self) -> CmdId {
                match self {
                    $( Message::$variant { .. } => CmdId::$variant, )*
                    Message::Request(c) => *c,
                }
            }

            /// The field values in the order of [`Spec::signals`] (none for a
            /// request), and how many there are.
            #[allow(unused_mut, unused_variables)]
            pub fn values(&self) -> ([Value; MAX_SIGNALS], usize) {
                let mut out = [Value::Int(0); MAX_SIGNALS];
                let mut n = 0;
                match *self {
                    $( Message::$variant { $($field),* } => {
                        $(
                            if let Some(slot) = out.get_mut(n) {
                                *slot = Value::from($field);
                            }
                            n += 1;
                        )*
                    } )*
                    Message::Request(_) => {}
                }
                (out, n)
            }

            /// The message `cmd` with these values, in the order of
            /// [`Spec::signals`]; a missing or mismatched value reads as zero.
            #[allow(unused_mut, unused_variables)]
            pub fn from_values(cmd: CmdId, values: &[Value]) -> Message {
                let mut it = values.iter().copied();
                match cmd {
                    $( CmdId::$variant => Message::$variant {
                        $( $field: FromValue::from_value(it.next()), )*
                    }, )*
                }
            }
        }
    };
}

messages! {
    /// 0x00, request/reply: hardware and firmware versions.
    GetVersion = 0x00, "Get_Version", len 8, min 8, request true {
        protocol_version: U8 @ 0 = "Protocol_Version", "";
        hw_version_major: U8 @ 8 = "Hw_Version_Major", "";
        hw_version_minor: U8 @ 16 = "Hw_Version_Minor", "";
        hw_version_variant: U8 @ 24 = "Hw_Version_Variant", "";
        fw_version_major: U8 @ 32 = "Fw_Version_Major", "";
        fw_version_minor: U8 @ 40 = "Fw_Version_Minor", "";
        fw_version_revision: U8 @ 48 = "Fw_Version_Revision", "";
        fw_version_unreleased: U8 @ 56 = "Fw_Version_Unreleased", "";
    }
    /// 0x01, drive → host, cyclic (100 ms): errors, state, procedure result.
    Heartbeat = 0x01, "Heartbeat", len 8, min 8, request true {
        axis_error: U32 @ 0 = "Axis_Error", "";
        axis_state: U8 @ 32 = "Axis_State", "";
        procedure_result: U8 @ 40 = "Procedure_Result", "";
        trajectory_done: Bit @ 48 = "Trajectory_Done_Flag", "";
    }
    /// 0x02, host → drive: disarm now (ESTOP_REQUESTED).
    Estop = 0x02, "Estop", len 0, min 0, request false {}
    /// 0x03, request/reply: active errors and the reason of the last disarm.
    GetError = 0x03, "Get_Error", len 8, min 8, request true {
        active_errors: U32 @ 0 = "Active_Errors", "";
        disarm_reason: U32 @ 32 = "Disarm_Reason", "";
    }
    /// 0x04, host → drive: read or write an endpoint (SDO).
    RxSdo = 0x04, "RxSdo", len 8, min 8, request false {
        opcode: U8 @ 0 = "Opcode", "";
        endpoint_id: U16 @ 8 = "Endpoint_ID", "";
        reserved: U8 @ 24 = "Reserved", "";
        value: U32 @ 32 = "Value", "";
    }
    /// 0x05, drive → host: an endpoint's value, the reply to a read RxSdo.
    TxSdo = 0x05, "TxSdo", len 8, min 8, request false {
        reserved0: U8 @ 0 = "Reserved0", "";
        endpoint_id: U16 @ 8 = "Endpoint_ID", "";
        reserved1: U8 @ 24 = "Reserved1", "";
        value: U32 @ 32 = "Value", "";
    }
    /// 0x06, both ways: node id and serial number (discovery, re-addressing).
    Address = 0x06, "Address", len 8, min 8, request true {
        node_id: U8 @ 0 = "Node_ID", "";
        serial_number: U48 @ 8 = "Serial_Number", "";
    }
    /// 0x07, host → drive: requested axis state. The DBC says 8 bytes but
    /// drives read only the first 4, and ODrive's ROS node sends 4.
    SetAxisState = 0x07, "Set_Axis_State", len 8, min 4, request false {
        state: U32 @ 0 = "Axis_Requested_State", "";
    }
    /// 0x09, drive → host, cyclic (10 ms): position and velocity estimates.
    GetEncoderEstimates = 0x09, "Get_Encoder_Estimates", len 8, min 8, request true {
        pos: F32 @ 0 = "Pos_Estimate", "rev";
        vel: F32 @ 32 = "Vel_Estimate", "rev/s";
    }
    /// 0x0B, host → drive: control and input mode.
    SetControllerMode = 0x0B, "Set_Controller_Mode", len 8, min 8, request false {
        control_mode: U32 @ 0 = "Control_Mode", "";
        input_mode: U32 @ 32 = "Input_Mode", "";
    }
    /// 0x0C, host → drive: position setpoint with feed-forwards in
    /// thousandths (int16, scale 0.001).
    SetInputPos = 0x0C, "Set_Input_Pos", len 8, min 8, request false {
        pos: F32 @ 0 = "Input_Pos", "rev";
        vel_ff: Milli16 @ 32 = "Vel_FF", "rev/s";
        torque_ff: Milli16 @ 48 = "Torque_FF", "Nm";
    }
    /// 0x0D, host → drive: velocity setpoint and torque feed-forward.
    SetInputVel = 0x0D, "Set_Input_Vel", len 8, min 8, request false {
        vel: F32 @ 0 = "Input_Vel", "rev/s";
        torque_ff: F32 @ 32 = "Input_Torque_FF", "Nm";
    }
    /// 0x0E, host → drive: torque setpoint.
    SetInputTorque = 0x0E, "Set_Input_Torque", len 8, min 8, request false {
        torque: F32 @ 0 = "Input_Torque", "Nm";
    }
    /// 0x0F, host → drive: velocity limit and current limit.
    SetLimits = 0x0F, "Set_Limits", len 8, min 8, request false {
        vel_limit: F32 @ 0 = "Velocity_Limit", "rev/s";
        current_limit: F32 @ 32 = "Current_Limit", "A";
    }
    /// 0x11, host → drive: trapezoidal trajectory's velocity limit.
    SetTrajVelLimit = 0x11, "Set_Traj_Vel_Limit", len 8, min 8, request false {
        traj_vel_limit: F32 @ 0 = "Traj_Vel_Limit", "rev/s";
    }
    /// 0x12, host → drive: trapezoidal trajectory's acceleration limits.
    SetTrajAccelLimits = 0x12, "Set_Traj_Accel_Limits", len 8, min 8, request false {
        traj_accel_limit: F32 @ 0 = "Traj_Accel_Limit", "rev/s^2";
        traj_decel_limit: F32 @ 32 = "Traj_Decel_Limit", "rev/s^2";
    }
    /// 0x13, host → drive: load inertia for the trajectory's torque feed-forward.
    SetTrajInertia = 0x13, "Set_Traj_Inertia", len 8, min 8, request false {
        traj_inertia: F32 @ 0 = "Traj_Inertia", "Nm/(rev/s^2)";
    }
    /// 0x14, request/reply: q-axis current setpoint and measurement.
    GetIq = 0x14, "Get_Iq", len 8, min 8, request true {
        iq_setpoint: F32 @ 0 = "Iq_Setpoint", "A";
        iq_measured: F32 @ 32 = "Iq_Measured", "A";
    }
    /// 0x15, request/reply: FET and motor temperatures.
    GetTemperature = 0x15, "Get_Temperature", len 8, min 8, request true {
        fet_temperature: F32 @ 0 = "FET_Temperature", "deg C";
        motor_temperature: F32 @ 32 = "Motor_Temperature", "deg C";
    }
    /// 0x16, host → drive: reboot, save or erase the configuration, or DFU.
    Reboot = 0x16, "Reboot", len 1, min 1, request false {
        action: U8 @ 0 = "Action", "";
    }
    /// 0x17, request/reply: DC bus voltage and current.
    GetBusVoltageCurrent = 0x17, "Get_Bus_Voltage_Current", len 8, min 8, request true {
        voltage: F32 @ 0 = "Bus_Voltage", "V";
        current: F32 @ 32 = "Bus_Current", "A";
    }
    /// 0x18, host → drive: clear errors (older hosts send it empty).
    ClearErrors = 0x18, "Clear_Errors", len 1, min 0, request false {
        identify: U8 @ 0 = "Identify", "";
    }
    /// 0x19, host → drive: set the position estimate.
    SetAbsolutePosition = 0x19, "Set_Absolute_Position", len 8, min 8, request false {
        position: F32 @ 0 = "Position", "rev";
    }
    /// 0x1A, host → drive: position loop gain.
    SetPosGain = 0x1A, "Set_Pos_Gain", len 8, min 8, request false {
        pos_gain: F32 @ 0 = "Pos_Gain", "(rev/s) / rev";
    }
    /// 0x1B, host → drive: velocity loop gains.
    SetVelGains = 0x1B, "Set_Vel_Gains", len 8, min 8, request false {
        vel_gain: F32 @ 0 = "Vel_Gain", "Nm / (rev/s)";
        vel_integrator_gain: F32 @ 32 = "Vel_Integrator_Gain", "Nm / rev";
    }
    /// 0x1C, request/reply: torque target and estimate.
    GetTorques = 0x1C, "Get_Torques", len 8, min 8, request true {
        torque_target: F32 @ 0 = "Torque_Target", "Nm";
        torque_estimate: F32 @ 32 = "Torque_Estimate", "Nm";
    }
    /// 0x1D, request/reply: electrical and mechanical power.
    GetPowers = 0x1D, "Get_Powers", len 8, min 8, request true {
        electrical_power: F32 @ 0 = "Electrical_Power", "W";
        mechanical_power: F32 @ 32 = "Mechanical_Power", "W";
    }
    /// 0x1F, host → drive: enter the DFU bootloader.
    EnterDfuMode = 0x1F, "Enter_DFU_Mode", len 0, min 0, request false {}
}

impl CmdId {
    /// The protocol's name of the message (as in the DBC file).
    pub const fn name(self) -> &'static str {
        self.spec().name
    }

    /// The data length of the message's data frame.
    pub const fn data_len(self) -> u8 {
        self.spec().len
    }

    /// Whether a host may ask for this message with a remote frame.
    pub const fn requestable(self) -> bool {
        self.spec().requestable
    }

    /// The command whose DBC name is `name`.
    pub fn by_name(name: &str) -> Option<CmdId> {
        CmdId::ALL.iter().copied().find(|c| c.name() == name)
    }
}
