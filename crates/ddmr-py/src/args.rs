//! Python arguments to numbers, with errors that name the argument.
//!
//! pyo3's own conversions word their errors after the Rust type ("must be
//! real number, not str", "argument 'x': ..."), raise OverflowError for a
//! huge int, and a bare `f64` parameter turns nothing into NaN only because
//! Python refuses; these helpers give every class method the API's rule
//! instead: a TypeError, or a `ddmr.errors.ParameterError` (a ValueError)
//! whose message starts with the argument's name and says what is allowed,
//! with the name, the range and the value as its fields.

use crate::errors::{overflow, parameter, parameter_obj};
use pyo3::exceptions::{PyOverflowError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyByteArray, PyBytes, PyFloat, PyString, PyTuple};

fn kind(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map_or_else(|_| "?".into(), |n| n.to_string())
}

/// A real number (int, float, or anything with `__float__` that is not a
/// bool, a string or None); may be NaN or infinite.
pub fn real(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    let refused = obj.is_none()
        || obj.is_instance_of::<PyBool>()
        || obj.is_instance_of::<PyString>()
        || obj.is_instance_of::<PyBytes>()
        || obj.is_instance_of::<PyByteArray>();
    if refused {
        return Err(PyTypeError::new_err(format!(
            "{name} must be a real number, got {}",
            kind(obj)
        )));
    }
    obj.extract::<f64>().map_err(|e| {
        if e.is_instance_of::<PyOverflowError>(obj.py()) {
            let allowed = "finite (fit in a float)";
            parameter_obj(
                format!("{name} must be {allowed}, got {obj}"),
                name,
                allowed,
                obj,
            )
        } else {
            PyTypeError::new_err(format!("{name} must be a real number, got {}", kind(obj)))
        }
    })
}

/// A finite real number.
pub fn finite(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    let v = real(obj, name)?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(parameter(
            format!("{name} must be finite, got {v}"),
            name,
            "finite",
            Some(v),
            None,
        ))
    }
}

/// `N` finite real numbers from a sequence (a tuple, list or array; not a
/// string).
pub fn finite_n<const N: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; N]> {
    // The common case, a tuple of N finite Python floats (a pose a loop
    // passes every step), read without the general path's list of items and
    // per-item type checks; anything else, non-finite values included, takes
    // the general path and its message.
    if let Ok(t) = obj.cast_exact::<PyTuple>() {
        if t.len() == N {
            let mut out = [0.0; N];
            let mut ok = true;
            for (o, item) in out.iter_mut().zip(t.iter()) {
                match item.cast_exact::<PyFloat>() {
                    Ok(f) if f.value().is_finite() => *o = f.value(),
                    _ => {
                        ok = false;
                        break;
                    }
                }
            }
            if ok {
                return Ok(out);
            }
        }
    }
    let refused = || {
        let allowed = format!("a sequence of {N} finite numbers");
        parameter_obj(
            format!("{name} must be {allowed}, got {obj}"),
            name,
            &allowed,
            obj,
        )
    };
    if obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyBytes>() {
        return Err(refused());
    }
    let items: Vec<Bound<'_, PyAny>> = obj.extract().map_err(|_| refused())?;
    if items.len() != N {
        return Err(refused());
    }
    let mut out = [0.0; N];
    for (o, item) in out.iter_mut().zip(&items) {
        *o = finite(item, name).map_err(|_| refused())?;
    }
    Ok(out)
}

/// A bool (Python's, or NumPy's `bool_`), not any truthy object.
pub fn flag(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<bool> {
    if obj.is_instance_of::<PyBool>() {
        return obj.extract();
    }
    let numpy_bool = obj
        .get_type()
        .name()
        .is_ok_and(|n| matches!(n.to_string().as_str(), "bool" | "bool_"));
    if numpy_bool {
        if let Ok(b) = obj.call_method0("__bool__").and_then(|b| b.extract()) {
            return Ok(b);
        }
    }
    Err(PyTypeError::new_err(format!(
        "{name} must be a bool, got {}",
        kind(obj)
    )))
}

/// Values computed from accepted arguments that still overflowed.
pub fn finite_out<const N: usize>(values: [f64; N], names: &str) -> PyResult<[f64; N]> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(values)
    } else {
        Err(overflow(names))
    }
}
