//! Errors the core returns instead of panicking.
//!
//! The firmware loop and the Python bindings both need to turn bad input into
//! a clear message and carry on; a panic would stop the robot or abort the
//! interpreter. Values are widened to `f64` so that one type serves f32 and
//! f64 builds.

use core::fmt;

/// Everything that can go wrong in the core.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Error {
    /// A parameter lies outside its allowed range.
    InvalidParameter {
        /// Parameter name, as the Python API spells it.
        name: &'static str,
        /// The allowed range, in words (e.g. "finite and > 0").
        allowed: &'static str,
        /// The value that was given.
        value: f64,
    },
    /// A runtime input (measured pose, time) or a computed command was NaN
    /// or infinite; the step is refused and no state changes.
    NonFinite {
        /// What was not finite.
        what: &'static str,
    },
}

impl Error {
    /// Shorthand for [`Error::InvalidParameter`].
    pub const fn invalid(name: &'static str, allowed: &'static str, value: f64) -> Self {
        Error::InvalidParameter {
            name,
            allowed,
            value,
        }
    }

    /// What was refused: the parameter's name as the Python API spells it,
    /// or the runtime quantity that was not finite. Callers (the Python
    /// binding) read these fields rather than parse [`fmt::Display`]'s words.
    pub const fn name(&self) -> &'static str {
        match self {
            Error::InvalidParameter { name, .. } => name,
            Error::NonFinite { what } => what,
        }
    }

    /// The allowed range, in words; a non-finite runtime value had to be
    /// `"finite"`.
    pub const fn allowed(&self) -> &'static str {
        match self {
            Error::InvalidParameter { allowed, .. } => allowed,
            Error::NonFinite { .. } => "finite",
        }
    }

    /// The value that was given, if the error kept it. A non-finite runtime
    /// value is not kept: the check looks at a pose or a wheel pair at once,
    /// and which of its components was NaN says nothing more to the caller.
    pub const fn value(&self) -> Option<f64> {
        match self {
            Error::InvalidParameter { value, .. } => Some(*value),
            Error::NonFinite { .. } => None,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidParameter {
                name,
                allowed,
                value,
            } => {
                write!(f, "{name} must be {allowed}, got {value}")
            }
            Error::NonFinite { what } => write!(f, "{what} is not finite (NaN or infinite)"),
        }
    }
}

impl core::error::Error for Error {}

/// Checks `x` is finite and strictly positive.
pub(crate) fn positive<T: crate::Real>(name: &'static str, x: T) -> Result<T, Error> {
    crate::descriptor::Allowed::Positive.check(name, x)
}

/// Checks `x` is finite.
pub(crate) fn finite<T: crate::Real>(name: &'static str, x: T) -> Result<T, Error> {
    crate::descriptor::Allowed::Finite.check(name, x)
}
