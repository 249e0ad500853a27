//! `ddmr.Controller`: the core's fixed-rate step as an object a user's own
//! loop calls (a ROS node, a motor-driver loop), one tick at a time.
//!
//! The core controller is validated once, here, and then only stepped: the
//! per-call `controller_step` primitive rebuilds and re-validates it, which
//! is fine for the parity harness but not for a 100 Hz loop. The loop's state
//! (the tick counter and the last accepted command) is the core's
//! [`Ticks`]: this object only holds it, converted on the way out, so a
//! Python caller holds nothing but the object itself.

use crate::classes::{extract_law, Robot, Trajectory};
use crate::dtype::Dtype;
use crate::errors::IntoPy;
use crate::records::Columns;
use crate::sampled::{Pick, Prepared};
use ddmr_core::kinematics::wheels_to_body;
use ddmr_core::reference::{Reference, Source};
use ddmr_core::{Command, Controller as CoreController, Pose, Real, Ticks};
use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyIndexError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A wheel pair, right wheel first (the order of eq. (1) and of every
/// `(n, 2)` wheel array): unpacks as `right, left = pair`.
#[pyclass(frozen, module = "ddmr._core", name = "WheelPair")]
#[derive(Clone, Copy, PartialEq)]
pub struct WheelPair {
    /// Right wheel (rad/s).
    #[pyo3(get)]
    right: f64,
    /// Left wheel (rad/s).
    #[pyo3(get)]
    left: f64,
}

#[pymethods]
impl WheelPair {
    /// WheelPair(right, left): the right wheel first, in rad/s.
    #[new]
    #[pyo3(text_signature = "(right, left)")]
    fn new(right: f64, left: f64) -> Self {
        WheelPair { right, left }
    }
    fn __len__(&self) -> usize {
        2
    }
    fn __getitem__(&self, i: isize) -> PyResult<f64> {
        match i {
            0 | -2 => Ok(self.right),
            1 | -1 => Ok(self.left),
            _ => Err(PyIndexError::new_err(
                "WheelPair index must be 0 (right) or 1 (left)",
            )),
        }
    }
    fn __iter__(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let t = (self.right, self.left).into_pyobject(py)?;
        Ok(t.try_iter()?.into_any().unbind())
    }
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        if let Ok(o) = other.cast::<WheelPair>() {
            let o = o.get();
            return o.right == self.right && o.left == self.left;
        }
        other
            .extract::<(f64, f64)>()
            .is_ok_and(|(r, l)| r == self.right && l == self.left)
    }
    fn __repr__(&self) -> String {
        format!("WheelPair(right={:?}, left={:?})", self.right, self.left)
    }
}

/// One control step: the wheel command and what a firmware would log.
///
/// Field names match `ddmr.SimResult`'s arrays, so row k of a simulation
/// and the step at (q[k], t[k]) read alike. Values are Python floats; in a
/// float32 controller they are the float32 results, widened exactly.
#[pyclass(frozen, module = "ddmr._core", name = "ControlStep", get_all)]
#[derive(PartialEq)]
pub struct ControlStep {
    /// Time of the step (s).
    t: f64,
    /// Reference pose (x_r, y_r, θ_r) at t (m, m, rad).
    q_ref: (f64, f64, f64),
    /// Reference speeds (v_r, ω_r) at t (m/s, rad/s): the feed-forward.
    u_ref: (f64, f64),
    /// Tracking error (e1, e2, e3) in the robot frame, eq. (10) (m, m, rad).
    e: (f64, f64, f64),
    /// The law's body-speed demand (v, ω) before saturation (m/s, rad/s).
    u_cmd: (f64, f64),
    /// The wheel command after saturation, right first (rad/s).
    wheel: WheelPair,
    /// The body speeds (v, ω) the saturated wheel command produces on the
    /// controller's robot model (m/s, rad/s).
    u: (f64, f64),
    /// Whether the wheel-speed limit scaled the command down.
    saturated: bool,
}

#[pymethods]
impl ControlStep {
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<ControlStep>().is_ok_and(|o| o.get() == self)
    }

    fn __repr__(&self) -> String {
        format!(
            "ControlStep(t={:?}, wheel={}, saturated={})",
            self.t,
            self.wheel.__repr__(),
            if self.saturated { "True" } else { "False" }
        )
    }
}

fn widen3<T: Real>(v: &nalgebra::Vector3<T>) -> (f64, f64, f64) {
    (v[0].widen(), v[1].widen(), v[2].widen())
}
fn widen2<T: Real>(v: &nalgebra::Vector2<T>) -> (f64, f64) {
    (v[0].widen(), v[1].widen())
}

