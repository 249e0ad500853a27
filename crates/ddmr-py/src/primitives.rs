//! Each core function on its own, over batches of rows.
//!
//! These exist so that the NumPy reference and the tests can compare every
//! equation of the core separately (bit for bit), and so that users can
//! build their own loops. The libm functions are the only core code the
//! reference calls: see `docs/parity.md`.

use crate::arrays::{dispatch, read_rows, read_vec, rows_to_array, same_len, to_array2};
use crate::classes::{extract_law, Gains, Robot, Trajectory};
use crate::errors::IntoPy;
use ddmr_core::{integrate, kinematics, math, saturation, tracking, Real};
use numpy::{Element, PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::prelude::*;
use pyo3::types::PyDict;

trait Scalar: Real + Element + crate::sampled::Pick {}
impl<T: Real + Element + crate::sampled::Pick> Scalar for T {}

pub(crate) fn robot_t<T: Real>(r: &Robot) -> PyResult<ddmr_core::Robot<T>> {
    r.0.cast::<T>().py()
}

fn elementwise<'py, T: Scalar>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    f: impl Fn(T) -> T,
) -> PyResult<Bound<'py, PyAny>> {
    let a: PyReadonlyArrayDyn<'py, T> = x.extract()?;
    Ok(PyArrayDyn::from_owned_array(py, a.as_array().mapv(f)).into_any())
}

fn sin_t<'py, T: Scalar>(py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    elementwise::<T>(py, x, math::sin)
}
fn cos_t<'py, T: Scalar>(py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    elementwise::<T>(py, x, math::cos)
}

fn atan2_t<'py, T: Scalar>(
    py: Python<'py>,
    y: &Bound<'py, PyAny>,
    x: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let y: PyReadonlyArrayDyn<'py, T> = y.extract()?;
    let x: PyReadonlyArrayDyn<'py, T> = x.extract()?;
    let (y, x) = (y.as_array(), x.as_array());
    if y.shape() != x.shape() {
        return Err(pyo3::exceptions::PyValueError::new_err(
            "y and x must have the same shape",
        ));
    }
    let mut out = y.to_owned();
    out.zip_mut_with(&x, |a, &b| *a = math::atan2(*a, b));
    Ok(PyArrayDyn::from_owned_array(py, out).into_any())
}

/// The core's libm `sin`, elementwise: the reference's only route to it.
#[pyfunction]
fn libm_sin<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    dtype: &str,
) -> PyResult<Bound<'py, PyAny>> {
    dispatch!(dtype, sin_t(py, x))
}

/// The core's libm `cos`, elementwise.
#[pyfunction]
fn libm_cos<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    dtype: &str,
) -> PyResult<Bound<'py, PyAny>> {
    dispatch!(dtype, cos_t(py, x))
}

/// The core's libm `atan2(y, x)`, elementwise.
#[pyfunction]
fn libm_atan2<'py>(
    py: Python<'py>,
    y: &Bound<'py, PyAny>,
    x: &Bound<'py, PyAny>,
    dtype: &str,
) -> PyResult<Bound<'py, PyAny>> {
    dispatch!(dtype, atan2_t(py, y, x))
}

fn wrap_angle_t<'py, T: Scalar>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    elementwise::<T>(py, a, tracking::wrap_angle)
}

#[pyfunction]
fn wrap_angle<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    dtype: &str,
) -> PyResult<Bound<'py, PyAny>> {
    dispatch!(dtype, wrap_angle_t(py, a))
}

fn tracking_error_t<'py, T: Scalar>(
    py: Python<'py>,
    q_ref: &Bound<'py, PyAny>,
    q: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let r = read_rows::<T, 3>(q_ref, "q_ref")?;
    let q = read_rows::<T, 3>(q, "q")?;
    same_len(&[("q_ref", r.len()), ("q", q.len())])?;
    let e: Vec<_> = r
        .iter()
        .zip(&q)
        .map(|(r, q)| tracking::tracking_error(&(*r).into(), &(*q).into()))
        .collect();
    rows_to_array(py, &e)
}

#[pyfunction]
fn tracking_error<'py>(
    py: Python<'py>,
    q_ref: &Bound<'py, PyAny>,
    q: &Bound<'py, PyAny>,
    dtype: &str,
) -> PyResult<Bound<'py, PyAny>> {
    dispatch!(dtype, tracking_error_t(py, q_ref, q))
}

