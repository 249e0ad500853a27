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

/// A `#[pyfunction]` taking a trailing `dtype`, from a body generic in the
/// scalar `T`: the function is written once and run in the dtype the
/// caller names.
macro_rules! by_dtype {
    (
        $(#[$doc:meta])*
        fn $name:ident<$py:lifetime, $t:ident>($pyv:ident $(, $arg:ident : $ty:ty)* $(,)?)
            -> $ret:ty $body:block
    ) => {
        $(#[$doc])*
        #[pyfunction]
        #[allow(clippy::too_many_arguments)]
        fn $name<$py>(
            $pyv: Python<$py>,
            $($arg: $ty,)*
            dtype: crate::dtype::Dtype,
        ) -> PyResult<$ret> {
            fn go<$py, $t: Scalar>($pyv: Python<$py>, $($arg: $ty),*) -> PyResult<$ret> $body
            dispatch!(dtype, go($pyv, $($arg),*))
        }
    };
}

by_dtype! {
    /// The core's libm `sin`, elementwise: the reference's only route to it.
    fn libm_sin<'py, T>(py, x: &Bound<'py, PyAny>) -> Bound<'py, PyAny> {
        elementwise::<T>(py, x, math::sin)
    }
}

by_dtype! {
    /// The core's libm `cos`, elementwise.
    fn libm_cos<'py, T>(py, x: &Bound<'py, PyAny>) -> Bound<'py, PyAny> {
        elementwise::<T>(py, x, math::cos)
    }
}

by_dtype! {
    /// The core's libm `atan2(y, x)`, elementwise.
    fn libm_atan2<'py, T>(py, y: &Bound<'py, PyAny>, x: &Bound<'py, PyAny>) -> Bound<'py, PyAny> {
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
}

by_dtype! {
    /// The core's angle wrapping into (−π, π], elementwise.
    fn wrap_angle<'py, T>(py, a: &Bound<'py, PyAny>) -> Bound<'py, PyAny> {
        elementwise::<T>(py, a, tracking::wrap_angle)
    }
}

by_dtype! {
    /// The tracking error, eq. (10), for each row of (q_ref, q).
    fn tracking_error<'py, T>(py, q_ref: &Bound<'py, PyAny>, q: &Bound<'py, PyAny>)
        -> Bound<'py, PyAny>
    {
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
}

by_dtype! {
    /// One RK4 step of the unicycle for each row of (q, u, dt).
    fn unicycle_rk4<'py, T>(
        py,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
        dt: &Bound<'py, PyAny>,
    ) -> Bound<'py, PyAny> {
        let q = read_rows::<T, 3>(q, "q")?;
        let u = read_rows::<T, 2>(u, "u")?;
        let dt = read_vec::<T>(dt, "dt")?;
        same_len(&[("q", q.len()), ("u", u.len()), ("dt", dt.len())])?;
        let out: Vec<_> = (0..q.len())
            .map(|i| integrate::rk4_step(&kinematics::Unicycle, &q[i], &u[i].into(), dt[i]))
            .collect();
        rows_to_array(py, &out)
    }
}

by_dtype! {
    /// Wheel speeds (right, left) for each body-speed row (v, ω).
    fn body_to_wheels<'py, T>(py, robot: PyRef<'py, Robot>, u: &Bound<'py, PyAny>)
        -> Bound<'py, PyAny>
    {
        let robot = robot_t::<T>(&robot)?;
        let u = read_rows::<T, 2>(u, "u")?;
        let w: Vec<_> = u
            .iter()
            .map(|u| kinematics::body_to_wheels(&robot, &(*u).into()))
            .collect();
        rows_to_array(py, &w)
    }
}

by_dtype! {
    /// Body speeds (v, ω) for each wheel-speed row (right, left).
    fn wheels_to_body<'py, T>(py, robot: PyRef<'py, Robot>, wheels: &Bound<'py, PyAny>)
        -> Bound<'py, PyAny>
    {
        let robot = robot_t::<T>(&robot)?;
        let w = read_rows::<T, 2>(wheels, "wheels")?;
        let u: Vec<_> = w
            .iter()
            .map(|w| kinematics::wheels_to_body(&robot, &(*w).into()))
            .collect();
        rows_to_array(py, &u)
    }
}

