//! Why a frame could not be built or read, in terms any protocol shares.
//!
//! Message and field names are `&'static str` from the driver's own tables,
//! so the error stays `Copy` and vendor-free while still naming what was
//! wrong.

use core::fmt;

/// Why a frame could not be built or read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CodecError {
    /// A node (device address) above the protocol's largest.
    NodeOutOfRange {
        /// The node given.
        node: u8,
        /// The largest node the protocol allows.
        max: u8,
    },
    /// An id that does not fit its kind (11 or 29 bits).
    IdOutOfRange {
        /// The id given.
        id: u32,
        /// Whether it was meant as a 29-bit id.
        extended: bool,
    },
    /// A 29-bit id where the protocol uses 11-bit ones, or the other way.
    WrongIdKind {
        /// The id received.
        id: u32,
        /// Whether it was a 29-bit id.
        extended: bool,
    },
    /// An id whose command the protocol does not define.
    UnknownCommand {
        /// The command part of the id.
        cmd: u8,
    },
    /// A data length outside what the message allows.
    BadLength {
        /// The message.
        message: &'static str,
        /// The fewest data bytes accepted.
        min: u8,
        /// The most data bytes accepted.
        max: u8,
        /// The length received.
        got: u8,
    },
    /// More than 8 data bytes (or a remote DLC above 8).
    DlcOutOfRange {
        /// The length given.
        dlc: u16,
    },
    /// A remote (RTR) frame for a message that cannot be requested.
    NotRequestable {
        /// The message.
        message: &'static str,
    },
    /// NaN or an infinity in a float field.
    NotFinite {
        /// The field.
        field: &'static str,
    },
    /// An integer given for a float field, or the other way round.
    WrongKind {
        /// The field.
        field: &'static str,
    },
    /// More frames than a fixed-capacity sequence holds.
    TooManyFrames {
        /// Its capacity.
        max: u8,
    },
    /// A value that the field's wire format cannot carry.
    OutOfRange {
        /// The field.
        field: &'static str,
        /// The smallest value it carries, as text.
        min: &'static str,
        /// The largest value it carries, as text.
        max: &'static str,
    },
}

impl fmt::Display for CodecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            CodecError::NodeOutOfRange { node, max } => {
                write!(f, "node_id must be in 0..={max}, got {node}")
            }
            CodecError::IdOutOfRange { id, extended } => {
                let (bits, max) = if extended {
                    (29, 0x1FFF_FFFF)
                } else {
                    (11, 0x7FF)
                };
                write!(
                    f,
                    "a {bits}-bit arbitration_id must be in 0..={max:#x}, got {id:#x}"
                )
            }
            CodecError::WrongIdKind { id, extended } => {
                if extended {
                    write!(f, "the protocol uses 11-bit ids, got extended id {id:#x}")
                } else {
                    write!(f, "the protocol uses 29-bit ids, got standard id {id:#x}")
                }
            }
            CodecError::UnknownCommand { cmd } => write!(f, "unknown command id {cmd:#04x}"),
            CodecError::BadLength {
                message,
                min,
                max,
                got,
            } => {
                if min == max {
                    write!(f, "{message} frame must carry {min} data bytes, got {got}")
                } else {
                    write!(
                        f,
                        "{message} frame must carry {min} to {max} data bytes, got {got}"
                    )
                }
            }
            CodecError::DlcOutOfRange { dlc } => {
                write!(
                    f,
                    "a classic CAN frame carries 0 to 8 data bytes, got {dlc}"
                )
            }
            CodecError::NotRequestable { message } => {
                write!(f, "{message} cannot be requested with a remote frame")
            }
            CodecError::NotFinite { field } => {
                write!(f, "{field} must be finite (not NaN or infinite)")
            }
            CodecError::WrongKind { field } => {
                write!(
                    f,
                    "{field} got a value of the wrong kind (integer or float)"
                )
            }
            CodecError::TooManyFrames { max } => {
                write!(f, "a frame sequence holds at most {max} frames")
            }
            CodecError::OutOfRange { field, min, max } => {
                write!(f, "{field} must be in {min}..={max}")
            }
        }
    }
}

impl core::error::Error for CodecError {}
