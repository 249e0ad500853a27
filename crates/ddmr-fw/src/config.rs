//! The robot, law and reference this firmware runs.
//!
//! They are those of `examples/geared_robot.toml` (its `[robot]`, `[drives]`
//! and `[controller]` tables) with `ddmr run`'s `--trajectory figure-eight`
//! (Klančar's figure-eight slowed to a 60 s period). The firmware prints them over semihosting
//! when it starts, and the QEMU test compares that line with the robot file,
//! so the two cannot drift apart unnoticed. (Generating this module from the
//! robot file at build time, `ddmr firmware build`, is not done yet.)

use ddmr_core::{Error, Gains, Law, Robot, Trajectory};

/// Wheel radius (m).
pub const WHEEL_RADIUS: f64 = 0.08;
/// Wheel separation (m); the core takes half of it.
pub const WHEEL_SEPARATION: f64 = 0.40;
/// Wheel-speed limit at the wheel (rad/s).
pub const MAX_WHEEL_SPEED: f64 = 12.0;
/// Motor turns per wheel turn.
pub const GEAR_RATIO: f64 = 10.0;
/// The right axis's node id and motor direction (+1, or −1 mounted mirrored).
pub const RIGHT: (u8, i8) = (1, 1);
/// The left axis's node id and motor direction.
pub const LEFT: (u8, i8) = (0, -1);
/// Loop rate (Hz).
pub const RATE: f64 = 100.0;
/// The scheduled law's damping ζ and gain g.
pub const SCHEDULED: (f64, f64) = (0.9, 85.0);
/// The figure-eight's centre (m), half-extents (m) and period (s).
pub const FIGURE_EIGHT: ((f64, f64), (f64, f64), f64) = ((1.1, 0.9), (0.7, 0.7), 60.0);
/// How long the run lasts (s): one period of the figure-eight.
pub const DURATION: f64 = 60.0;
/// Ticks in a row without a new encoder estimate from an axis that stop the
/// run (`ddmr run --stale-ticks`' default).
pub const STALE_TICKS: u32 = 20;
/// Seconds without a heartbeat from an axis that stop the run
/// (`ddmr run --heartbeat-timeout`' default).
pub const HEARTBEAT_TIMEOUT: f64 = 0.5;

/// The loop period (s).
pub fn period() -> f64 {
    1.0 / RATE
}

/// The number of ticks the run lasts.
pub fn steps() -> u64 {
    libm_round(DURATION * RATE)
}

/// Heartbeat timeout in ticks.
pub fn heartbeat_ticks() -> u32 {
    libm_round(HEARTBEAT_TIMEOUT * RATE) as u32
}

fn libm_round(x: f64) -> u64 {
    ddmr_core::math::floor(x + 0.5) as u64
}

/// The robot, in the controller's scalar.
pub fn robot() -> Result<Robot<f32>, Error> {
    Robot::new(
        WHEEL_RADIUS as f32,
        (WHEEL_SEPARATION / 2.0) as f32,
        Some(MAX_WHEEL_SPEED as f32),
    )
}

/// The robot in f64, for the odometry (as the host's, which runs in f64).
pub fn robot_f64() -> Result<Robot<f64>, Error> {
    Robot::new(WHEEL_RADIUS, WHEEL_SEPARATION / 2.0, Some(MAX_WHEEL_SPEED))
}

/// The tracking law.
pub fn law() -> Result<Law<f32>, Error> {
    Ok(Law::Linear(Gains::scheduled(
        SCHEDULED.0 as f32,
        SCHEDULED.1 as f32,
    )?))
}

/// The reference.
pub fn trajectory() -> Result<Trajectory<f32>, Error> {
    let ((cx, cy), (ax, ay), period) = FIGURE_EIGHT;
    Trajectory::figure_eight(cx as f32, cy as f32, ax as f32, ay as f32, period as f32)
}

/// Where the robot stands when the run starts (x m, y m, θ rad): `ddmr run`'s
/// default start, 10 cm off the figure-eight's first point.
pub const START: (f64, f64, f64) = (1.1, 0.8, 0.0);
