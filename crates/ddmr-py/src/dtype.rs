//! The run's scalar type, from whatever spelling the caller used.
//!
//! The one place a dtype argument is normalised: every binding function
//! takes a [`Dtype`], and the Python package's `ddmr._args.dtype_name`
//! asks [`dtype_name`] (through a cache), so `np.float32`, `"float32"`,
//! `np.dtype("f4")` and a bad value mean and say the same everywhere.

use pyo3::prelude::*;
use pyo3::types::PyString;

/// The two scalar types the core runs in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dtype {
    /// `f64`, NumPy's float64.
    F64,
    /// `f32`, NumPy's float32 (a Cortex-M4F's type).
    F32,
}

impl Dtype {
    /// NumPy's name for it.
    pub const fn name(self) -> &'static str {
        match self {
            Dtype::F64 => "float64",
            Dtype::F32 => "float32",
        }
    }

    /// The dtype `obj` stands for: a name, a NumPy scalar type or a
    /// `numpy.dtype` of float64 or float32 (None is refused, not a
    /// default), or a `ParameterError` naming `dtype`.
    pub fn of(obj: &Bound<'_, PyAny>) -> PyResult<Self> {
        if let Ok(s) = obj.cast_exact::<PyString>() {
            match s.to_cow()?.as_ref() {
                "float64" => return Ok(Dtype::F64),
                "float32" => return Ok(Dtype::F32),
                _ => {}
            }
        }
        let name = if obj.is_none() {
            String::new()
        } else {
            obj.py()
                .import("numpy")?
                .getattr("dtype")?
                .call1((obj,))
                .and_then(|d| d.getattr("name")?.extract::<String>())
                .unwrap_or_default()
        };
        match name.as_str() {
            "float64" => Ok(Dtype::F64),
            "float32" => Ok(Dtype::F32),
            _ => Err(crate::errors::parameter_obj(
                format!("dtype must be float64 or float32, got {}", obj.repr()?),
                "dtype",
                "float64 or float32",
                obj,
            )),
        }
    }
}

impl std::fmt::Display for Dtype {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl<'a, 'py> FromPyObject<'a, 'py> for Dtype {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        Dtype::of(&obj)
    }
}

/// dtype_name(dtype) -> str
///
/// "float64" or "float32" for any spelling of those dtypes (a name, a NumPy
/// type or dtype); a ParameterError naming dtype otherwise.
#[pyfunction]
fn dtype_name(dtype: &Bound<'_, PyAny>) -> PyResult<&'static str> {
    Ok(Dtype::of(dtype)?.name())
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(dtype_name, m)?)?;
    Ok(())
}
