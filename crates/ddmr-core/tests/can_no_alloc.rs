//! The CAN codec and the ODrive driver never touch the heap: a firmware's
//! receive interrupt can run them.

use ddmr_core::drivers::odrive::signals::{Kind, Value};
use ddmr_core::drivers::odrive::{CmdId, Message, ODrive};
use ddmr_core::drivers::Feedback;
mod common;
use common::counting::{allocations_during, Counting};

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn zero_allocations_encoding_and_decoding_every_message() {
    let (allocations, (decoded, wheel)) = allocations_during(codec_rounds);
    assert_eq!(allocations, 0, "allocations in the codec");
    assert_eq!(decoded, 1000 * (28 + 5));
    assert!(wheel > 0.0);
}

/// 1000 rounds of encoding, decoding and refusing every message, and the
/// arm/disarm sequences: frames round-tripped, and the wheel angles seen.
fn codec_rounds() -> (u32, f64) {
    let mut decoded = 0u32;
    let mut wheel = 0.0f64;
    let driver = ODrive::default();
    for round in 0..1000u32 {
        for c in CmdId::ALL {
            let mut v = [Value::Int(0); 8];
            for (slot, s) in v.iter_mut().zip(c.spec().signals) {
                *slot = match s.kind {
                    // Whole thousandths, as the int16 fields carry them.
                    Kind::F32 | Kind::Milli16 => Value::Float((round as f64 * 0.001) as f32),
                    _ => Value::Int((round & 1) as u64),
                };
            }
            let m = Message::from_values(*c, &v[..c.spec().signals.len()]);
            let node = (round % 64) as u8;
            let f = m.encode(node).unwrap();
            if Message::decode(&f).unwrap() == (node, m) {
                decoded += 1;
            }
            // A refused frame allocates nothing either.
            assert!(Message::decode_raw(f.raw_id(), true, f.payload(), false).is_err());
            if let Ok(Some(Feedback::Wheel { angle, .. })) = driver.feedback::<f64>(&f) {
                wheel += angle;
            }
        }
        let arm = driver.arm(1).unwrap();
        let stop = driver.disarm(1).unwrap();
        decoded += (arm.frames().len() + stop.frames().len()) as u32;
    }
    (decoded, wheel)
}
