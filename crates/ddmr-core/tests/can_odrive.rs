//! The ODrive CAN Simple codec against the protocol's own definitions: the
//! byte layouts of ODrive's DBC (odrive-cansimple-0.6.10) written out by
//! hand, the firmware's acceptance rules, and properties over every frame.
//! (The Python suite checks every message against cantools' packing too.)

use ddmr_core::can::{CodecError, ExtendedId, Frame, StandardId};
use ddmr_core::drivers::odrive::enums::{axis_state, control_mode, errors, input_mode};
use ddmr_core::drivers::odrive::signals::{Kind, Value};
use ddmr_core::drivers::odrive::{
    arbitration_id, split_id, wheel_rad, CmdId, Message, ODrive, MAX_NODE_ID,
};
use ddmr_core::drivers::Feedback;
use proptest::prelude::*;

fn std_id(raw: u16) -> StandardId {
    StandardId::new(raw).unwrap()
}

#[test]
fn ids_are_node_shifted_by_five() {
    assert_eq!(arbitration_id(0, CmdId::SetInputVel), Ok(std_id(0x00D)));
    assert_eq!(arbitration_id(1, CmdId::SetInputVel), Ok(std_id(0x02D)));
    assert_eq!(arbitration_id(63, CmdId::EnterDfuMode), Ok(std_id(0x7FF)));
    assert_eq!(
        arbitration_id(64, CmdId::Heartbeat),
        Err(CodecError::NodeOutOfRange { node: 64, max: 63 })
    );
    assert_eq!(split_id(std_id(0x02D)), (1, 0x0D));
}

/// The 28 messages of ODrive's 0.6.10 DBC: id, name, DLC (copied from it).
const DBC: [(u8, &str, u8); 28] = [
    (0x00, "Get_Version", 8),
    (0x01, "Heartbeat", 8),
    (0x02, "Estop", 0),
    (0x03, "Get_Error", 8),
    (0x04, "RxSdo", 8),
    (0x05, "TxSdo", 8),
    (0x06, "Address", 8),
    (0x07, "Set_Axis_State", 8),
    (0x09, "Get_Encoder_Estimates", 8),
    (0x0B, "Set_Controller_Mode", 8),
    (0x0C, "Set_Input_Pos", 8),
    (0x0D, "Set_Input_Vel", 8),
    (0x0E, "Set_Input_Torque", 8),
    (0x0F, "Set_Limits", 8),
    (0x11, "Set_Traj_Vel_Limit", 8),
    (0x12, "Set_Traj_Accel_Limits", 8),
    (0x13, "Set_Traj_Inertia", 8),
    (0x14, "Get_Iq", 8),
    (0x15, "Get_Temperature", 8),
    (0x16, "Reboot", 1),
    (0x17, "Get_Bus_Voltage_Current", 8),
    (0x18, "Clear_Errors", 1),
    (0x19, "Set_Absolute_Position", 8),
    (0x1A, "Set_Pos_Gain", 8),
    (0x1B, "Set_Vel_Gains", 8),
    (0x1C, "Get_Torques", 8),
    (0x1D, "Get_Powers", 8),
    (0x1F, "Enter_DFU_Mode", 0),
];

#[test]
fn the_table_has_every_message_of_the_dbc_and_signals_fit() {
    let got: Vec<(u8, &str, u8)> = CmdId::ALL
        .iter()
        .map(|c| (*c as u8, c.name(), c.data_len()))
        .collect();
    assert_eq!(got, DBC);
    for c in CmdId::ALL {
        let spec = c.spec();
        let mut used = 0u64;
        for s in spec.signals {
            let mask = ((1u128 << s.kind.bits()) - 1) as u64;
            assert!(
                s.start as u32 + s.kind.bits() as u32 <= spec.len as u32 * 8,
                "{s:?}"
            );
            assert_eq!(used & (mask << s.start), 0, "{} overlaps", s.field);
            used |= mask << s.start;
        }
        assert_eq!(CmdId::from_u8(*c as u8), Ok(*c));
        assert_eq!(CmdId::by_name(c.name()), Some(*c));
    }
    for missing in [0x08, 0x0A, 0x10, 0x1E] {
        assert_eq!(
            CmdId::from_u8(missing),
            Err(CodecError::UnknownCommand { cmd: missing })
        );
    }
}

