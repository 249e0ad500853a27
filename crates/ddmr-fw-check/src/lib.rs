//! What a Cortex-M4F firmware links: the controller behind a C ABI, built
//! for `thumbv7em-none-eabihf`, a target with no `std` and no allocator.
//! If `ddmr-core` (or a dependency) reached for either, this would not link.
//!
//! Built by `scripts/test`:
//! `cargo build -p ddmr-fw-check --target thumbv7em-none-eabihf --profile fw`.
#![no_std]

use ddmr_core::{Controller, Gains, Law, Pose, Robot, Trajectory};

/// The firmware's 100 Hz step in f32: the TurtleBot3 Burger tracking the
/// slow figure-eight with scheduled gains. Writes (θ̇_R, θ̇_L) in rad/s and
/// returns 0, or returns 1 (and leaves `out` alone) on a refused step.
///
/// # Safety
/// `out` must point to two writable `f32`.
#[no_mangle]
pub unsafe extern "C" fn ddmr_fw_step(x: f32, y: f32, theta: f32, k: u32, out: *mut f32) -> i32 {
    let Ok(traj) = Trajectory::figure_eight(1.1, 0.9, 0.7, 0.7, 60.0) else {
        return 1;
    };
    let Ok(gains) = Gains::scheduled(0.9, 85.0) else {
        return 1;
    };
    let Ok(ctl) = Controller::new(Robot::turtlebot3_burger(), Law::Linear(gains), traj, 0.01)
    else {
        return 1;
    };
    match ctl.step_at(&Pose::new(x, y, theta), u64::from(k)) {
        Ok(c) => {
            // SAFETY: the caller provides two writable f32.
            unsafe {
                *out = c.wheel[0];
                *out.add(1) = c.wheel[1];
            }
            0
        }
        Err(_) => 1,
    }
}

#[cfg(not(test))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}