fn unicycle_rk4_t<'py, T: Scalar>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    u: &Bound<'py, PyAny>,
    dt: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let q = read_rows::<T, 3>(q, "q")?;
    let u = read_rows::<T, 2>(u, "u")?;
    let dt = read_vec::<T>(dt, "dt")?;
    same_len(&[("q", q.len()), ("u", u.len()), ("dt", dt.len())])?;
    let out: Vec<_> = (0..q.len())
        .map(|i| integrate::rk4_step(&kinematics::Unicycle, &q[i], &u[i].into(), dt[i]))
        .collect();
    rows_to_array(py, &out)
}

#[pyfunction]
fn unicycle_rk4<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    u: &Bound<'py, PyAny>,
    dt: &Bound<'py, PyAny>,
    dtype: &str,
) -> PyResult<Bound<'py, PyAny>> {
    dispatch!(dtype, unicycle_rk4_t(py, q, u, dt))
}

fn body_to_wheels_t<'py, T: Scalar>(
    py: Python<'py>,
    robot: &Robot,
    u: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let robot = robot_t::<T>(robot)?;
    let u = read_rows::<T, 2>(u, "u")?;
    let w: Vec<_> = u
        .iter()
        .map(|u| kinematics::body_to_wheels(&robot, &(*u).into()))
        .collect();
    rows_to_array(py, &w)
}

#[pyfunction]
fn body_to_wheels<'py>(
    py: Python<'py>,
    robot: PyRef<'py, Robot>,
    u: &Bound<'py, PyAny>,
    dtype: &str,
) -> PyResult<Bound<'py, PyAny>> {
    dispatch!(dtype, body_to_wheels_t(py, &robot, u))
}

fn wheels_to_body_t<'py, T: Scalar>(
    py: Python<'py>,
    robot: &Robot,
    w: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let robot = robot_t::<T>(robot)?;
    let w = read_rows::<T, 2>(w, "wheels")?;
    let u: Vec<_> = w
        .iter()
        .map(|w| kinematics::wheels_to_body(&robot, &(*w).into()))
        .collect();
    rows_to_array(py, &u)
}

#[pyfunction]
fn wheels_to_body<'py>(
    py: Python<'py>,
    robot: PyRef<'py, Robot>,
    wheels: &Bound<'py, PyAny>,
    dtype: &str,
) -> PyResult<Bound<'py, PyAny>> {
    dispatch!(dtype, wheels_to_body_t(py, &robot, wheels))
}

fn saturate_t<'py, T: Scalar>(
    py: Python<'py>,
    robot: &Robot,
    wheels: &Bound<'py, PyAny>,
) -> PyResult<(Bound<'py, PyAny>, Vec<bool>)> {
    let limit = robot_t::<T>(robot)?.max_wheel_speed();
    let w = read_rows::<T, 2>(wheels, "wheels")?;
    let (out, sat): (Vec<_>, Vec<bool>) = w
        .iter()
        .map(|w| saturation::saturate(&(*w).into(), limit))
        .unzip();
    Ok((rows_to_array(py, &out)?, sat))
}

/// Curvature-keeping saturation at the robot's wheel limit; returns
/// (wheels, saturated flags).
#[pyfunction]
fn saturate<'py>(
    py: Python<'py>,
    robot: PyRef<'py, Robot>,
    wheels: &Bound<'py, PyAny>,
    dtype: &str,
) -> PyResult<(Bound<'py, PyAny>, Vec<bool>)> {
    dispatch!(dtype, saturate_t(py, &robot, wheels))
}

fn gains_at_t<'py, T: Scalar>(
    py: Python<'py>,
    gains: &Gains,
    v_r: &Bound<'py, PyAny>,
    w_r: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let g = gains.0.cast::<T>().py()?;
    let v = read_vec::<T>(v_r, "v_r")?;
    let w = read_vec::<T>(w_r, "w_r")?;
    same_len(&[("v_r", v.len()), ("w_r", w.len())])?;
    let data: Vec<T> = v
        .iter()
        .zip(&w)
        .flat_map(|(&v, &w)| {
            let k = g.at(v, w);
            [k.k1, k.k2, k.k3]
        })
        .collect();
    to_array2(py, data, 3)
}

/// (k1, k2, k3) rows for each (v_r, ω_r).
#[pyfunction]
fn gains_at<'py>(
    py: Python<'py>,
    gains: PyRef<'py, Gains>,
    v_r: &Bound<'py, PyAny>,
    w_r: &Bound<'py, PyAny>,
    dtype: &str,
) -> PyResult<Bound<'py, PyAny>> {
    dispatch!(dtype, gains_at_t(py, &gains, v_r, w_r))
}