#[test]
fn set_input_vel_layout_is_little_endian_f32() {
    let f = Message::SetInputVel {
        vel: 1.0,
        torque_ff: -2.0,
    }
    .encode(1)
    .unwrap();
    assert_eq!((f.raw_id(), f.dlc(), f.is_remote()), (0x2D, 8, false));
    assert_eq!(f.payload(), [0, 0, 0x80, 0x3F, 0, 0, 0, 0xC0]);
}

#[test]
fn heartbeat_layout() {
    let f = Message::Heartbeat {
        axis_error: errors::WATCHDOG_TIMER_EXPIRED,
        axis_state: axis_state::IDLE,
        procedure_result: 3,
        trajectory_done: true,
    }
    .encode(0)
    .unwrap();
    assert_eq!(f.payload(), [0, 0, 0, 1, 1, 3, 1, 0]);
}

#[test]
fn set_input_pos_carries_feed_forwards_in_thousandths() {
    // Input_Pos f32 at 0; Vel_FF, Torque_FF int16 × 0.001 at bytes 4 and 6.
    let f = Message::SetInputPos {
        pos: 2.0,
        vel_ff: 1.5,
        torque_ff: -0.25,
    }
    .encode(0)
    .unwrap();
    let mut want = [0u8; 8];
    want[..4].copy_from_slice(&2.0f32.to_le_bytes());
    want[4..6].copy_from_slice(&1500i16.to_le_bytes());
    want[6..].copy_from_slice(&(-250i16).to_le_bytes());
    assert_eq!(f.payload(), want);
    let (_, back) = Message::decode(&f).unwrap();
    assert_eq!(
        back,
        Message::SetInputPos {
            pos: 2.0,
            vel_ff: 1.5,
            torque_ff: -0.25
        }
    );
    // The int16 range, ends included.
    for (v, ok) in [
        (32.767f32, true),
        (-32.768, true),
        (32.768, false),
        (-40.0, false),
    ] {
        let r = Message::SetInputPos {
            pos: 0.0,
            vel_ff: v,
            torque_ff: 0.0,
        }
        .encode(0);
        assert_eq!(r.is_ok(), ok, "{v}: {r:?}");
        if !ok {
            assert_eq!(
                r.unwrap_err().to_string(),
                "vel_ff must be in -32.768..=32.767"
            );
        }
    }
}

#[test]
fn address_carries_a_48_bit_serial() {
    let f = Message::Address {
        node_id: 5,
        serial_number: 0x3938_3736_3534,
    }
    .encode(5)
    .unwrap();
    assert_eq!(f.payload(), [5, 0x34, 0x35, 0x36, 0x37, 0x38, 0x39, 0]);
    let too_big = Message::Address {
        node_id: 5,
        serial_number: 1 << 48,
    }
    .encode(5);
    assert!(matches!(
        too_big,
        Err(CodecError::OutOfRange {
            field: "serial_number",
            ..
        })
    ));
}

