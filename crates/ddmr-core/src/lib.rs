//! Trajectory-tracking control for differential-drive mobile robots, after
//! Nurmaini et al. (2017), "Differential-Drive Mobile Robot Control Design
//! based-on Linear Feedback Control Law".
//!
//! The crate is `#![no_std]` and never allocates, so the very same code runs
//! in a microcontroller's fixed-rate loop, in the Python extension and in
//! tests. Determinism is a design goal: every transcendental goes through the
//! pinned [`libm`] crate ([`math`]), and no operation is fused (no `mul_add`),
//! so a host build and a Cortex-M build produce the same bits. The operation
//! order of every formula is part of its contract: the NumPy reference in
//! `python/ddmr/reference` mirrors it, and the parity suites compare bits.
//!
//! Units are SI throughout (m, rad, s, rad/s), as in ROS REP-103; revolutions
//! appear only in [`kinematics::rad_to_rev`] for the motor-driver boundary.
//!
//! Layout, one concern a module:
//! - [`real`], [`math`]: the scalar trait (f32 and f64) and libm routing;
//!   [`lanes`]: libm's sine and cosine for N arguments at once, bit for bit.
//! - [`quantities`]: pose, tracking error, body and wheel speeds as distinct
//!   types, so that a swapped argument does not compile.
//! - [`robot`]: validated robot parameters.
//! - [`kinematics`]: eq. (9) and the wheel/body conversions, eqs. (2)–(7).
//! - [`integrate`]: a fixed-step RK4 over a [`integrate::Dynamics`] trait.
//! - [`tracking`]: the error model, eq. (10), with heading wrapping.
//! - [`descriptor`]: every law's, gain form's and trajectory's kind and
//!   parameters as data (names, shapes, allowed ranges, defaults, values).
//! - [`gains`]: explicit, pole-placement (eq. 17) and scheduled gains.
//! - [`law`]: the feed-forward plus linear feedback law, eqs. (12)+(16).
//! - [`ltv`]: the LTV unicycle law's interpolated LQR gain table.
//! - [`lqr`]: that table's design: the error model discretised, Bryson's
//!   weights, the gains; [`dare`] the Riccati equation it solves (doubling)
//!   and [`linalg`] the fixed-order matrix arithmetic beneath both.
//! - [`saturation`]: curvature-keeping wheel-speed limits.
//! - [`trajectory`]: analytic reference trajectories.
//! - [`sampled`]: references from data (borrowed sample buffers).
//! - [`waypoints`]: a spline and speed profile through waypoints.
//! - [`reference`](mod@reference): what a controller tracks (analytic or sampled);
//!   [`lookahead`]: a reference sampled N steps ahead, in lanes.
//! - [`controller`]: the fixed-rate step a firmware calls every Ts.
//! - [`sim`]: the closed loop (controller + RK4 plant) for simulation.
//! - [`supervision`]: the wheel loop's fault checks in ticks (heartbeat, stale,
//!   plausibility, follow), shared by the host and the firmware.
//! - [`can`]: the CAN frame (11- or 29-bit ids) and the protocol-neutral codec error.
//! - [`drivers`]: the motor-driver seam and its drivers ([`drivers::odrive`]:
//!   ODrive CAN Simple 0.6, every message of its DBC).
//! - [`odometry`]: the pose from the wheels' encoder positions (exact arcs).
//! - [`drive`]: an ODrive's velocity loop and the ground-truth plant (the emulator's physics).
//! - [`encoder`]: the incremental encoder (floor quantiser, seeded noise).
//! - [`metrics`]: figures of merit, accumulated sample by sample.
#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod can;
pub mod controller;
pub mod dare;
pub mod descriptor;
pub mod drive;
pub mod drivers;
pub mod encoder;
pub mod error;
pub mod gains;
pub mod integrate;
pub mod kinematics;
pub mod lanes;
pub mod law;
pub mod linalg;
pub mod lookahead;
pub mod lqr;
pub mod ltv;
pub mod math;
pub mod metrics;
pub mod odometry;
pub mod quantities;
pub mod real;
pub mod reference;
pub mod robot;
pub mod sampled;
pub mod saturation;
pub mod sim;
pub mod supervision;
pub mod tracking;
pub mod trajectory;
pub mod waypoints;

pub use controller::{Command, Controller, Ticks};
pub use descriptor::{Describe, KindName};
pub use error::Error;
pub use gains::{GainSet, Gains, GainsKind};
pub use law::{Law, LawKind};
pub use odometry::Odometry;
pub use real::Real;
pub use robot::Robot;
pub use sim::{Simulation, StepRecord};
pub use trajectory::{RefPoint, Trajectory, TrajectoryKind};

pub use quantities::{BodySpeed, Pose, TrackingError, WheelSpeeds};
