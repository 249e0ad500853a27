//! Core errors as Python exceptions.

use pyo3::exceptions::PyValueError;
use pyo3::PyErr;

/// Every core error is a bad argument or a non-finite value: `ValueError`,
/// whose message names the argument and its allowed range.
pub fn to_py(e: ddmr_core::Error) -> PyErr {
    PyValueError::new_err(e.to_string())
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
