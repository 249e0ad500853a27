//! CAN frames as SLCAN (Lawicel) text over a serial port.
//!
//! QEMU emulates no CAN controller on any Cortex-M board, but it does put a
//! UART on a host socket, and python-can's `slcan` interface speaks CAN over
//! a serial line (or a `socket://` URL) in this text form. A frame is one
//! line ended by a lone `\r`: `t` + 3 hex digits of standard id (`T` + 8 of
//! extended), one digit of length, two hex digits a byte; `r`/`R` for a
//! remote frame, without data. Lines that are no frame (the `O`, `C`, `S…`
//! commands python-can sends when it opens the port) are ignored.
//!
//! [`Slcan`] implements [`embedded_can::nb::Can`], so the application
//! cannot tell it from a CAN peripheral.

use ddmr_core::can::{ExtendedId, Frame, Id, StandardId};
use embedded_can::{ErrorKind, Frame as _};
use embedded_hal_nb::serial;

/// The longest line: `T`, 8 id digits, length, 16 data digits.
pub const MAX_LINE: usize = 1 + 8 + 1 + 16;

/// What went wrong on the serial side.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SlcanError {
    /// The port reported an error.
    Serial,
    /// A frame line that does not parse (counted, then skipped).
    Malformed,
}

impl embedded_can::Error for SlcanError {
    fn kind(&self) -> ErrorKind {
        ErrorKind::Other
    }
}

/// A CAN device made of a serial port speaking SLCAN.
pub struct Slcan<P> {
    port: P,
    line: [u8; MAX_LINE],
    len: usize,
    overlong: bool,
}

fn hex(d: u8) -> Option<u32> {
    (d as char).to_digit(16)
}

fn digit(n: u32) -> u8 {
    b"0123456789ABCDEF"[(n & 0xF) as usize]
}

/// Parses one line (without its `\r`); `Ok(None)` for a line that is a
/// command, not a frame.
pub fn parse(line: &[u8]) -> Result<Option<Frame>, SlcanError> {
    let (kind, rest) = match line.split_first() {
        Some(x) => x,
        None => return Ok(None),
    };
    let (extended, remote) = match kind {
        b't' => (false, false),
        b'T' => (true, false),
        b'r' => (false, true),
        b'R' => (true, true),
        _ => return Ok(None),
    };
    let id_len = if extended { 8 } else { 3 };
    if rest.len() < id_len + 1 {
        return Err(SlcanError::Malformed);
    }
    let mut raw = 0u32;
    for &d in &rest[..id_len] {
        raw = raw << 4 | hex(d).ok_or(SlcanError::Malformed)?;
    }
    let id: Id = if extended {
        ExtendedId::new(raw).ok_or(SlcanError::Malformed)?.into()
    } else {
        StandardId::new(raw as u16)
            .ok_or(SlcanError::Malformed)?
            .into()
    };
    let dlc = hex(rest[id_len]).ok_or(SlcanError::Malformed)? as usize;
    let data = &rest[id_len + 1..];
    if remote {
        if !data.is_empty() {
            return Err(SlcanError::Malformed);
        }
        return Frame::new_remote(id, dlc)
            .map(Some)
            .ok_or(SlcanError::Malformed);
    }
    if dlc > 8 || data.len() != 2 * dlc {
        return Err(SlcanError::Malformed);
    }
    let mut bytes = [0u8; 8];
    for (i, b) in bytes.iter_mut().take(dlc).enumerate() {
        let hi = hex(data[2 * i]).ok_or(SlcanError::Malformed)?;
        let lo = hex(data[2 * i + 1]).ok_or(SlcanError::Malformed)?;
        *b = (hi << 4 | lo) as u8;
    }
    Frame::new(id, &bytes[..dlc])
        .map(Some)
        .ok_or(SlcanError::Malformed)
}

/// Writes `frame` as one SLCAN line (with its `\r`) into `out`; returns its length.
pub fn format(frame: &Frame, out: &mut [u8; MAX_LINE + 1]) -> usize {
    let mut n = 0;
    let mut put = |b: u8| {
        out[n] = b;
        n += 1;
    };
    let (kind, raw, digits) = match frame.id() {
        Id::Standard(s) => (b't', s.as_raw() as u32, 3),
        Id::Extended(e) => (b'T', e.as_raw(), 8),
    };
    put(if frame.is_remote_frame() {
        kind - b't' + b'r'
    } else {
        kind
    });
    for i in (0..digits).rev() {
        put(digit(raw >> (4 * i)));
    }
    put(digit(frame.dlc() as u32));
    if !frame.is_remote_frame() {
        for &b in frame.data() {
            put(digit((b >> 4) as u32));
            put(digit(b as u32));
        }
    }
    put(b'\r');
    n
}

impl<P> Slcan<P>
where
    P: serial::Read<u8> + serial::Write<u8>,
{
    /// A device on `port`.
    pub fn new(port: P) -> Self {
        Slcan {
            port,
            line: [0; MAX_LINE],
            len: 0,
            overlong: false,
        }
    }
}

impl<P> embedded_can::nb::Can for Slcan<P>
where
    P: serial::Read<u8> + serial::Write<u8>,
{
    type Frame = Frame;
    type Error = SlcanError;

    /// Writes the whole line, waiting for the port (a UART's FIFO drains at
    /// its own pace; SLCAN has no mailboxes to preempt).
    fn transmit(&mut self, frame: &Frame) -> nb::Result<Option<Frame>, SlcanError> {
        let mut out = [0u8; MAX_LINE + 1];
        let n = format(frame, &mut out);
        for &b in &out[..n] {
            nb::block!(self.port.write(b)).map_err(|_| nb::Error::Other(SlcanError::Serial))?;
        }
        Ok(None)
    }

    /// The next complete frame line; `WouldBlock` while the line is partial.
    fn receive(&mut self) -> nb::Result<Frame, SlcanError> {
        loop {
            let b = self
                .port
                .read()
                .map_err(|e| e.map(|_| SlcanError::Serial))?;
            if b == b'\r' || b == b'\n' {
                let (len, overlong) = (self.len, self.overlong);
                self.len = 0;
                self.overlong = false;
                if overlong {
                    return Err(nb::Error::Other(SlcanError::Malformed));
                }
                match parse(&self.line[..len]) {
                    Ok(Some(f)) => return Ok(f),
                    Ok(None) => continue,
                    Err(e) => return Err(nb::Error::Other(e)),
                }
            } else if self.len < MAX_LINE {
                self.line[self.len] = b;
                self.len += 1;
            } else {
                self.overlong = true;
            }
        }
    }
}
