//! ODrive's enums and error bits (firmware 0.6), with ODrive's own names and
//! values: those of `odrive.enums` (ODrive's Python package, 0.6.11) and of
//! the VAL_ tables of its CAN Simple DBC.
//!
//! Why plain constants and tables rather than Rust enums: the bus carries
//! raw integers, and a decoder must keep a state or error bit it does not
//! know instead of failing; [`EnumTable`] gives names for printing and for
//! the Python binding.

/// The members of one ODrive enum, for names and for the binding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EnumTable {
    /// ODrive's name of the enum (as in `odrive.enums`).
    pub name: &'static str,
    /// Whether the members are bits that combine (a flag set).
    pub flags: bool,
    /// `(name, value)` of every member.
    pub members: &'static [(&'static str, u32)],
}

impl EnumTable {
    /// The name of `value`, if it is a member.
    pub fn name_of(&self, value: u32) -> Option<&'static str> {
        self.members
            .iter()
            .find(|(_, v)| *v == value)
            .map(|(n, _)| *n)
    }
}

macro_rules! odrive_enum {
    (
        $(#[doc = $doc:literal])*
        $module:ident, $table:ident, $name:literal, $ty:ty, flags $flags:literal {
            $( $member:ident = $value:literal ),* $(,)?
        }
    ) => {
        $(#[doc = $doc])*
        pub mod $module {
            $(
                #[doc = concat!("ODrive's `", stringify!($member), "`.")]
                pub const $member: $ty = $value;
            )*
        }

        #[doc = concat!("The members of `", $name, "`.")]
        pub const $table: EnumTable = EnumTable {
            name: $name,
            flags: $flags,
            members: &[$( (stringify!($member), $value) ),*],
        };
    };
}

odrive_enum! {
    /// Axis states (Heartbeat's `Axis_State`, Set_Axis_State's request).
    /// SENSORLESS_CONTROL is in the DBC's table though gone from 0.6 firmware.
    axis_state, AXIS_STATE, "AxisState", u8, flags false {
        UNDEFINED = 0,
        IDLE = 1,
        STARTUP_SEQUENCE = 2,
        FULL_CALIBRATION_SEQUENCE = 3,
        MOTOR_CALIBRATION = 4,
        SENSORLESS_CONTROL = 5,
        ENCODER_INDEX_SEARCH = 6,
        ENCODER_OFFSET_CALIBRATION = 7,
        CLOSED_LOOP_CONTROL = 8,
        LOCKIN_SPIN = 9,
        ENCODER_DIR_FIND = 10,
        HOMING = 11,
        ENCODER_HALL_POLARITY_CALIBRATION = 12,
        ENCODER_HALL_PHASE_CALIBRATION = 13,
        ANTICOGGING_CALIBRATION = 14,
        HARMONIC_CALIBRATION = 15,
        HARMONIC_CALIBRATION_COMMUTATION = 16,
    }
}

odrive_enum! {
    /// Control modes (Set_Controller_Mode's `Control_Mode`).
    control_mode, CONTROL_MODE, "ControlMode", u32, flags false {
        VOLTAGE_CONTROL = 0,
        TORQUE_CONTROL = 1,
        VELOCITY_CONTROL = 2,
        POSITION_CONTROL = 3,
    }
}

odrive_enum! {
    /// Input modes (Set_Controller_Mode's `Input_Mode`).
    input_mode, INPUT_MODE, "InputMode", u32, flags false {
        INACTIVE = 0,
        PASSTHROUGH = 1,
        VEL_RAMP = 2,
        POS_FILTER = 3,
        MIX_CHANNELS = 4,
        TRAP_TRAJ = 5,
        TORQUE_RAMP = 6,
        MIRROR = 7,
        TUNING = 8,
    }
}

odrive_enum! {
    /// Procedure results (Heartbeat's `Procedure_Result`).
    procedure_result, PROCEDURE_RESULT, "ProcedureResult", u8, flags false {
        SUCCESS = 0,
        BUSY = 1,
        CANCELLED = 2,
        DISARMED = 3,
        NO_RESPONSE = 4,
        POLE_PAIR_CPR_MISMATCH = 5,
        PHASE_RESISTANCE_OUT_OF_RANGE = 6,
        PHASE_INDUCTANCE_OUT_OF_RANGE = 7,
        UNBALANCED_PHASES = 8,
        INVALID_MOTOR_TYPE = 9,
        ILLEGAL_HALL_STATE = 10,
        TIMEOUT = 11,
        HOMING_WITHOUT_ENDSTOP = 12,
        INVALID_STATE = 13,
        NOT_CALIBRATED = 14,
        NOT_CONVERGING = 15,
        REQUESTED_CURRENT_TOO_HIGH = 16,
    }
}

odrive_enum! {
    /// Axis error bits (`ODriveError`: Heartbeat's `Axis_Error`, Get_Error's
    /// `Active_Errors` and `Disarm_Reason`).
    errors, ODRIVE_ERROR, "ODriveError", u32, flags true {
        NONE = 0x0000_0000,
        INITIALIZING = 0x0000_0001,
        SYSTEM_LEVEL = 0x0000_0002,
        TIMING_ERROR = 0x0000_0004,
        MISSING_ESTIMATE = 0x0000_0008,
        BAD_CONFIG = 0x0000_0010,
        DRV_FAULT = 0x0000_0020,
        MISSING_INPUT = 0x0000_0040,
        DC_BUS_OVER_VOLTAGE = 0x0000_0100,
        DC_BUS_UNDER_VOLTAGE = 0x0000_0200,
        DC_BUS_OVER_CURRENT = 0x0000_0400,
        DC_BUS_OVER_REGEN_CURRENT = 0x0000_0800,
        CURRENT_LIMIT_VIOLATION = 0x0000_1000,
        MOTOR_OVER_TEMP = 0x0000_2000,
        INVERTER_OVER_TEMP = 0x0000_4000,
        VELOCITY_LIMIT_VIOLATION = 0x0000_8000,
        POSITION_LIMIT_VIOLATION = 0x0001_0000,
        REQUESTED_CURRENT_TOO_HIGH = 0x0002_0000,
        WATCHDOG_TIMER_EXPIRED = 0x0100_0000,
        ESTOP_REQUESTED = 0x0200_0000,
        SPINOUT_DETECTED = 0x0400_0000,
        BRAKE_RESISTOR_DISARMED = 0x0800_0000,
        THERMISTOR_DISCONNECTED = 0x1000_0000,
        CALIBRATION_ERROR = 0x4000_0000,
    }
}

odrive_enum! {
    /// Reboot's `Action`.
    reboot_action, REBOOT_ACTION, "RebootAction", u8, flags false {
        REBOOT = 0,
        SAVE_CONFIGURATION = 1,
        ERASE_CONFIGURATION = 2,
        ENTER_DFU_MODE = 3,
    }
}

odrive_enum! {
    /// RxSdo's `Opcode`.
    sdo_opcode, SDO_OPCODE, "SdoOpcode", u8, flags false {
        READ = 0,
        WRITE = 1,
    }
}

/// Every table, for the binding.
pub const ALL: &[EnumTable] = &[
    AXIS_STATE,
    CONTROL_MODE,
    INPUT_MODE,
    PROCEDURE_RESULT,
    ODRIVE_ERROR,
    REBOOT_ACTION,
    SDO_OPCODE,
];