fn record<T: Real>(robot: &ddmr_core::Robot<T>, t: T, c: &Command<T>) -> ControlStep {
    let u = wheels_to_body(robot, &c.wheel);
    ControlStep {
        t: t.widen(),
        q_ref: widen3(&c.q_ref),
        u_ref: (c.u_ref[0].widen(), c.u_ref[1].widen()),
        e: widen3(&c.e),
        u_cmd: widen2(&c.u_cmd),
        wheel: WheelPair {
            right: c.wheel[0].widen(),
            left: c.wheel[1].widen(),
        },
        u: widen2(&u),
        saturated: c.saturated,
    }
}

/// The core controller in the scalar type the user chose. The variants
/// differ in size only by the scalar's width (the LTV law's inline table),
/// and one lives per Python object, so boxing would buy nothing.
#[allow(clippy::large_enum_variant)]
enum Inner {
    F64(Parts<f64>),
    F32(Parts<f32>),
}

/// A core controller's parts, validated in the run's type; the controller
/// itself borrows the trajectory's sample buffers, so it is assembled (a
/// few copies, no checks that can fail) for each call.
struct Parts<T> {
    robot: ddmr_core::Robot<T>,
    law: ddmr_core::Law<T>,
    trajectory: Prepared<T>,
    /// The period exactly as given: the clock k·dt is counted in `f64`.
    period: f64,
    /// For an analytic trajectory (nothing to borrow), the controller built
    /// once: assembling one copies the law (some kB with the LTV law's
    /// table), which was most of a `step` call's cost. The same core
    /// controller as [`Parts::controller`]'s, so the same bits.
    ready: Option<CoreController<T, ddmr_core::Trajectory<T>>>,
    /// The loop's steps and last command.
    ticks: Ticks<T>,
}

impl<T: Pick> Parts<T> {
    fn controller(&self) -> PyResult<CoreController<T, Source<'_, T>>> {
        assemble(&self.robot, &self.law, &self.trajectory, self.period)
    }

    /// The last accepted step, as Python sees it.
    fn last(&self) -> Option<ControlStep> {
        let (t, c) = self.ticks.last()?;
        Some(record(&self.robot, *t, c))
    }
}

fn assemble<'a, T: Pick>(
    robot: &ddmr_core::Robot<T>,
    law: &ddmr_core::Law<T>,
    trajectory: &'a Prepared<T>,
    period: f64,
) -> PyResult<CoreController<T, Source<'a, T>>> {
    CoreController::with_period(*robot, *law, trajectory.source(), period).py()
}

/// A batch's columns and its last command.
type Stepped<T> = (Columns<T>, Option<Command<T>>);

fn step_rows<T: Real + numpy::Element, R: Reference<T>>(
    ctl: &CoreController<T, R>,
    q: &[[f64; 3]],
    t: &[f64],
) -> Result<Stepped<T>, StepFail> {
    let mut r = Columns::try_with_capacity(t.len(), false).map_err(StepFail::Memory)?;
    let mut last = None;
    for (i, (q, &t64)) in q.iter().zip(t).enumerate() {
        let t = T::of_f64(t64);
        let pose = Pose::new(T::of_f64(q[0]), T::of_f64(q[1]), T::of_f64(q[2]));
        let c = ctl
            .step_clock(&pose, t64)
            .map_err(|e| StepFail::Row(i, e))?;
        let u = wheels_to_body(ctl.robot(), &c.wheel);
        r.push(t, &pose, &c, &u);
        last = Some(c);
    }
    Ok((r, last))
}

/// Why `step_rows` stopped.
enum StepFail {
    /// The columns did not fit in memory.
    Memory(PyErr),
    /// The core refused row `i`.
    Row(usize, ddmr_core::Error),
}

/// A tracking controller for your own loop: call `step(pose, t)` every
/// control period with the measured pose and send the wheel command.
///
/// Controller(robot, law, trajectory, dt=0.01, dtype=numpy.float64)
///
/// Args:
///     robot (Robot): the robot the controller assumes (wheel radius,
///         track, wheel-speed limit).
///     law (Gains | Law): the paper's law with these gains, or any Law.
///     trajectory (Trajectory): the reference to track.
///     dt (float): the control period Ts in s, finite and > 0; it sets the
///         time of a step taken without t (t = k·dt).
///     dtype: numpy.float64, or numpy.float32 (a Cortex-M4F's type).
///
/// Raises ValueError naming the argument and its allowed range.
/// `step` computes exactly what `ddmr.simulate` computes at each sample,
/// bit for bit: the same core function on the same inputs.
#[pyclass(module = "ddmr._core", name = "Controller")]
pub struct Controller {
    inner: Inner,
    robot: Robot,
    law: Py<PyAny>,
    trajectory: Py<Trajectory>,
    dtype: Dtype,
}

