//! Messages to frames and back, by the table of [`super::messages`].
//!
//! Decoding accepts what ODrive firmware accepts and never panics: a frame
//! whose id, length or kind does not fit its command is a [`CodecError`].
//! - Lengths: the DBC's, except that Set_Axis_State takes 4 to 8 bytes
//!   (drives read the first 4; ODrive's ROS node sends 4) and Clear_Errors
//!   may come empty. Bytes past the DLC are never read.
//! - Requests: a remote frame on a requestable message's id, of any DLC
//!   (senders differ), or an empty data frame on it (what hosts without RTR
//!   support send; the firmware answers both).
//! - Ids: 11-bit only; an extended frame is refused.

use super::ids::{arbitration_id, split_id};
use super::messages::{CmdId, Message};
use super::signals::{pack, unpack, Value, MAX_SIGNALS};
use crate::can::{CodecError, Frame, Id};

impl Message {
    /// The frame that carries this message for axis `node`.
    ///
    /// A request becomes a remote frame whose DLC is the reply's length (the
    /// CAN convention). Float fields must be finite, integers must fit.
    pub fn encode(&self, node: u8) -> Result<Frame, CodecError> {
        let cmd = self.cmd();
        let spec = cmd.spec();
        let id = arbitration_id(node, cmd)?;
        if let Message::Request(c) = *self {
            if !spec.requestable {
                return Err(CodecError::NotRequestable { message: c.name() });
            }
            return Frame::remote_frame(id, spec.len as usize);
        }
        let (values, n) = self.values();
        let mut data = [0u8; 8];
        for (s, v) in spec.signals.iter().zip(values.iter().take(n)) {
            pack(s, *v, &mut data)?;
        }
        Frame::data_frame(id, &data[..spec.len as usize])
    }

    /// Reads a frame: `(node_id, message)`.
    pub fn decode(frame: &Frame) -> Result<(u8, Message), CodecError> {
        let id = match frame.id() {
            Id::Standard(s) => s,
            Id::Extended(e) => {
                return Err(CodecError::WrongIdKind {
                    id: e.as_raw(),
                    extended: true,
                })
            }
        };
        let (node, cmd) = split_id(id);
        let cmd = CmdId::from_u8(cmd)?;
        let spec = cmd.spec();
        let len = frame.dlc();
        if frame.is_remote() {
            if !spec.requestable {
                return Err(CodecError::NotRequestable { message: spec.name });
            }
            return Ok((node, Message::Request(cmd)));
        }
        if len == 0 && spec.requestable {
            return Ok((node, Message::Request(cmd)));
        }
        if len < spec.min_len || len > spec.len {
            return Err(CodecError::BadLength {
                message: spec.name,
                min: spec.min_len,
                max: spec.len,
                got: len,
            });
        }
        // Only the bytes in use count, and only the first `len` of a longer
        // Set_Axis_State are covered by its one signal.
        let mut d = [0u8; 8];
        d[..len as usize].copy_from_slice(frame.payload());
        let mut values = [Value::Int(0); MAX_SIGNALS];
        for (slot, s) in values.iter_mut().zip(spec.signals) {
            *slot = unpack(s, &d);
        }
        Ok((
            node,
            Message::from_values(cmd, &values[..spec.signals.len()]),
        ))
    }

    /// [`Message::decode`] from a raw id and bytes (a socket's view).
    pub fn decode_raw(
        id: u32,
        extended: bool,
        bytes: &[u8],
        rtr: bool,
    ) -> Result<(u8, Message), CodecError> {
        Message::decode(&Frame::from_raw(id, extended, bytes, rtr)?)
    }
}
