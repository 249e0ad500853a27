//! The wire formats of CAN Simple's signals and how each is packed into and
//! read out of the 8 data bytes (all little-endian, Intel byte order).
//!
//! Why hand-written rather than a DBC library: the core is `no_std` and
//! allocation-free, and the six formats below are all CAN Simple uses; the
//! tests check every message against cantools' packing of ODrive's DBC.

use crate::can::CodecError;

/// The most signals a message has (Get_Version: eight bytes).
pub const MAX_SIGNALS: usize = 8;

/// The scale of the `Milli16` signals (Set_Input_Pos's Vel_FF and Torque_FF).
pub const MILLI: f64 = 0.001;

/// How a signal sits on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// One bit.
    Bit,
    /// Unsigned 8-bit integer.
    U8,
    /// Unsigned 16-bit integer.
    U16,
    /// Unsigned 32-bit integer.
    U32,
    /// Unsigned 48-bit integer (a serial number).
    U48,
    /// IEEE-754 binary32.
    F32,
    /// Signed 16-bit integer counting thousandths (scale [`MILLI`]).
    Milli16,
}

impl Kind {
    /// The width in bits.
    pub const fn bits(self) -> u8 {
        match self {
            Kind::Bit => 1,
            Kind::U8 => 8,
            Kind::U16 | Kind::Milli16 => 16,
            Kind::U32 | Kind::F32 => 32,
            Kind::U48 => 48,
        }
    }

    /// Whether the raw integer is two's complement (as a DBC's `-` sign).
    pub const fn signed(self) -> bool {
        matches!(self, Kind::Milli16)
    }

    /// Whether the raw bits are a float (a DBC's `SIG_VALTYPE_ 1`).
    pub const fn float(self) -> bool {
        matches!(self, Kind::F32)
    }

    /// The factor from raw integer to value (1 but for [`Kind::Milli16`]).
    pub const fn scale(self) -> f64 {
        match self {
            Kind::Milli16 => MILLI,
            _ => 1.0,
        }
    }

    /// Largest integer value (for integer kinds).
    pub const fn max_int(self) -> u64 {
        (1u64 << self.bits()) - 1
    }
}

/// One signal of a message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Signal {
    /// ddmr's field name (snake case, short).
    pub field: &'static str,
    /// The signal's name in ODrive's DBC.
    pub dbc: &'static str,
    /// The first bit (DBC numbering, little-endian).
    pub start: u8,
    /// The wire format.
    pub kind: Kind,
    /// The unit, as in the DBC.
    pub unit: &'static str,
}

/// A signal's value as the codec moves it between a [`super::Message`] and
/// the wire: integers (bits and flags included) or floats.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    /// An integer value.
    Int(u64),
    /// A float value (the bus's f32).
    Float(f32),
}

macro_rules! int_value {
    ($($t:ty),*) => {$(
        impl From<$t> for Value {
            fn from(x: $t) -> Self {
                Value::Int(x as u64)
            }
        }
        impl FromValue for $t {
            fn from_value(v: Option<Value>) -> Self {
                match v {
                    // The decoder only hands over values that fit the kind.
                    Some(Value::Int(x)) => x as $t,
                    _ => 0,
                }
            }
        }
    )*};
}

/// A field's type read back from a [`Value`].
pub trait FromValue {
    /// The value, or zero when missing or of the other kind.
    fn from_value(v: Option<Value>) -> Self;
}

int_value!(u8, u16, u32, u64);

impl From<bool> for Value {
    fn from(x: bool) -> Self {
        Value::Int(x as u64)
    }
}

impl FromValue for bool {
    fn from_value(v: Option<Value>) -> Self {
        matches!(v, Some(Value::Int(x)) if x & 1 == 1)
    }
}

impl From<f32> for Value {
    fn from(x: f32) -> Self {
        Value::Float(x)
    }
}

impl FromValue for f32 {
    fn from_value(v: Option<Value>) -> Self {
        match v {
            Some(Value::Float(x)) => x,
            _ => 0.0,
        }
    }
}

/// Writes `value` into `data` as signal `s`.
///
/// Floats must be finite; a `Milli16` rounds `value / 0.001` to the nearest
/// integer, ties to even (what cantools does with Python's `round`), and must
/// land in the int16 range; integers must fit the width.
pub fn pack(s: &Signal, value: Value, data: &mut [u8; 8]) -> Result<(), CodecError> {
    let raw: u64 = match (s.kind, value) {
        (Kind::F32, Value::Float(x)) => {
            if !x.is_finite() {
                return Err(CodecError::NotFinite { field: s.field });
            }
            x.to_bits() as u64
        }
        (Kind::Milli16, Value::Float(x)) => {
            if !x.is_finite() {
                return Err(CodecError::NotFinite { field: s.field });
            }
            let counts = libm::rint(x as f64 / MILLI);
            if !(-32768.0..=32767.0).contains(&counts) {
                return Err(CodecError::OutOfRange {
                    field: s.field,
                    min: "-32.768",
                    max: "32.767",
                });
            }
            (counts as i16) as u16 as u64
        }
        (_, Value::Int(x)) if !s.kind.float() && s.kind != Kind::Milli16 => {
            if x > s.kind.max_int() {
                return Err(CodecError::OutOfRange {
                    field: s.field,
                    min: "0",
                    max: max_text(s.kind),
                });
            }
            x
        }
        _ => return Err(CodecError::WrongKind { field: s.field }),
    };
    put_bits(data, s.start, s.kind.bits(), raw);
    Ok(())
}

/// Reads signal `s` out of `data`.
pub fn unpack(s: &Signal, data: &[u8; 8]) -> Value {
    let raw = get_bits(data, s.start, s.kind.bits());
    match s.kind {
        Kind::F32 => Value::Float(f32::from_bits(raw as u32)),
        // counts × 0.001 in f64 (as cantools), then the field's f32.
        Kind::Milli16 => Value::Float(((raw as u16 as i16) as f64 * MILLI) as f32),
        _ => Value::Int(raw),
    }
}

fn max_text(kind: Kind) -> &'static str {
    match kind {
        Kind::Bit => "1",
        Kind::U8 => "255",
        Kind::U16 => "65535",
        Kind::U32 => "4294967295",
        _ => "281474976710655",
    }
}

fn put_bits(data: &mut [u8; 8], start: u8, bits: u8, raw: u64) {
    let mut word = u64::from_le_bytes(*data);
    let mask = if bits == 64 {
        u64::MAX
    } else {
        (1u64 << bits) - 1
    };
    let shift = start as u32 % 64;
    word = (word & !(mask << shift)) | ((raw & mask) << shift);
    *data = word.to_le_bytes();
}

fn get_bits(data: &[u8; 8], start: u8, bits: u8) -> u64 {
    let word = u64::from_le_bytes(*data);
    let mask = if bits == 64 {
        u64::MAX
    } else {
        (1u64 << bits) - 1
    };
    (word >> (start as u32 % 64)) & mask
}
