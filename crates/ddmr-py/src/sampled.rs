//! Sampled references: the binding owns the sample buffers the core borrows.
//!
//! A `Trajectory` is either analytic (a `Copy` core value) or a sampled
//! path, whose columns live here in an `Arc` (shared by every copy of the
//! Python object and by GIL-free loops) in both float64 and float32, so a
//! run of either type borrows them without copying.

use crate::classes::{Robot, Trajectory};
use crate::errors::{to_py, IntoPy};
use ddmr_core::reference::Source;
use ddmr_core::sampled::{derive, Sampled};
use ddmr_core::waypoints::{plan, Limits, Plan, Scratch};
use ddmr_core::{Error, Real, Trajectory as CoreTrajectory};
use numpy::{Element, PyArray1, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Arc;

/// Six columns (t, x, y, θ, v, ω) of one scalar type.
#[derive(Debug, PartialEq)]
pub struct Columns<T> {
    pub cols: [Vec<T>; 6],
}

impl<T: Real> Columns<T> {
    /// Every rule of `Sampled::new` (O(n)): once, when a run is prepared.
    fn view(&self) -> Result<Sampled<'_, T>, Error> {
        let [t, x, y, th, v, w] = &self.cols;
        Sampled::new(t, x, y, th, v, w)
    }
    /// The view of columns `view` has accepted (O(1)): at every step.
    fn trusted(&self) -> Result<Sampled<'_, T>, Error> {
        let [t, x, y, th, v, w] = &self.cols;
        Sampled::prevalidated(t, x, y, th, v, w)
    }
}

/// A sampled path in float64 and, rounded once, float32 (which may be
/// invalid: two times that round to one float32 value).
#[derive(Debug, PartialEq)]
pub struct Samples {
    f64: Columns<f64>,
    f32: Columns<f32>,
}

impl Samples {
    /// Validated columns (every float64 rule of `Sampled::new`).
    pub fn new(cols: [Vec<f64>; 6]) -> PyResult<Self> {
        let f64 = Columns { cols };
        f64.view().py()?;
        let f32 = Columns {
            cols: f64
                .cols
                .clone()
                .map(|c| c.iter().map(|&x| x as f32).collect()),
        };
        Ok(Samples { f64, f32 })
    }
    /// The float64 columns.
    pub fn columns(&self) -> &[Vec<f64>; 6] {
        &self.f64.cols
    }
}

/// The columns of one scalar type.
pub trait Pick: Real {
    fn pick(s: &Samples) -> &Columns<Self>;
}
impl Pick for f64 {
    fn pick(s: &Samples) -> &Columns<f64> {
        &s.f64
    }
}
impl Pick for f32 {
    fn pick(s: &Samples) -> &Columns<f32> {
        &s.f32
    }
}

/// What a Python `Trajectory` holds.
#[derive(Debug, Clone, PartialEq)]
pub enum Kind {
    Analytic(CoreTrajectory<f64>),
    Sampled(Arc<Samples>),
}

impl Kind {
    /// The columns to borrow for a run in `T`, if sampled; or the analytic
    /// trajectory cast to `T`.
    pub fn prepare<T: Pick>(&self) -> PyResult<Prepared<T>> {
        self.prepare_core().py()
    }

    /// [`Kind::prepare`] with the core's error, for code without the GIL.
    pub fn prepare_core<T: Pick>(&self) -> Result<Prepared<T>, Error> {
        match self {
            Kind::Analytic(a) => Ok(Prepared::Analytic(a.cast::<T>()?)),
            Kind::Sampled(s) => {
                T::pick(s).view()?;
                Ok(Prepared::Sampled(s.clone()))
            }
        }
    }
}

/// A trajectory ready for a run in `T`: `source()` borrows from it.
pub enum Prepared<T> {
    Analytic(CoreTrajectory<T>),
    Sampled(Arc<Samples>),
}

impl<T: Pick> Prepared<T> {
    /// The core reference, borrowing this value's buffers.
    pub fn source(&self) -> Source<'_, T> {
        match self {
            Prepared::Analytic(a) => Source::Analytic(*a),
            // Validated in `prepare`; the columns are immutable behind the Arc.
            Prepared::Sampled(s) => match T::pick(s).trusted() {
                Ok(v) => Source::Sampled(v),
                Err(_) => unreachable!("validated by Kind::prepare"),
            },
        }
    }
}