fn law_command_t<'py, T: Scalar>(
    py: Python<'py>,
    law: &Bound<'py, PyAny>,
    e: &Bound<'py, PyAny>,
    v_r: &Bound<'py, PyAny>,
    w_r: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let law = extract_law(law)?.cast::<T>().py()?;
    let e = read_rows::<T, 3>(e, "e")?;
    let v = read_vec::<T>(v_r, "v_r")?;
    let w = read_vec::<T>(w_r, "w_r")?;
    same_len(&[("e", e.len()), ("v_r", v.len()), ("w_r", w.len())])?;
    let u: Vec<_> = (0..e.len())
        .map(|i| law.command(&e[i].into(), v[i], w[i]))
        .collect();
    rows_to_array(py, &u)
}

/// The law's (v, ω) demand for each row of tracking errors and reference speeds.
#[pyfunction]
fn law_command<'py>(
    py: Python<'py>,
    law: &Bound<'py, PyAny>,
    e: &Bound<'py, PyAny>,
    v_r: &Bound<'py, PyAny>,
    w_r: &Bound<'py, PyAny>,
    dtype: &str,
) -> PyResult<Bound<'py, PyAny>> {
    dispatch!(dtype, law_command_t(py, law, e, v_r, w_r))
}

/// Rows (x_r, y_r, θ_r, v_r, ω_r) of `traj` at each of `times`, sampled by `at`.
fn sample_rows<'py, T: Scalar, U: Copy>(
    py: Python<'py>,
    traj: &Trajectory,
    times: &[U],
    at: impl Fn(&ddmr_core::reference::Source<'_, T>, U) -> ddmr_core::trajectory::RefPoint<T>,
) -> PyResult<Bound<'py, PyAny>> {
    let prepared = traj.0.prepare::<T>()?;
    let src = prepared.source();
    let data: Vec<T> = times
        .iter()
        .flat_map(|&t| {
            let r = at(&src, t);
            [r.pose[0], r.pose[1], r.pose[2], r.v, r.w]
        })
        .collect();
    to_array2(py, data, 5)
}

fn trajectory_sample_t<'py, T: Scalar>(
    py: Python<'py>,
    traj: &Trajectory,
    t: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    use ddmr_core::reference::Reference;
    sample_rows(py, traj, &read_vec::<T>(t, "t")?, |s, t| s.sample(t))
}

/// Rows (x_r, y_r, θ_r, v_r, ω_r) at each time.
#[pyfunction]
fn trajectory_sample<'py>(
    py: Python<'py>,
    trajectory: PyRef<'py, Trajectory>,
    t: &Bound<'py, PyAny>,
    dtype: &str,
) -> PyResult<Bound<'py, PyAny>> {
    dispatch!(dtype, trajectory_sample_t(py, &trajectory, t))
}

fn trajectory_sample_clock_t<'py, T: Scalar>(
    py: Python<'py>,
    traj: &Trajectory,
    t: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    use ddmr_core::reference::Reference;
    sample_rows::<T, f64>(py, traj, &read_vec::<f64>(t, "t")?, |s, t| {
        s.sample_clock(t)
    })
}

/// Rows (x_r, y_r, θ_r, v_r, ω_r) at each float64 clock time, as a
/// controller's `step_at` samples them (the phase wrapped in f64 first).
#[pyfunction]
fn trajectory_sample_clock<'py>(
    py: Python<'py>,
    trajectory: PyRef<'py, Trajectory>,
    t: &Bound<'py, PyAny>,
    dtype: &str,
) -> PyResult<Bound<'py, PyAny>> {
    dispatch!(dtype, trajectory_sample_clock_t(py, &trajectory, t))
}

/// The controller of one call; it borrows `prepared`'s samples.
fn controller_t<'a, T: Scalar>(
    robot: &Robot,
    law: &Bound<'_, PyAny>,
    prepared: &'a crate::sampled::Prepared<T>,
    dt: f64,
) -> PyResult<ddmr_core::Controller<T, ddmr_core::reference::Source<'a, T>>> {
    ddmr_core::Controller::with_period(
        robot_t::<T>(robot)?,
        extract_law(law)?.cast::<T>().py()?,
        prepared.source(),
        dt,
    )
    .py()
}

