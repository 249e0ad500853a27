//! One row of a primitive, checked and computed in one call.
//!
//! The array primitives check their arguments with NumPy (`ddmr._args`):
//! a dozen small-array operations (asarray, astype under errstate, isfinite,
//! all, broadcast, stack) that cost tens of microseconds, all overhead for a
//! single row. For a row of plain numbers, which `ddmr.primitives` sends
//! here, the same checks run in Rust: each value is cast to the call's
//! dtype as NumPy's `astype` casts it (f64 to f32 rounds to nearest even)
//! and refused, with the array path's message and fields, if it is not
//! finite there; the result comes from the same core function, so its bits
//! are those of the array path.

use crate::arrays::dispatch;
use crate::classes::Robot;
use crate::errors::{overflow, parameter, parameter_obj};
use crate::primitives::robot_t;
use ddmr_core::{integrate, kinematics, tracking, BodySpeed, Pose, Real, WheelSpeeds};
use nalgebra::SVector;
use numpy::{Element, PyArray1};
use pyo3::prelude::*;

/// `x` in `T`, or the array path's refusal of a non-finite element.
fn finite_in<T: Real>(name: &str, x: f64, dtype: crate::dtype::Dtype) -> PyResult<T> {
    let v = T::of_f64(x);
    if v.finite() {
        Ok(v)
    } else {
        Err(parameter(
            format!("{name} must be finite (in {dtype}), got a NaN or infinite element"),
            name,
            &format!("finite (in {dtype})"),
            Some(v.widen()),
            None,
        ))
    }
}

fn vector<T: Real, const N: usize>(
    name: &str,
    x: [f64; N],
    dtype: crate::dtype::Dtype,
) -> PyResult<SVector<T, N>> {
    let mut out = SVector::<T, N>::zeros();
    for (o, &v) in out.iter_mut().zip(&x) {
        *o = finite_in(name, v, dtype)?;
    }
    Ok(out)
}

/// The result as a 1-D array, or the array path's refusal of an overflow.
fn result<'py, T: Real + Element, const N: usize>(
    py: Python<'py>,
    names: &str,
    x: SVector<T, N>,
) -> PyResult<Bound<'py, PyArray1<T>>> {
    if x.iter().all(|v| v.finite()) {
        Ok(PyArray1::from_slice(py, x.as_slice()))
    } else {
        Err(overflow(names))
    }
}

fn unicycle_rk4_t<'py, T: Real + Element>(
    py: Python<'py>,
    q: [f64; 3],
    v: f64,
    w: f64,
    dt: &Bound<'py, PyAny>,
    d: crate::dtype::Dtype,
) -> PyResult<Bound<'py, PyAny>> {
    let q = Pose::from(vector::<T, 3>("q", q, d)?);
    let u = BodySpeed::new(finite_in("v", v, d)?, finite_in("w", w, d)?);
    let h = finite_in::<T>("dt", dt.extract()?, d)?;
    if h <= T::ZERO {
        // The array path words this with the argument's repr.
        return Err(parameter_obj(
            format!("dt must be finite and > 0, got {}", dt.repr()?),
            "dt",
            "finite and > 0",
            dt,
        ));
    }
    let out = integrate::rk4_step(&kinematics::Unicycle, &q, &u, h);
    Ok(result(py, "q, v, w, dt", SVector::from(out))?.into_any())
}

/// `unicycle_rk4` for one pose and scalar v, ω, dt: a (3,) array.
#[pyfunction]
fn unicycle_rk4_one<'py>(
    py: Python<'py>,
    q: [f64; 3],
    v: f64,
    w: f64,
    dt: &Bound<'py, PyAny>,
    dtype: crate::dtype::Dtype,
) -> PyResult<Bound<'py, PyAny>> {
    dispatch!(dtype, unicycle_rk4_t(py, q, v, w, dt, dtype))
}

fn tracking_error_t<'py, T: Real + Element>(
    py: Python<'py>,
    q_ref: [f64; 3],
    q: [f64; 3],
    d: crate::dtype::Dtype,
) -> PyResult<Bound<'py, PyAny>> {
    let r = Pose::from(vector::<T, 3>("q_ref", q_ref, d)?);
    let q = Pose::from(vector::<T, 3>("q", q, d)?);
    let e = tracking::tracking_error(&r, &q);
    Ok(result(py, "q_ref, q", SVector::from(e))?.into_any())
}

/// `tracking_error` for one pair of poses: a (3,) array.
#[pyfunction]
fn tracking_error_one<'py>(
    py: Python<'py>,
    q_ref: [f64; 3],
    q: [f64; 3],
    dtype: crate::dtype::Dtype,
) -> PyResult<Bound<'py, PyAny>> {
    dispatch!(dtype, tracking_error_t(py, q_ref, q, dtype))
}

fn body_to_wheels_t<'py, T: Real + Element>(
    py: Python<'py>,
    robot: &Robot,
    u: [f64; 2],
    d: crate::dtype::Dtype,
) -> PyResult<Bound<'py, PyAny>> {
    let u = BodySpeed::from(vector::<T, 2>("u", u, d)?);
    let robot = robot_t::<T>(robot)?;
    let wheels = kinematics::body_to_wheels(&robot, &u);
    Ok(result(py, "u", SVector::from(wheels))?.into_any())
}

/// `body_to_wheels` for one (v, ω): a (2,) array.
#[pyfunction]
fn body_to_wheels_one<'py>(
    py: Python<'py>,
    robot: PyRef<'py, Robot>,
    u: [f64; 2],
    dtype: crate::dtype::Dtype,
) -> PyResult<Bound<'py, PyAny>> {
    dispatch!(dtype, body_to_wheels_t(py, &robot, u, dtype))
}

fn wheels_to_body_t<'py, T: Real + Element>(
    py: Python<'py>,
    robot: &Robot,
    w: [f64; 2],
    d: crate::dtype::Dtype,
) -> PyResult<Bound<'py, PyAny>> {
    let w = WheelSpeeds::from(vector::<T, 2>("wheels", w, d)?);
    let robot = robot_t::<T>(robot)?;
    let u = kinematics::wheels_to_body(&robot, &w);
    Ok(result(py, "wheels", SVector::from(u))?.into_any())
}

/// `wheels_to_body` for one (θ̇_R, θ̇_L): a (2,) array.
#[pyfunction]
fn wheels_to_body_one<'py>(
    py: Python<'py>,
    robot: PyRef<'py, Robot>,
    wheels: [f64; 2],
    dtype: crate::dtype::Dtype,
) -> PyResult<Bound<'py, PyAny>> {
    dispatch!(dtype, wheels_to_body_t(py, &robot, wheels, dtype))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(unicycle_rk4_one, m)?)?;
    m.add_function(wrap_pyfunction!(tracking_error_one, m)?)?;
    m.add_function(wrap_pyfunction!(body_to_wheels_one, m)?)?;
    m.add_function(wrap_pyfunction!(wheels_to_body_one, m)?)?;
    Ok(())
}