fn read(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let np = obj.py().import("numpy")?;
    let a = np
        .call_method1("ascontiguousarray", (obj, "float64"))
        .map_err(|_| PyValueError::new_err(format!("{name} must be a 1-D array of numbers")))?;
    let a: PyReadonlyArray1<'_, f64> = a
        .extract()
        .map_err(|_| PyValueError::new_err(format!("{name} must be a 1-D array of numbers")))?;
    Ok(a.as_array().to_vec())
}

/// sampled_path(t, x, y, theta, v, w) -> Trajectory
///
/// A reference from samples: six equally long 1-D arrays (t strictly
/// increasing, s; x, y in m; θ continuous, rad; v in m/s; ω in rad/s).
/// Linear in t between samples; before the first sample the first pose
/// with v = ω = 0, after the last the last pose with v = ω = 0. Use
/// `ddmr.trajectories.sampled`, which derives missing columns.
#[pyfunction]
fn sampled_path(
    t: &Bound<'_, PyAny>,
    x: &Bound<'_, PyAny>,
    y: &Bound<'_, PyAny>,
    theta: &Bound<'_, PyAny>,
    v: &Bound<'_, PyAny>,
    w: &Bound<'_, PyAny>,
) -> PyResult<Trajectory> {
    let cols = [
        read(t, "t")?,
        read(x, "x")?,
        read(y, "y")?,
        read(theta, "theta")?,
        read(v, "v")?,
        read(w, "w")?,
    ];
    Ok(Trajectory(Kind::Sampled(Arc::new(Samples::new(cols)?))))
}

fn derive_t<'py, T: Real + Element>(
    py: Python<'py>,
    t: Vec<f64>,
    x: Vec<f64>,
    y: Vec<f64>,
    theta: Option<Vec<f64>>,
    need_v: bool,
    need_w: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let c = |v: &Vec<f64>| v.iter().map(|&x| T::of_f64(x)).collect::<Vec<T>>();
    let (t, x, y) = (c(&t), c(&x), c(&y));
    let given = theta.is_some();
    let mut th = match &theta {
        Some(th) => c(th),
        None => vec![T::ZERO; t.len()],
    };
    let mut v = need_v.then(|| vec![T::ZERO; t.len()]);
    let mut w = need_w.then(|| vec![T::ZERO; t.len()]);
    derive(
        &t,
        &x,
        &y,
        &mut th,
        given,
        v.as_deref_mut(),
        w.as_deref_mut(),
    )
    .map_err(to_py)?;
    let d = PyDict::new(py);
    d.set_item("theta", PyArray1::from_vec(py, th))?;
    if let Some(v) = v {
        d.set_item("v", PyArray1::from_vec(py, v))?;
    }
    if let Some(w) = w {
        d.set_item("w", PyArray1::from_vec(py, w))?;
    }
    Ok(d)
}

/// sampled_derive(t, x, y, theta, need_v, need_w, dtype) -> dict
///
/// The core's `sampled::derive`: θ (unwrapped; the velocity's direction if
/// theta is None), and v, ω by central differences when asked for.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn sampled_derive<'py>(
    py: Python<'py>,
    t: &Bound<'py, PyAny>,
    x: &Bound<'py, PyAny>,
    y: &Bound<'py, PyAny>,
    theta: Option<&Bound<'py, PyAny>>,
    need_v: bool,
    need_w: bool,
    dtype: crate::dtype::Dtype,
) -> PyResult<Bound<'py, PyDict>> {
    let (t, x, y) = (read(t, "t")?, read(x, "x")?, read(y, "y")?);
    let theta = theta.map(|th| read(th, "theta")).transpose()?;
    crate::arrays::dispatch!(dtype, derive_t(py, t, x, y, theta, need_v, need_w))
}

fn plan_t<'py, T: Real + Element>(
    py: Python<'py>,
    px: Vec<f64>,
    py_: Vec<f64>,
    robot: &Robot,
    limits: (f64, f64, f64),
    samples: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let c = |v: &Vec<f64>| v.iter().map(|&x| T::of_f64(x)).collect::<Vec<T>>();
    let (px, pyv) = (c(&px), c(&py_));
    let m = px.len();
    let robot = robot.0.cast::<T>().py()?;
    let (mut s, mut mx, mut my, mut cc) = (
        vec![T::ZERO; m],
        vec![T::ZERO; m],
        vec![T::ZERO; m],
        vec![T::ZERO; m],
    );
    let mut cols: [Vec<T>; 6] = std::array::from_fn(|_| vec![T::ZERO; samples]);
    let [t, x, y, th, v, w] = &mut cols;
    plan(
        &px,
        &pyv,
        &robot,
        Limits {
            max_speed: T::of_f64(limits.0),
            max_accel: T::of_f64(limits.1),
            wheel_fraction: T::of_f64(limits.2),
        },
        Scratch {
            s: &mut s,
            mx: &mut mx,
            my: &mut my,
            c: &mut cc,
        },
        Plan {
            t,
            x,
            y,
            theta: th,
            v,
            w,
        },
    )
    .py()?;
    let d = PyDict::new(py);
    for (name, col) in ["t", "x", "y", "theta", "v", "w"].iter().zip(cols) {
        d.set_item(*name, PyArray1::from_vec(py, col))?;
    }
    Ok(d)
}

