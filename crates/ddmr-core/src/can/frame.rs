//! A classic CAN frame (data or remote), as on the wire.

use super::{CodecError, ExtendedId, Id, StandardId};

/// The largest data length code of classic CAN.
pub const MAX_DLC: u8 = 8;

/// A classic CAN frame: an 11- or 29-bit id, up to 8 data bytes, or a remote
/// (RTR) request that carries a DLC but no data.
///
/// Bytes past the DLC are always zero, so two frames are equal exactly when
/// they are the same on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Frame {
    id: Id,
    data: [u8; 8],
    dlc: u8,
    rtr: bool,
}

impl Frame {
    /// An empty data frame on id 0: a filler for fixed-size arrays.
    pub const EMPTY: Frame = Frame {
        id: Id::Standard(StandardId::ZERO),
        data: [0; 8],
        dlc: 0,
        rtr: false,
    };

    /// A data frame; refuses more than 8 bytes.
    pub fn data_frame(id: impl Into<Id>, bytes: &[u8]) -> Result<Self, CodecError> {
        let dlc = dlc_of(bytes.len())?;
        let mut data = [0u8; 8];
        data[..bytes.len()].copy_from_slice(bytes);
        Ok(Frame {
            id: id.into(),
            data,
            dlc,
            rtr: false,
        })
    }

    /// A remote (RTR) frame with this DLC; refuses a DLC above 8.
    pub fn remote_frame(id: impl Into<Id>, dlc: usize) -> Result<Self, CodecError> {
        Ok(Frame {
            id: id.into(),
            data: [0; 8],
            dlc: dlc_of(dlc)?,
            rtr: true,
        })
    }

    /// A frame from a raw id as a driver or socket hands it over: checks that
    /// the id fits its kind (11 or 29 bits) and the payload fits classic CAN.
    pub fn from_raw(id: u32, extended: bool, bytes: &[u8], rtr: bool) -> Result<Self, CodecError> {
        let id = raw_id(id, extended)?;
        if rtr {
            Frame::remote_frame(id, bytes.len())
        } else {
            Frame::data_frame(id, bytes)
        }
    }

    /// The id, standard or extended.
    pub fn id(&self) -> Id {
        self.id
    }

    /// The raw id value (11 or 29 bits).
    pub fn raw_id(&self) -> u32 {
        match self.id {
            Id::Standard(s) => s.as_raw() as u32,
            Id::Extended(e) => e.as_raw(),
        }
    }

    /// Whether the id is a 29-bit one.
    pub fn is_extended(&self) -> bool {
        matches!(self.id, Id::Extended(_))
    }

    /// Whether this is a remote (RTR) frame.
    pub fn is_remote(&self) -> bool {
        self.rtr
    }

    /// The data length code, 0..=8 (a remote frame's asks for that many bytes).
    pub fn dlc(&self) -> u8 {
        self.dlc
    }

    /// The data bytes in use (none for a remote frame).
    pub fn payload(&self) -> &[u8] {
        if self.rtr {
            &[]
        } else {
            &self.data[..self.dlc as usize]
        }
    }
}

fn dlc_of(n: usize) -> Result<u8, CodecError> {
    if n > MAX_DLC as usize {
        return Err(CodecError::DlcOutOfRange {
            dlc: n.min(u16::MAX as usize) as u16,
        });
    }
    Ok(n as u8)
}

fn raw_id(id: u32, extended: bool) -> Result<Id, CodecError> {
    let ok = if extended {
        ExtendedId::new(id).map(Id::Extended)
    } else {
        u16::try_from(id)
            .ok()
            .and_then(StandardId::new)
            .map(Id::Standard)
    };
    ok.ok_or(CodecError::IdOutOfRange { id, extended })
}

impl embedded_can::Frame for Frame {
    fn new(id: impl Into<Id>, data: &[u8]) -> Option<Self> {
        Frame::data_frame(id, data).ok()
    }

    fn new_remote(id: impl Into<Id>, dlc: usize) -> Option<Self> {
        Frame::remote_frame(id, dlc).ok()
    }

    fn is_extended(&self) -> bool {
        Frame::is_extended(self)
    }

    fn is_remote_frame(&self) -> bool {
        self.rtr
    }

    fn id(&self) -> Id {
        self.id
    }

    fn dlc(&self) -> usize {
        self.dlc as usize
    }

    fn data(&self) -> &[u8] {
        self.payload()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use embedded_can::Frame as _;

    #[test]
    fn ids_of_both_kinds_and_their_limits() {
        let s = Frame::from_raw(0x7FF, false, &[1, 2], false).unwrap();
        assert_eq!(
            (s.raw_id(), s.is_extended(), s.payload()),
            (0x7FF, false, &[1u8, 2][..])
        );
        let e = Frame::from_raw(0x1FFF_FFFF, true, &[], true).unwrap();
        assert!(e.is_extended() && e.is_remote_frame() && e.data().is_empty());
        assert_eq!(
            Frame::from_raw(0x800, false, &[], false),
            Err(CodecError::IdOutOfRange {
                id: 0x800,
                extended: false
            })
        );
        assert!(Frame::from_raw(0x2000_0000, true, &[], false).is_err());
        assert_eq!(
            Frame::from_raw(1, false, &[0; 9], false),
            Err(CodecError::DlcOutOfRange { dlc: 9 })
        );
    }

    #[test]
    fn the_embedded_can_trait_sees_the_same_frame() {
        let id = StandardId::new(0x2D).unwrap();
        let f = <Frame as embedded_can::Frame>::new(id, &[9; 8]).unwrap();
        assert_eq!(embedded_can::Frame::id(&f), Id::Standard(id));
        assert_eq!((f.dlc(), f.data()), (8, &[9u8; 8][..]));
        assert!(<Frame as embedded_can::Frame>::new(id, &[0; 9]).is_none());
        let r = <Frame as embedded_can::Frame>::new_remote(id, 8).unwrap();
        assert_eq!((r.dlc(), r.data().len(), r.is_data_frame()), (8, 0, false));
    }
}