/// One command per row: `step(i)` decides row i.
fn commands<'py, T: Scalar>(
    py: Python<'py>,
    n: usize,
    step: impl Fn(usize) -> Result<ddmr_core::controller::Command<T>, ddmr_core::Error>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut cmds = Vec::with_capacity(n);
    for i in 0..n {
        let c = step(i).map_err(|e| crate::errors::to_py_at(i, e))?;
        cmds.push(c);
    }
    let d = PyDict::new(py);
    let refs: Vec<T> = cmds
        .iter()
        .flat_map(|c| {
            [
                c.reference.pose[0],
                c.reference.pose[1],
                c.reference.pose[2],
                c.reference.v,
                c.reference.w,
            ]
        })
        .collect();
    d.set_item("reference", to_array2(py, refs, 5)?)?;
    d.set_item(
        "e",
        rows_to_array(py, &cmds.iter().map(|c| c.error).collect::<Vec<_>>())?,
    )?;
    d.set_item(
        "u_cmd",
        rows_to_array(py, &cmds.iter().map(|c| c.demand).collect::<Vec<_>>())?,
    )?;
    d.set_item(
        "wheel",
        rows_to_array(py, &cmds.iter().map(|c| c.wheels).collect::<Vec<_>>())?,
    )?;
    d.set_item(
        "saturated",
        cmds.iter().map(|c| c.saturated).collect::<Vec<_>>(),
    )?;
    Ok(d)
}

fn controller_step_t<'py, T: Scalar>(
    py: Python<'py>,
    robot: &Robot,
    law: &Bound<'py, PyAny>,
    trajectory: &Trajectory,
    dt: f64,
    q: &Bound<'py, PyAny>,
    t: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let prepared = trajectory.0.prepare::<T>()?;
    let ctl = controller_t::<T>(robot, law, &prepared, dt)?;
    let q = read_rows::<T, 3>(q, "q")?;
    let t = read_vec::<T>(t, "t")?;
    let n = same_len(&[("q", q.len()), ("t", t.len())])?;
    commands(py, n, |i| ctl.step(&q[i].into(), t[i]))
}

fn controller_step_at_t<'py, T: Scalar>(
    py: Python<'py>,
    robot: &Robot,
    law: &Bound<'py, PyAny>,
    trajectory: &Trajectory,
    dt: f64,
    q: &Bound<'py, PyAny>,
    k: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let prepared = trajectory.0.prepare::<T>()?;
    let ctl = controller_t::<T>(robot, law, &prepared, dt)?;
    let q = read_rows::<T, 3>(q, "q")?;
    let k = read_vec::<u64>(k, "k")?;
    let n = same_len(&[("q", q.len()), ("k", k.len())])?;
    commands(py, n, |i| ctl.step_at(&q[i].into(), k[i]))
}

/// One controller step per row of (q, k) at step k of a loop of period dt:
/// the firmware's call (`Controller::step_at`, its clock exact for days).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn controller_step_at<'py>(
    py: Python<'py>,
    robot: PyRef<'py, Robot>,
    law: &Bound<'py, PyAny>,
    trajectory: PyRef<'py, Trajectory>,
    dt: f64,
    q: &Bound<'py, PyAny>,
    k: &Bound<'py, PyAny>,
    dtype: &str,
) -> PyResult<Bound<'py, PyDict>> {
    dispatch!(
        dtype,
        controller_step_at_t(py, &robot, law, &trajectory, dt, q, k)
    )
}

/// One controller step per row of (q, t): the firmware's call, batched.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn controller_step<'py>(
    py: Python<'py>,
    robot: PyRef<'py, Robot>,
    law: &Bound<'py, PyAny>,
    trajectory: PyRef<'py, Trajectory>,
    dt: f64,
    q: &Bound<'py, PyAny>,
    t: &Bound<'py, PyAny>,
    dtype: &str,
) -> PyResult<Bound<'py, PyDict>> {
    dispatch!(
        dtype,
        controller_step_t(py, &robot, law, &trajectory, dt, q, t)
    )
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(libm_sin, m)?)?;
    m.add_function(wrap_pyfunction!(libm_cos, m)?)?;
    m.add_function(wrap_pyfunction!(libm_atan2, m)?)?;
    m.add_function(wrap_pyfunction!(wrap_angle, m)?)?;
    m.add_function(wrap_pyfunction!(tracking_error, m)?)?;
    m.add_function(wrap_pyfunction!(unicycle_rk4, m)?)?;
    m.add_function(wrap_pyfunction!(body_to_wheels, m)?)?;
    m.add_function(wrap_pyfunction!(wheels_to_body, m)?)?;
    m.add_function(wrap_pyfunction!(saturate, m)?)?;
    m.add_function(wrap_pyfunction!(gains_at, m)?)?;
    m.add_function(wrap_pyfunction!(law_command, m)?)?;
    m.add_function(wrap_pyfunction!(trajectory_sample, m)?)?;
    m.add_function(wrap_pyfunction!(trajectory_sample_clock, m)?)?;
    m.add_function(wrap_pyfunction!(controller_step, m)?)?;
    m.add_function(wrap_pyfunction!(controller_step_at, m)?)?;
    Ok(())
}
