//! ODrive's arbitration ids: `node_id << 5 | cmd_id`, 11 bits.
//!
//! One node per axis; the low five bits say which message. ODrive can be
//! configured for 29-bit ids, but CAN Simple's layout is defined on 11-bit
//! ones and that is what ddmr speaks; an extended frame is refused.

use super::messages::CmdId;
use crate::can::{CodecError, StandardId};

/// Largest node id: 6 bits.
pub const MAX_NODE_ID: u8 = 0x3F;
/// Largest command id: 5 bits.
pub const MAX_CMD_ID: u8 = 0x1F;

/// `node_id << 5 | cmd_id`, checking the node id.
pub fn arbitration_id(node: u8, cmd: CmdId) -> Result<StandardId, CodecError> {
    if node > MAX_NODE_ID {
        return Err(CodecError::NodeOutOfRange {
            node,
            max: MAX_NODE_ID,
        });
    }
    let raw = ((node as u16) << 5) | cmd as u16;
    // Always some: a 6-bit node and a 5-bit command make 11 bits.
    StandardId::new(raw).ok_or(CodecError::IdOutOfRange {
        id: raw as u32,
        extended: false,
    })
}

/// `(node_id, cmd_id)` of an 11-bit id; the command id is not checked.
pub fn split_id(id: StandardId) -> (u8, u8) {
    let raw = id.as_raw();
    ((raw >> 5) as u8, (raw & MAX_CMD_ID as u16) as u8)
}
