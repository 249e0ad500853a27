//! The CAN codec and the ODrive driver never touch the heap: a firmware's
//! receive interrupt can run them.

use ddmr_core::drivers::odrive::signals::{Kind, Value};
use ddmr_core::drivers::odrive::{CmdId, Message, ODrive};
use ddmr_core::drivers::{Feedback, MotorDriver};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Counts every allocation the process makes (its own test binary).
struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn zero_allocations_encoding_and_decoding_every_message() {
    let before = ALLOCATIONS.load(Ordering::SeqCst);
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
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert_eq!(after - before, 0, "allocations in the codec");
    assert_eq!(decoded, 1000 * (28 + 5));
    assert!(wheel > 0.0);
}