/// Every float field of every message, one at a time, set to NaN or ±inf.
#[test]
fn no_float_field_takes_nan_or_infinity() {
    let mut checked = 0;
    for c in CmdId::ALL {
        let signals = c.spec().signals;
        for (i, s) in signals.iter().enumerate() {
            if !matches!(s.kind, Kind::F32 | Kind::Milli16) {
                continue;
            }
            for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
                let mut v: Vec<Value> = signals
                    .iter()
                    .map(|s| match s.kind {
                        Kind::F32 | Kind::Milli16 => Value::Float(0.0),
                        _ => Value::Int(0),
                    })
                    .collect();
                v[i] = Value::Float(bad);
                let m = Message::from_values(*c, &v);
                assert_eq!(m.encode(0), Err(CodecError::NotFinite { field: s.field }));
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 28);
    let e = Message::SetInputVel {
        vel: f32::NAN,
        torque_ff: 0.0,
    }
    .encode(0)
    .unwrap_err();
    assert_eq!(e.to_string(), "vel must be finite (not NaN or infinite)");
}

#[test]
fn set_axis_state_takes_four_to_eight_bytes() {
    for n in 4..=8 {
        let mut bytes = [0xEEu8; 8];
        bytes[..4].copy_from_slice(&8u32.to_le_bytes());
        let got = Message::decode_raw(0x27, false, &bytes[..n], false);
        assert_eq!(
            got,
            Ok((1, Message::SetAxisState { state: 8 })),
            "{n} bytes"
        );
    }
    assert_eq!(
        Message::decode_raw(0x27, false, &[8, 0, 0], false),
        Err(CodecError::BadLength {
            message: "Set_Axis_State",
            min: 4,
            max: 8,
            got: 3
        })
    );
    // What ddmr sends is the DBC's 8 bytes.
    let f = Message::SetAxisState { state: 8 }.encode(1).unwrap();
    assert_eq!(f.payload(), [8, 0, 0, 0, 0, 0, 0, 0]);
}

#[test]
fn requests_are_remote_or_empty_frames() {
    for c in CmdId::ALL.iter().filter(|c| c.requestable()) {
        let f = Message::Request(*c).encode(1).unwrap();
        assert!(f.is_remote() && f.payload().is_empty());
        assert_eq!(f.dlc(), c.data_len());
        let id = f.raw_id();
        for (bytes, rtr) in [(&[][..], true), (&[0u8; 8][..], true), (&[][..], false)] {
            let got = Message::decode_raw(id, false, bytes, rtr);
            assert_eq!(got, Ok((1, Message::Request(*c))), "{c:?} {rtr}");
        }
    }
    assert_eq!(
        Message::decode_raw(0x00D, false, &[], true),
        Err(CodecError::NotRequestable {
            message: "Set_Input_Vel"
        })
    );
    assert_eq!(
        Message::Request(CmdId::Estop).encode(0),
        Err(CodecError::NotRequestable { message: "Estop" })
    );
    // An empty frame on a command that is not a Get_* is a bad length...
    assert!(matches!(
        Message::decode_raw(0x00D, false, &[], false),
        Err(CodecError::BadLength { got: 0, .. })
    ));
    // ...but an Estop, Enter_DFU_Mode, or older hosts' Clear_Errors.
    assert_eq!(
        Message::decode_raw(0x002, false, &[], false),
        Ok((0, Message::Estop {}))
    );
    assert_eq!(
        Message::decode_raw(0x018, false, &[], false),
        Ok((0, Message::ClearErrors { identify: 0 }))
    );
}

#[test]
fn malformed_frames_are_errors() {
    assert_eq!(
        Message::decode_raw(0x00D, false, &[0; 4], false),
        Err(CodecError::BadLength {
            message: "Set_Input_Vel",
            min: 8,
            max: 8,
            got: 4
        })
    );
    assert_eq!(
        Message::decode_raw(0x00D, false, &[0; 9], false),
        Err(CodecError::DlcOutOfRange { dlc: 9 })
    );
    assert_eq!(
        Message::decode_raw(0x008, false, &[], false),
        Err(CodecError::UnknownCommand { cmd: 8 })
    );
    assert_eq!(
        Message::decode_raw(0x00D, true, &[0; 8], false),
        Err(CodecError::WrongIdKind {
            id: 0x00D,
            extended: true
        })
    );
    let e = Frame::data_frame(ExtendedId::new(0x2D).unwrap(), &[0; 8]).unwrap();
    assert!(Message::decode(&e).is_err());
    assert_eq!(
        Message::decode_raw(0x800, false, &[], false),
        Err(CodecError::IdOutOfRange {
            id: 0x800,
            extended: false
        })
    );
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
fn the_odrive_driver_arms_commands_and_reads_feedback() {
    let d = ODrive {
        input_mode: input_mode::VEL_RAMP,
    };
    let arm = d.arm(1).unwrap();
    let seq: Vec<_> = arm
        .frames()
        .iter()
        .map(|f| Message::decode(f).unwrap())
        .collect();
    assert_eq!(
        seq,
        [
            (1, Message::ClearErrors { identify: 0 }),
            (
                1,
                Message::SetControllerMode {
                    control_mode: control_mode::VELOCITY_CONTROL,
                    input_mode: input_mode::VEL_RAMP
                }
            ),
            (1, Message::SetAxisState { state: 8 }),
        ]
    );
    let disarm = d.disarm(1).unwrap();
    assert_eq!(
        Message::decode(&disarm.frames()[1]).unwrap(),
        (1, Message::SetAxisState { state: 1 })
    );
    assert!(d.arm(64).is_err());
    // π rad/s is half a turn per second on the bus.
    let f = d.velocity_command(0, core::f64::consts::PI).unwrap();
    assert_eq!(f.payload()[..4], 0.5f32.to_le_bytes());
    let enc = Message::GetEncoderEstimates {
        pos: 1.0,
        vel: -0.5,
    }
    .encode(1)
    .unwrap();
    assert_eq!(
        d.feedback::<f64>(&enc),
        Ok(Some(Feedback::Wheel {
            node: 1,
            angle: core::f64::consts::TAU,
            speed: -core::f64::consts::PI
        }))
    );
    let hb = Message::Heartbeat {
        axis_error: errors::ESTOP_REQUESTED,
        axis_state: axis_state::IDLE,
        procedure_result: 0,
        trajectory_done: false,
    }
    .encode(0)
    .unwrap();
    assert_eq!(
        d.feedback::<f32>(&hb),
        Ok(Some(Feedback::Status {
            node: 0,
            armed: false,
            faults: errors::ESTOP_REQUESTED
        }))
    );
    assert_eq!(d.feedback::<f32>(&f), Ok(None));
}

/// A value of the signal's kind that the wire can carry.
fn any_value(kind: Kind) -> BoxedStrategy<Value> {
    match kind {
        Kind::F32 => any::<f32>()
            .prop_filter("finite", |x| x.is_finite())
            .prop_map(Value::Float)
            .boxed(),
        Kind::Milli16 => any::<i16>()
            .prop_map(|c| Value::Float((c as f64 * 0.001) as f32))
            .boxed(),
        k => (0..=k.max_int()).prop_map(Value::Int).boxed(),
    }
}

fn any_message() -> impl Strategy<Value = Message> {
    let request = prop::sample::select(
        CmdId::ALL
            .iter()
            .copied()
            .filter(|c| c.requestable())
            .collect::<Vec<_>>(),
    )
    .prop_map(Message::Request);
    let data = prop::sample::select(CmdId::ALL.to_vec()).prop_flat_map(|c| {
        let values: Vec<_> = c.spec().signals.iter().map(|s| any_value(s.kind)).collect();
        values.prop_map(move |v| Message::from_values(c, &v))
    });
    prop_oneof![1 => request, 6 => data]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn decode_of_encode_round_trips(m in any_message(), node in 0u8..=MAX_NODE_ID) {
        let f = m.encode(node).unwrap();
        let (n, back) = Message::decode(&f).unwrap();
        prop_assert_eq!(n, node);
        prop_assert_eq!(back, m);
        // Bitwise, through the frame (−0.0 and 0.0 differ on the wire).
        prop_assert_eq!(back.encode(node).unwrap(), f);
        // And through the raw form a socket hands over.
        let raw = Message::decode_raw(f.raw_id(), false, f.payload(), f.is_remote()).unwrap();
        prop_assert_eq!(raw, (node, m));
    }

    #[test]
    fn decoding_any_frame_never_panics(
        id in 0u32..0x2000_0000,
        extended in any::<bool>(),
        bytes in prop::collection::vec(any::<u8>(), 0..=8),
        rtr in any::<bool>(),
    ) {
        let id = if extended { id } else { id & 0x7FF };
        match Message::decode_raw(id, extended, &bytes, rtr) {
            Ok((node, m)) => {
                prop_assert!(!extended);
                prop_assert_eq!(node as u32, id >> 5);
                prop_assert_eq!(m.cmd() as u32, id & 0x1F);
                // What decodes re-encodes to a frame that decodes the same
                // (unless it holds a NaN or an infinity, which ddmr never sends).
                if let Message::Request(_) = m {
                    prop_assert!(rtr || bytes.is_empty());
                }
                if let Ok(f) = m.encode(node) {
                    prop_assert_eq!(Message::decode(&f), Ok((node, m)));
                }
            }
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }

    #[test]
    fn oversized_payloads_are_refused(id in 0u32..0x800, bytes in prop::collection::vec(any::<u8>(), 9..64)) {
        prop_assert_eq!(
            Message::decode_raw(id, false, &bytes, false),
            Err(CodecError::DlcOutOfRange { dlc: bytes.len() as u16 })
        );
    }

    #[test]
    fn wheel_speed_rounds_to_nearest_f32(w in -1.0e3f64..1.0e3) {
        match Message::set_input_vel_rad(w, 0.0) {
            Message::SetInputVel { vel, .. } => {
                let exact = w / core::f64::consts::TAU;
                let err = (vel as f64 - exact).abs();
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
