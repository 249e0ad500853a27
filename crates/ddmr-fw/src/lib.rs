//! ddmr's wheel loop as Cortex-M4F firmware.
//!
//! The application ([`wheel_loop::WheelLoop`]) is the host loop's job done on
//! the microcontroller: at every tick it takes the two axes' encoder
//! estimates that arrived since the last tick, updates the odometry, runs
//! `ddmr_core`'s controller and sends the two wheel commands; it supervises
//! the drives with the host loop's checks, `ddmr_core::supervision` (stale
//! feedback, a heartbeat with an axis error or out of closed loop, lost
//! heartbeats, implausible estimates, a wheel off its command) and on any
//! of them commands both axes to zero and IDLE through the core's ODrive
//! driver. Every number it computes and every verdict comes from
//! `ddmr-core`; this crate adds only the scheduling and the I/O.
//!
//! It is generic over [`embedded_can::nb::Can`] and over what makes a tick,
//! so a board supplies a CAN device and a tick source:
//!
//! - `qemu` (`src/bin/qemu.rs`, QEMU's mps2-an386): the CAN device is SLCAN
//!   text ([`slcan`]) over the CMSDK UART0, which python-can's `slcan`
//!   interface reads from a TCP socket; the tick is the lockstep frame the
//!   emulator sends after each period's feedback ([`wheel_loop::is_tick`]),
//!   so a run is deterministic and faster than real time; the final report
//!   goes out by semihosting.
//!
//! Scheduling: RTIC 2. A fixed-rate control task is one hardware task bound
//! to a timer (or, in lockstep, to the bus) with a static priority; RTIC
//! gives that with compile-time checked resource sharing (the stack resource
//! policy), no heap, no executor and no async runtime to size, which is all
//! this loop needs. embassy's strengths (many concurrent async drivers
//! sharing an executor) are not needed by one periodic task.
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod config;
pub mod slcan;
pub mod wheel_loop;