/// plan_waypoints(x, y, robot, max_speed, max_accel, wheel_fraction, samples, dtype) -> dict
///
/// The core's `waypoints::plan`: a natural cubic spline through the
/// waypoints (x, y in m) sampled `samples` times (≥ 3), with a speed
/// profile from rest to rest within max_speed (m/s), max_accel (m/s²) and
/// wheel_fraction (0, 1] of the robot's wheel limit. Columns t, x, y,
/// theta, v, w.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn plan_waypoints<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    y: &Bound<'py, PyAny>,
    robot: PyRef<'py, Robot>,
    max_speed: f64,
    max_accel: f64,
    wheel_fraction: f64,
    samples: usize,
    dtype: crate::dtype::Dtype,
) -> PyResult<Bound<'py, PyDict>> {
    let (px, pyv) = (read(x, "x")?, read(y, "y")?);
    let lim = (max_speed, max_accel, wheel_fraction);
    crate::arrays::dispatch!(dtype, plan_t(py, px, pyv, &robot, lim, samples))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(sampled_path, m)?)?;
    m.add_function(wrap_pyfunction!(sampled_derive, m)?)?;
    m.add_function(wrap_pyfunction!(plan_waypoints, m)?)?;
    Ok(())
}

/// `Trajectory.params` of a sampled path: its six columns as float64 arrays.
pub fn sampled_params(d: &Bound<'_, PyDict>, s: &Samples) -> PyResult<()> {
    let py = d.py();
    for (name, col) in ["t", "x", "y", "theta", "v", "w"].iter().zip(s.columns()) {
        d.set_item(*name, PyArray1::from_slice(py, col))?;
    }
    Ok(())
}

/// A short repr: the sample count and time span, not thousands of numbers.
pub fn sampled_repr(s: &Samples) -> String {
    let t = &s.columns()[0];
    format!(
        "Trajectory.sampled(<{} samples, t = {:?} … {:?} s>)",
        t.len(),
        t[0],
        t[t.len() - 1]
    )
}

/// `Trajectory.sample` on a number (a tuple) or on an array of times (an
/// `(n, 5)` array of rows), in float64.
pub fn sample_any(py: Python<'_>, kind: &Kind, t: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
    let prepared = kind.prepare::<f64>()?;
    let src = prepared.source();
    use ddmr_core::reference::Reference;
    let row = |x: f64| {
        let r = src.sample(x);
        crate::args::finite_out(
            [r.pose[0], r.pose[1], r.pose[2], r.v, r.w],
            "t and the trajectory",
        )
    };
    let refused = t.is_none()
        || t.is_instance_of::<pyo3::types::PyBool>()
        || t.is_instance_of::<pyo3::types::PyString>()
        || t.is_instance_of::<pyo3::types::PyBytes>();
    if refused {
        let kind = t.get_type().name()?;
        return Err(PyValueError::new_err(format!(
            "t must be a number or a 1-D array of numbers (s), got {kind}"
        )));
    }
    if t.extract::<f64>().is_ok() {
        let [x, y, th, v, w] = row(crate::args::finite(t, "t")?)?;
        return Ok((x, y, th, v, w).into_pyobject(py)?.into_any().unbind());
    }
    let times = read(t, "t")
        .map_err(|_| PyValueError::new_err("t must be a number or a 1-D array of numbers (s)"))?;
    if let Some(bad) = times.iter().find(|x| !x.is_finite()) {
        return Err(crate::errors::parameter(
            format!("t must be finite (s), got {bad}"),
            "t",
            "finite (s)",
            Some(*bad),
            None,
        ));
    }
    let mut data = Vec::with_capacity(5 * times.len());
    for &x in &times {
        data.extend(row(x)?);
    }
    Ok(crate::arrays::to_array2(py, data, 5)?.unbind())
}
