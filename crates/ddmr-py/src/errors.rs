//! Core errors as the Python-defined exceptions of `ddmr.errors`.
//!
//! The classes live in Python (so that the NumPy reference, the argument
//! checks and the core raise the same ones, and users can subclass or
//! pickle them); the binding imports them with `import_exception!`, as
//! cryptography's and polars' bindings do, and fills their fields from the
//! core's [`ddmr_core::Error`] data rather than from its message.

use pyo3::prelude::*;
use pyo3::PyErr;

pyo3::import_exception!(ddmr.errors, ParameterError);
pyo3::import_exception!(ddmr.errors, SimulationError);

/// A `ParameterError` with its message and fields; `value` is `None` where
/// the check does not keep it.
pub fn parameter(
    message: String,
    name: &str,
    allowed: &str,
    value: Option<f64>,
    row: Option<usize>,
) -> PyErr {
    ParameterError::new_err((message, name.to_owned(), allowed.to_owned(), value, row))
}

/// A `ParameterError` whose value is the Python object the caller passed.
pub fn parameter_obj(
    message: String,
    name: &str,
    allowed: &str,
    value: &Bound<'_, PyAny>,
) -> PyErr {
    let value: Py<PyAny> = value.clone().unbind();
    ParameterError::new_err((message, name.to_owned(), allowed.to_owned(), value))
}

/// Results computed from accepted arguments that still overflowed: the
/// arguments `names` are too large together (as `ddmr._args.finite_result`).
pub fn overflow(names: &str) -> PyErr {
    parameter(
        format!("{names} are too large: the result overflows to a non-finite value"),
        names,
        "small enough for a finite result",
        None,
        None,
    )
}

/// Every core error is a bad argument or a non-finite runtime value: a
/// `ParameterError` (a `ValueError`) naming it, its allowed range and the
/// value, with the core's own wording as the message.
pub fn to_py(e: ddmr_core::Error) -> PyErr {
    parameter(e.to_string(), e.name(), e.allowed(), e.value(), None)
}

/// [`to_py`] for row `row` of a batch call: the message starts "row i: ".
pub fn to_py_at(row: usize, e: ddmr_core::Error) -> PyErr {
    parameter(
        format!("row {row}: {e}"),
        e.name(),
        e.allowed(),
        e.value(),
        Some(row),
    )
}

/// The `ParameterError` object of a core error, for an exception that
/// carries it (a `SimulationError`'s `.error`).
pub fn to_py_value(py: Python<'_>, e: ddmr_core::Error) -> Py<PyAny> {
    to_py(e).into_value(py).into_any()
}

/// `?`-friendly conversion for core results.
pub trait IntoPy<T> {
    fn py(self) -> pyo3::PyResult<T>;
}

impl<T> IntoPy<T> for Result<T, ddmr_core::Error> {
    fn py(self) -> pyo3::PyResult<T> {
        self.map_err(to_py)
    }
}
