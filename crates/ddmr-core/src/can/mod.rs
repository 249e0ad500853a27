//! The CAN bus layer shared by every motor driver: a classic CAN frame with
//! an 11- or 29-bit id, and the protocol-neutral error a codec reports.
//!
//! Why our own frame type: a firmware's CAN peripheral HAL speaks
//! [`embedded_can::Frame`], the embedded-Rust standard, so [`Frame`]
//! implements that trait and a driver's frames go to any such HAL as they
//! are; yet a codec needs `Copy`, `Eq` and a fixed 8-byte buffer it can
//! build in a `const`-free, allocation-free way, which the trait alone does
//! not give.
//!
//! The vendor protocols live in [`crate::drivers`]; nothing here knows one.

mod error;
mod frame;

pub use embedded_can::{ExtendedId, Id, StandardId};
pub use error::CodecError;
pub use frame::{Frame, MAX_DLC};