fn build<T: Pick>(
    robot: &Robot,
    law: ddmr_core::Law<f64>,
    traj: &Trajectory,
    dt: f64,
) -> PyResult<Parts<T>> {
    let mut parts = Parts {
        robot: robot.0.cast::<T>().py()?,
        law: law.cast::<T>().py()?,
        trajectory: traj.0.prepare::<T>()?,
        period: dt,
        ready: None,
        ticks: Ticks::new(),
    };
    parts.controller()?; // validates dt in the run's type
    if let Prepared::Analytic(a) = &parts.trajectory {
        parts.ready =
            Some(CoreController::with_period(parts.robot, parts.law, *a, parts.period).py()?);
    }
    Ok(parts)
}

impl Controller {
    fn step_one(&mut self, pose: (f64, f64, f64), t: Option<f64>) -> PyResult<ControlStep> {
        fn go<T: Pick>(
            parts: &mut Parts<T>,
            pose: (f64, f64, f64),
            t: Option<f64>,
        ) -> PyResult<ControlStep> {
            let q = Pose::new(T::of_f64(pose.0), T::of_f64(pose.1), T::of_f64(pose.2));
            // Its own clock is the core's step_at: the reference at the f64
            // clock k·dt, as ddmr.simulate and a firmware sample it.
            let (t, cmd) = match &parts.ready {
                Some(c) => parts.ticks.step(c, &q, t),
                None => {
                    let c = assemble(&parts.robot, &parts.law, &parts.trajectory, parts.period)?;
                    parts.ticks.step(&c, &q, t)
                }
            }
            .py()?;
            Ok(record(&parts.robot, t, &cmd))
        }
        match &mut self.inner {
            Inner::F64(c) => go(c, pose, t),
            Inner::F32(c) => go(c, pose, t),
        }
    }
}

