//! NumPy in and out: shape checks and the float32/float64 dispatch.

use nalgebra::SVector;
use numpy::{
    Element, PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Calls a generic `fn::<T>(args)` for a [`crate::dtype::Dtype`].
macro_rules! dispatch {
    ($dtype:expr, $f:ident ( $($arg:expr),* $(,)? )) => {
        match $dtype {
            $crate::dtype::Dtype::F64 => $f::<f64>($($arg),*),
            $crate::dtype::Dtype::F32 => $f::<f32>($($arg),*),
        }
    };
}
pub(crate) use dispatch;

/// Rows of an (n, N) array of `T` as vectors.
pub fn read_rows<T: Element + nalgebra::Scalar + Copy, const N: usize>(
    obj: &Bound<'_, PyAny>,
    name: &str,
) -> PyResult<Vec<SVector<T, N>>> {
    let arr: PyReadonlyArray2<'_, T> = obj.extract().map_err(|_| {
        PyValueError::new_err(format!("{name} must be a 2-D array of the run's dtype"))
    })?;
    let shape = arr.shape();
    if shape[1] != N {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape (n, {N}), got {shape:?}"
        )));
    }
    let view = arr.as_array();
    Ok(view
        .rows()
        .into_iter()
        .map(|r| SVector::<T, N>::from_fn(|i, _| r[i]))
        .collect())
}

/// An (n,) array of `T`.
pub fn read_vec<T: Element + Copy>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<T>> {
    let arr: PyReadonlyArray1<'_, T> = obj.extract().map_err(|_| {
        PyValueError::new_err(format!("{name} must be a 1-D array of the run's dtype"))
    })?;
    Ok(arr.as_array().to_vec())
}

/// Checks that batch arguments agree in length.
pub fn same_len(lens: &[(&str, usize)]) -> PyResult<usize> {
    let n = lens[0].1;
    for (name, len) in lens {
        if *len != n {
            return Err(PyValueError::new_err(format!(
                "{name} has {len} rows but {} has {n}",
                lens[0].0
            )));
        }
    }
    Ok(n)
}

/// Flattened row-major data as an (n, cols) array.
pub fn to_array2<'py, T: Element>(
    py: Python<'py>,
    data: Vec<T>,
    cols: usize,
) -> PyResult<Bound<'py, PyAny>> {
    let n = data.len() / cols;
    Ok(PyArray1::from_vec(py, data).reshape([n, cols])?.into_any())
}

/// A fixed-length row of numbers: a nalgebra vector or one of the core's
/// named wrappers of one (a pose, an error, body or wheel speeds).
pub trait Row<T> {
    /// The row's length.
    const COLS: usize;
    /// The row's values, in order.
    fn values(&self) -> &[T];
}

impl<T: nalgebra::Scalar, const N: usize> Row<T> for SVector<T, N> {
    const COLS: usize = N;
    fn values(&self) -> &[T] {
        self.as_slice()
    }
}

macro_rules! wrapped_row {
    ($($name:ident: $n:literal),+) => {$(
        impl<T: nalgebra::Scalar> Row<T> for ddmr_core::$name<T> {
            const COLS: usize = $n;
            fn values(&self) -> &[T] {
                self.as_slice()
            }
        }
    )+};
}
wrapped_row!(Pose: 3, TrackingError: 3, BodySpeed: 2, WheelSpeeds: 2);

/// Rows as an (n, COLS) array.
pub fn rows_to_array<'py, T: Element + Copy, R: Row<T>>(
    py: Python<'py>,
    rows: &[R],
) -> PyResult<Bound<'py, PyAny>> {
    let data: Vec<T> = rows
        .iter()
        .flat_map(|r| r.values().iter().copied())
        .collect();
    to_array2(py, data, R::COLS)
}