by_dtype! {
    /// Curvature-keeping saturation at the robot's wheel limit; returns
    /// (wheels, saturated flags).
    fn saturate<'py, T>(py, robot: PyRef<'py, Robot>, wheels: &Bound<'py, PyAny>)
        -> (Bound<'py, PyAny>, Vec<bool>)
    {
        let limit = robot_t::<T>(&robot)?.max_wheel_speed();
        let w = read_rows::<T, 2>(wheels, "wheels")?;
        let (out, sat): (Vec<_>, Vec<bool>) = w
            .iter()
            .map(|w| saturation::saturate(&(*w).into(), limit))
            .unzip();
        Ok((rows_to_array(py, &out)?, sat))
    }
}

by_dtype! {
    /// (k1, k2, k3) rows for each (v_r, ω_r).
    fn gains_at<'py, T>(
        py,
        gains: PyRef<'py, Gains>,
        v_r: &Bound<'py, PyAny>,
        w_r: &Bound<'py, PyAny>,
    ) -> Bound<'py, PyAny> {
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
}

by_dtype! {
    /// The law's (v, ω) demand for each row of tracking errors and reference speeds.
    fn law_command<'py, T>(
        py,
        law: &Bound<'py, PyAny>,
        e: &Bound<'py, PyAny>,
        v_r: &Bound<'py, PyAny>,
        w_r: &Bound<'py, PyAny>,
    ) -> Bound<'py, PyAny> {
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

by_dtype! {
    /// Rows (x_r, y_r, θ_r, v_r, ω_r) at each time.
    fn trajectory_sample<'py, T>(py, trajectory: PyRef<'py, Trajectory>, t: &Bound<'py, PyAny>)
        -> Bound<'py, PyAny>
    {
        use ddmr_core::reference::Reference;
        sample_rows(py, &trajectory, &read_vec::<T>(t, "t")?, |s, t| s.sample(t))
    }
}

by_dtype! {
    /// Rows (x_r, y_r, θ_r, v_r, ω_r) at each float64 clock time, as a
    /// controller's `step_at` samples them (the phase wrapped in f64 first).
    fn trajectory_sample_clock<'py, T>(
        py,
        trajectory: PyRef<'py, Trajectory>,
        t: &Bound<'py, PyAny>,
    ) -> Bound<'py, PyAny> {
        use ddmr_core::reference::Reference;
        sample_rows::<T, f64>(py, &trajectory, &read_vec::<f64>(t, "t")?, |s, t| {
            s.sample_clock(t)
        })
    }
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
    d.set_item(
        "q_ref",
        rows_to_array(py, &cmds.iter().map(|c| c.q_ref).collect::<Vec<_>>())?,
    )?;
    d.set_item(
        "u_ref",
        rows_to_array(py, &cmds.iter().map(|c| c.u_ref).collect::<Vec<_>>())?,
    )?;
    d.set_item(
        "e",
        rows_to_array(py, &cmds.iter().map(|c| c.e).collect::<Vec<_>>())?,
    )?;
    d.set_item(
        "u_cmd",
        rows_to_array(py, &cmds.iter().map(|c| c.u_cmd).collect::<Vec<_>>())?,
    )?;
    d.set_item(
        "wheel",
        rows_to_array(py, &cmds.iter().map(|c| c.wheel).collect::<Vec<_>>())?,
    )?;
    d.set_item(
        "saturated",
        cmds.iter().map(|c| c.saturated).collect::<Vec<_>>(),
    )?;
    Ok(d)
}

by_dtype! {
    /// One controller step per row of (q, k) at step k of a loop of period dt:
    /// the firmware's call (`Controller::step_at`, its clock exact for days).
    fn controller_step_at<'py, T>(
        py,
        robot: PyRef<'py, Robot>,
        law: &Bound<'py, PyAny>,
        trajectory: PyRef<'py, Trajectory>,
        dt: f64,
        q: &Bound<'py, PyAny>,
        k: &Bound<'py, PyAny>,
    ) -> Bound<'py, PyDict> {
        let prepared = trajectory.0.prepare::<T>()?;
        let ctl = controller_t::<T>(&robot, law, &prepared, dt)?;
        let q = read_rows::<T, 3>(q, "q")?;
        let k = read_vec::<u64>(k, "k")?;
        let n = same_len(&[("q", q.len()), ("k", k.len())])?;
        commands(py, n, |i| ctl.step_at(&q[i].into(), k[i]))
    }
}

by_dtype! {
    /// One controller step per row of (q, t): the firmware's call, batched.
    fn controller_step<'py, T>(
        py,
        robot: PyRef<'py, Robot>,
        law: &Bound<'py, PyAny>,
        trajectory: PyRef<'py, Trajectory>,
        dt: f64,
        q: &Bound<'py, PyAny>,
        t: &Bound<'py, PyAny>,
    ) -> Bound<'py, PyDict> {
        let prepared = trajectory.0.prepare::<T>()?;
        let ctl = controller_t::<T>(&robot, law, &prepared, dt)?;
        let q = read_rows::<T, 3>(q, "q")?;
        let t = read_vec::<T>(t, "t")?;
        let n = same_len(&[("q", q.len()), ("t", t.len())])?;
        commands(py, n, |i| ctl.step(&q[i].into(), t[i]))
    }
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