#[pymethods]
impl Controller {
    #[new]
    #[pyo3(signature = (robot, law, trajectory, dt=None, dtype=None))]
    fn new(
        py: Python<'_>,
        robot: &Bound<'_, PyAny>,
        law: &Bound<'_, PyAny>,
        trajectory: &Bound<'_, PyAny>,
        dt: Option<&Bound<'_, PyAny>>,
        dtype: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let kind =
            |o: &Bound<'_, PyAny>| -> PyResult<String> { Ok(o.get_type().name()?.to_string()) };
        let robot: PyRef<'_, Robot> = robot.extract().map_err(|_| {
            pyo3::exceptions::PyTypeError::new_err(format!(
                "robot must be a ddmr.Robot, got {}",
                kind(robot).unwrap_or_default()
            ))
        })?;
        let trajectory: Bound<'_, Trajectory> =
            trajectory.cast::<Trajectory>().cloned().map_err(|_| {
                pyo3::exceptions::PyTypeError::new_err(format!(
                    "trajectory must be a ddmr.Trajectory, got {}",
                    kind(trajectory).unwrap_or_default()
                ))
            })?;
        let dt = match dt {
            Some(dt) if !dt.is_none() => crate::args::real(dt, "dt")?,
            _ => ddmr_core::controller::DEFAULT_TS,
        };
        let core_law = extract_law(law)?;
        let dtype = match dtype {
            Some(d) => Dtype::of(d)?,
            None => Dtype::F64,
        };
        let traj = trajectory.get();
        let inner = match dtype {
            Dtype::F32 => Inner::F32(build::<f32>(&robot, core_law, traj, dt)?),
            Dtype::F64 => Inner::F64(build::<f64>(&robot, core_law, traj, dt)?),
        };
        crate::ltv::warn_period(py, &core_law, dt, 1)?;
        Ok(Controller {
            inner,
            robot: *robot,
            law: law.clone().unbind(),
            trajectory: trajectory.unbind(),
            dtype,
        })
    }

    /// step(pose, t=None) -> ControlStep
    ///
    /// One control step for the measured pose (x, y, θ) in m, m, rad at
    /// time t in s (float; None: the controller's own clock, k·dt, where k
    /// counts the steps since construction or reset()).
    ///
    /// Returns the wheel command (`.wheel.right`, `.wheel.left`, rad/s,
    /// after saturation) with the reference, the error, the demanded and
    /// the applied body speeds and the saturation flag. A non-finite pose
    /// or time raises ValueError and changes nothing: keep sending
    /// `last.wheel`.
    #[pyo3(signature = (pose, t=None))]
    fn step(
        &mut self,
        py: Python<'_>,
        pose: &Bound<'_, PyAny>,
        t: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Py<ControlStep>> {
        let [x, y, th] = crate::args::finite_n::<3>(pose, "pose")?;
        let t = match t {
            Some(t) if !t.is_none() => Some(crate::args::finite(t, "t")?),
            _ => None,
        };
        Py::new(py, self.step_one((x, y, th), t)?)
    }

    /// step_many(poses, t) -> dict
    ///
    /// One step per row of poses ((n, 3): x, y, θ) at times t ((n,), s):
    /// a dict of arrays in the controller's dtype, named as ddmr.SimResult's
    /// (t, q_ref, u_ref, e, u_cmd, wheel (right, left), u, saturated). A row
    /// the core refuses raises ValueError naming the row; nothing changes.
    /// Accepted rows count as steps (k advances by n).
    fn step_many<'py>(
        &mut self,
        py: Python<'py>,
        poses: &Bound<'py, PyAny>,
        t: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let np = py.import("numpy")?;
        let as64 = |x: &Bound<'py, PyAny>| np.call_method1("ascontiguousarray", (x, "float64"));
        let poses = as64(poses)?;
        let t = as64(t)?;
        let q: PyReadonlyArray2<'_, f64> = poses
            .extract()
            .map_err(|_| PyValueError::new_err("poses must be a 2-D array of shape (n, 3)"))?;
        let tv: PyReadonlyArray1<'_, f64> = t
            .extract()
            .map_err(|_| PyValueError::new_err("t must be a 1-D array of shape (n,)"))?;
        if q.shape()[1] != 3 {
            return Err(PyValueError::new_err(format!(
                "poses must have shape (n, 3), got {:?}",
                q.shape()
            )));
        }
        if q.shape()[0] != tv.len() {
            return Err(PyValueError::new_err(format!(
                "poses has {} rows but t has {}",
                q.shape()[0],
                tv.len()
            )));
        }
        let rows: Vec<[f64; 3]> = q
            .as_array()
            .rows()
            .into_iter()
            .map(|r| [r[0], r[1], r[2]])
            .collect();
        let times = tv.as_array().to_vec();
        fn go<'py, T: Pick + numpy::Element>(
            py: Python<'py>,
            parts: &mut Parts<T>,
            rows: &[[f64; 3]],
            times: &[f64],
        ) -> PyResult<Bound<'py, PyDict>> {
            let c = &parts.controller()?;
            let (r, last) = py
                .detach(|| step_rows(c, rows, times))
                .map_err(|f| match f {
                    StepFail::Memory(e) => e,
                    StepFail::Row(i, e) => crate::errors::to_py_at(i, e),
                })?;
            let t_last = times.last().map_or(T::ZERO, |&t| T::of_f64(t));
            let d = r.into_dict(py)?;
            parts
                .ticks
                .accepted(times.len() as u64, last.map(|l| (t_last, l)));
            Ok(d)
        }
        match &mut self.inner {
            Inner::F64(c) => go(py, c, &rows, &times),
            Inner::F32(c) => go(py, c, &rows, &times),
        }
    }

    /// reset() -> None
    ///
    /// Back to the state of a new controller: the clock k·dt restarts at
    /// t = 0 and `last` is cleared. The robot, law and trajectory stay.
    fn reset(&mut self) {
        match &mut self.inner {
            Inner::F64(p) => p.ticks.reset(),
            Inner::F32(p) => p.ticks.reset(),
        }
    }

    /// Steps accepted since construction or reset().
    #[getter]
    fn k(&self) -> u64 {
        match &self.inner {
            Inner::F64(p) => p.ticks.k(),
            Inner::F32(p) => p.ticks.k(),
        }
    }

    /// The last accepted step (None before the first): what to keep
    /// sending when a step is refused.
    #[getter]
    fn last(&self) -> Option<ControlStep> {
        match &self.inner {
            Inner::F64(p) => p.last(),
            Inner::F32(p) => p.last(),
        }
    }

    /// The control period Ts (s), as given: the clock counts k·Ts in float64
    /// whatever the dtype (a float32 Ts would drift 2.2e-8 s a second).
    #[getter]
    fn dt(&self) -> f64 {
        match &self.inner {
            Inner::F64(p) => p.period,
            Inner::F32(p) => p.period,
        }
    }

    /// The scalar type the core runs in: "float64" or "float32".
    #[getter]
    fn dtype(&self) -> &'static str {
        self.dtype.name()
    }

    /// The robot model the controller assumes.
    #[getter]
    fn robot(&self) -> Robot {
        self.robot
    }

    /// The tracking law (the Gains or Law it was built with).
    #[getter]
    fn law(&self, py: Python<'_>) -> Py<PyAny> {
        self.law.clone_ref(py)
    }

    /// The reference trajectory.
    #[getter]
    fn trajectory(&self, py: Python<'_>) -> Py<Trajectory> {
        self.trajectory.clone_ref(py)
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!(
            "Controller(robot={}, law={}, trajectory={}, dt={:?}, dtype='{}')",
            Py::new(py, self.robot)?.bind(py).repr()?,
            self.law.bind(py).repr()?,
            self.trajectory.bind(py).repr()?,
            self.dt(),
            self.dtype
        ))
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<WheelPair>()?;
    m.add_class::<ControlStep>()?;
    m.add_class::<Controller>()?;
    Ok(())
}
