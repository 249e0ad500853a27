//! Robot, gains and trajectories as frozen Python classes.
//!
//! Each holds the validated `f64` core value; `float32` runs cast it (and
//! validate again) at call time, so one Python object serves both types.

use crate::args::{finite, finite_n, finite_out, real};
use crate::describe::{make, positional};
use crate::errors::IntoPy;
use crate::sampled::Kind;
use ddmr_core::descriptor::{Describe, KindName, Params, Value};
use ddmr_core::{
    Gains as CoreGains, GainsKind, LawKind, Robot as CoreRobot, Trajectory as CoreTrajectory,
    TrajectoryKind,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// `Class.make('kind', k=v, ...)`: a repr that reads as the call that
/// builds an equal value.
fn call_repr(class: &str, kind: &str, params: &Bound<'_, PyDict>) -> PyResult<String> {
    let mut args = Vec::with_capacity(params.len() + 1);
    args.push(format!("'{kind}'"));
    for (k, v) in params.iter() {
        args.push(format!("{k}={}", v.repr()?));
    }
    Ok(format!("{class}.make({})", args.join(", ")))
}

/// A descriptor's parameters as a dict, by the constructor's argument
/// names: pairs and triples as tuples, K as its two rows, a gain form as a
/// `Gains`, an LTV table spread into its grid and gains.
fn params_dict<'py>(py: Python<'py>, params: &Params<'_, f64>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for p in params.iter() {
        match p.value {
            Value::Scalar(x) => d.set_item(p.name, x)?,
            Value::Pair([x, y]) => d.set_item(p.name, (x, y))?,
            Value::Triple([x, y, z]) => d.set_item(p.name, (x, y, z))?,
            Value::Flag(b) => d.set_item(p.name, b)?,
            Value::Matrix(k) => {
                let rows = [
                    [k[(0, 0)], k[(0, 1)], k[(0, 2)]],
                    [k[(1, 0)], k[(1, 1)], k[(1, 2)]],
                ];
                d.set_item(p.name, rows)?;
            }
            Value::Gains(g) => d.set_item(p.name, Gains(*g))?,
            Value::GainTable(t) => crate::ltv::table_params(&d, t)?,
        }
    }
    Ok(d)
}

/// What the generic methods of a described class need: its kind's name and
/// its parameters as a dict.
pub trait Shown {
    /// The kind's name, as the constructor that built it.
    fn kind_name(&self) -> &'static str;
    /// The stored parameters, by the constructor's argument names.
    fn params_of<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>>;
    /// `Class.make('kind', k=v, ...)`.
    fn repr(&self, py: Python<'_>, class: &str) -> PyResult<String> {
        call_repr(class, self.kind_name(), &self.params_of(py)?)
    }
}

/// A class holding one core value of a described family.
pub trait Wraps {
    /// The core's family.
    type Core: Describe<f64>;
    /// The core value.
    fn core(&self) -> &Self::Core;
}

impl<W: Wraps> Shown for W {
    fn kind_name(&self) -> &'static str {
        self.core().kind().name()
    }
    fn params_of<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        params_dict(py, &self.core().params())
    }
}

/// The `#[pymethods]` of a described class: its own methods, then the
/// generic ones every family shares (`make`, `kind`, `params`, `__eq__`,
/// `__repr__`), written once here.
macro_rules! described {
    ($class:ident, $core:ty, { $($methods:tt)* }) => {
        #[pymethods]
        impl $class {
            $($methods)*

            /// make(kind, **params) -> the family's class
            ///
            /// The value of the kind named `kind` (one of the family's
            /// kinds, see ddmr._core.describe()) with `params` given by the
            /// constructor's argument names; an omitted parameter takes the
            /// kind's default. Raises ValueError (a ParameterError with the
            /// core's fields) naming an unknown kind or parameter, a missing
            /// one, or one out of its range.
            #[staticmethod]
            #[pyo3(signature = (kind, **params))]
            fn make(kind: &Bound<'_, PyAny>, params: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
                Ok(Self::from(make::<$core>(kind, params)?))
            }

            /// The kind's name, as the constructor that built it.
            #[getter]
            fn kind(&self) -> &'static str {
                Shown::kind_name(self)
            }

            /// The stored parameters, by the constructor's argument names.
            #[getter]
            fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
                Shown::params_of(self, py)
            }

            fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
                other.cast::<$class>().is_ok_and(|o| o.get() == self)
            }

            fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
                Shown::repr(self, py, stringify!($class))
            }
        }
    };
}

/// The names of a family's kinds, as the core lists them.
fn kind_names<K: KindName>() -> Vec<&'static str> {
    K::ALL.iter().map(|k| k.name()).collect()
}

/// law_kinds() -> list[str]
///
/// Every kind of Law the core has (Law.kind's values), in its order.
#[pyfunction]
fn law_kinds() -> Vec<&'static str> {
    kind_names::<LawKind>()
}

/// gain_kinds() -> list[str]
///
/// Every form of Gains the core has (Gains.kind's values), in its order.
#[pyfunction]
fn gain_kinds() -> Vec<&'static str> {
    kind_names::<GainsKind>()
}

/// trajectory_kinds() -> list[str]
///
/// Every kind of Trajectory (Trajectory.kind's values): the core's analytic
/// kinds, in its order, then "sampled" (a path from data).
#[pyfunction]
fn trajectory_kinds() -> Vec<&'static str> {
    let mut k = kind_names::<TrajectoryKind>();
    k.push(SAMPLED);
    k
}

/// The kind of a trajectory from data, which is the core's `sampled::Path`
/// rather than a variant of its analytic `Trajectory`.
const SAMPLED: &str = "sampled";

/// A differential-drive robot: two driven wheels on one axle.
///
/// Args:
///     wheel_radius (float): r in m, finite and > 0.
///     half_track (float): the paper's b in m (the wheels are 2b apart),
///         finite and > 0. Give it or wheel_separation, not both.
///     max_wheel_speed (float | None): the wheel-speed limit in rad/s at the
///         wheel, finite and > 0; None for unlimited.
///     wheel_separation (float): the full distance 2b between the wheels in m
///         (ROS's wheel_separation, WPILib's track width), finite and > 0.
///
/// Wheel pairs are right wheel first everywhere. Raises ValueError naming
/// the argument and its allowed range.
#[pyclass(frozen, module = "ddmr._core", name = "Robot")]
#[derive(Clone, Copy)]
pub struct Robot(pub CoreRobot<f64>);

#[pymethods]
impl Robot {
    #[new]
    #[pyo3(signature = (wheel_radius, half_track=None, max_wheel_speed=None, *, wheel_separation=None))]
    fn new(
        wheel_radius: &Bound<'_, PyAny>,
        half_track: Option<&Bound<'_, PyAny>>,
        max_wheel_speed: Option<&Bound<'_, PyAny>>,
        wheel_separation: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let optional = |v: Option<&Bound<'_, PyAny>>, name: &str| -> PyResult<Option<f64>> {
            match v {
                Some(w) if !w.is_none() => Ok(Some(real(w, name)?)),
                _ => Ok(None),
            }
        };
        let b = crate::conventions::half_track_of(
            optional(half_track, "half_track")?,
            optional(wheel_separation, "wheel_separation")?,
        )?;
        let max = optional(max_wheel_speed, "max_wheel_speed")?;
        Ok(Robot(
            CoreRobot::new(real(wheel_radius, "wheel_radius")?, b, max).py()?,
        ))
    }

    /// The distance between the two wheels' contact points, 2·half_track
    /// (m): what ROS's diff_drive_controller and WPILib call the track width.
    #[getter]
    fn wheel_separation(&self) -> f64 {
        self.0.half_track() * 2.0
    }

    /// turtlebot3_burger() -> Robot
    ///
    /// ROBOTIS TurtleBot3 Burger: r = 0.033 m, wheel separation 0.160 m, and
    /// a wheel limit of 0.22/0.033 rad/s (its published 0.22 m/s top speed).
    #[staticmethod]
    fn turtlebot3_burger() -> Self {
        Robot(CoreRobot::turtlebot3_burger())
    }

    /// Wheel radius r (m).
    #[getter]
    fn wheel_radius(&self) -> f64 {
        self.0.wheel_radius()
    }
    /// Half-track b (m): half the distance between the wheels, the paper's b.
    #[getter]
    fn half_track(&self) -> f64 {
        self.0.half_track()
    }
    /// Wheel-speed limit (rad/s at the wheel), or None if unlimited.
    #[getter]
    fn max_wheel_speed(&self) -> Option<f64> {
        self.0.max_wheel_speed()
    }

    /// with_wheel_radius(wheel_radius) -> Robot
    ///
    /// The same robot with another wheel radius (m, finite and > 0): the plant
    /// of a wheel-radius-mismatch experiment.
    fn with_wheel_radius(&self, wheel_radius: &Bound<'_, PyAny>) -> PyResult<Self> {
        let r = real(wheel_radius, "wheel_radius")?;
        Ok(Robot(self.0.with_wheel_radius(r).py()?))
    }

    /// unlimited() -> Robot
    ///
    /// The same robot without a wheel-speed limit.
    fn unlimited(&self) -> Self {
        Robot(self.0.unlimited())
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<Robot>().is_ok_and(|o| o.get().0 == self.0)
    }

    fn __repr__(&self) -> String {
        let max = match self.0.max_wheel_speed() {
            Some(w) => format!("{w:?}"),
            None => "None".into(),
        };
        format!(
            "Robot(wheel_radius={:?}, half_track={:?}, max_wheel_speed={max})",
            self.0.wheel_radius(),
            self.0.half_track()
        )
    }
}

/// The gains k1, k2, k3 of the paper's law, eq. (16), in one of three forms.
///
/// Build with Gains.explicit, Gains.pole_placement or Gains.scheduled (or
/// Gains.make(kind, **params)); pass it wherever a law goes (simulate,
/// Controller, run_batch).
#[pyclass(frozen, module = "ddmr._core", name = "Gains")]
#[derive(Clone, Copy, PartialEq)]
pub struct Gains(pub CoreGains<f64>);

impl Wraps for Gains {
    type Core = CoreGains<f64>;
    fn core(&self) -> &Self::Core {
        &self.0
    }
}

impl From<CoreGains<f64>> for Gains {
    fn from(g: CoreGains<f64>) -> Self {
        Gains(g)
    }
}

described!(Gains, CoreGains<f64>, {
    /// explicit(k1, k2, k3) -> Gains
    ///
    /// Fixed gains, as in the paper's tables: k1 (1/s) on e1, k2 (1/(m·s)) on
    /// e2 (times sign(v_r)), k3 (1/s) on e3; each finite and > 0.
    #[staticmethod]
    fn explicit(
        k1: &Bound<'_, PyAny>,
        k2: &Bound<'_, PyAny>,
        k3: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        positional(GainsKind::Explicit, &[Some(k1), Some(k2), Some(k3)]).map(Gains)
    }

    /// pole_placement(zeta, omega_n, v_min=0.001) -> Gains
    ///
    /// Eq. (17): k1 = k3 = 2ζω_n, k2 = (ω_n² − ω_r²)/max(|v_r|, v_min),
    /// recomputed at every step from the reference speeds. zeta in (0, 1];
    /// omega_n (rad/s) finite and > 0; v_min (m/s) finite and > 0, the floor
    /// that keeps k2 finite as the reference stops.
    #[staticmethod]
    #[pyo3(signature = (zeta, omega_n, v_min=None))]
    fn pole_placement(
        zeta: &Bound<'_, PyAny>,
        omega_n: &Bound<'_, PyAny>,
        v_min: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        positional(
            GainsKind::PolePlacement,
            &[Some(zeta), Some(omega_n), v_min],
        )
        .map(Gains)
    }

    /// scheduled(zeta, g) -> Gains
    ///
    /// Klančar's schedule ω_n = sqrt(ω_r² + g·v_r²): k1 = k3 = 2ζω_n,
    /// k2 = g·|v_r|. zeta in (0, 1]; g (1/m²) finite and > 0.
    #[staticmethod]
    fn scheduled(zeta: &Bound<'_, PyAny>, g: &Bound<'_, PyAny>) -> PyResult<Self> {
        positional(GainsKind::Scheduled, &[Some(zeta), Some(g)]).map(Gains)
    }

    /// at(v_r, w_r) -> (k1, k2, k3)
    ///
    /// The gains at reference speeds v_r (m/s) and ω_r (rad/s).
    fn at(&self, v_r: &Bound<'_, PyAny>, w_r: &Bound<'_, PyAny>) -> PyResult<(f64, f64, f64)> {
        let k = self.0.at(finite(v_r, "v_r")?, finite(w_r, "w_r")?);
        let [k1, k2, k3] = finite_out([k.k1, k.k2, k.k3], "v_r, w_r and the gains")?;
        Ok((k1, k2, k3))
    }
});

/// A reference trajectory: where the robot should be at time t, and the
/// feed-forward speeds (v_r, ω_r) that keep it there.
///
/// Build one with ddmr.trajectories (analytic shapes, sampled paths,
/// waypoints, CSV files) or any analytic kind by Trajectory.make(kind,
/// **params); sample(t) evaluates it. Times in s, lengths in m, angles in rad.
#[pyclass(frozen, module = "ddmr._core", name = "Trajectory")]
#[derive(Clone, PartialEq)]
pub struct Trajectory(pub Kind);

impl From<CoreTrajectory<f64>> for Trajectory {
    fn from(t: CoreTrajectory<f64>) -> Self {
        Trajectory(Kind::Analytic(t))
    }
}

/// A sampled path is the core's `sampled::Path`, not a described kind: its
/// name and columns are shown here beside the analytic kinds'.
impl Shown for Trajectory {
    fn kind_name(&self) -> &'static str {
        match &self.0 {
            Kind::Analytic(a) => a.kind().name(),
            Kind::Sampled(_) => SAMPLED,
        }
    }
    fn params_of<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        match &self.0 {
            Kind::Analytic(a) => params_dict(py, &a.params()),
            Kind::Sampled(s) => {
                let d = PyDict::new(py);
                crate::sampled::sampled_params(&d, s)?;
                Ok(d)
            }
        }
    }
    fn repr(&self, py: Python<'_>, class: &str) -> PyResult<String> {
        match &self.0 {
            Kind::Sampled(s) => Ok(crate::sampled::sampled_repr(s)),
            Kind::Analytic(_) => call_repr(class, self.kind_name(), &self.params_of(py)?),
        }
    }
}

described!(Trajectory, CoreTrajectory<f64>, {
    /// line(speed, heading, start) -> Trajectory
    ///
    /// A straight line from start = (x, y) along heading (rad) at speed (m/s;
    /// negative drives it in reverse).
    #[staticmethod]
    fn line(
        speed: &Bound<'_, PyAny>,
        heading: &Bound<'_, PyAny>,
        start: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        // Checked here: the core would call them v and start.theta.
        let (speed, heading) = (finite(speed, "speed")?, finite(heading, "heading")?);
        let [x, y] = finite_n::<2>(start, "start")?;
        Ok(CoreTrajectory::line(speed, heading, x, y).py()?.into())
    }

    /// sample(t) -> (x_r, y_r, θ_r, v_r, ω_r) or an (n, 5) array
    ///
    /// The reference at time t (s), in float64: a tuple for a number, an
    /// array of rows for an array of times (any array-like of numbers).
    fn sample<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<Py<PyAny>> {
        crate::sampled::sample_any(py, &self.0, t)
    }
});

/// A tracking law: the paper's (Law.linear), or any kind the core has
/// (Kanayama's, RAMSETE, a fixed gain matrix, the LTV law) by
/// Law.make(kind, **params); ddmr.controllers has a function for each.
///
/// Pass it (or a Gains) wherever a law goes: simulate, Controller,
/// run_batch. Raises ValueError naming a parameter out of its range.
#[pyclass(frozen, module = "ddmr._core", name = "Law")]
#[derive(Clone, Copy, PartialEq)]
pub struct Law(pub ddmr_core::Law<f64>);

impl Wraps for Law {
    type Core = ddmr_core::Law<f64>;
    fn core(&self) -> &Self::Core {
        &self.0
    }
}

impl From<ddmr_core::Law<f64>> for Law {
    fn from(l: ddmr_core::Law<f64>) -> Self {
        Law(l)
    }
}

described!(Law, ddmr_core::Law<f64>, {
    /// linear(gains) -> Law
    ///
    /// The paper's law, eqs. (12) + (16), with these Gains (what passing
    /// the Gains itself means).
    #[staticmethod]
    fn linear(gains: &Bound<'_, PyAny>) -> PyResult<Self> {
        positional(LawKind::Linear, &[Some(gains)]).map(Law)
    }
});

/// The tracking law a Python object stands for: a `Gains` (the paper's law)
/// or a `Law`.
pub fn extract_law(obj: &Bound<'_, PyAny>) -> PyResult<ddmr_core::Law<f64>> {
    if let Ok(g) = obj.cast::<Gains>() {
        return Ok(ddmr_core::Law::Linear(g.get().0));
    }
    if let Ok(l) = obj.cast::<Law>() {
        return Ok(l.get().0);
    }
    Err(pyo3::exceptions::PyTypeError::new_err(format!(
        "law must be a ddmr.Gains or a ddmr.Law, got {}",
        obj.get_type().name()?
    )))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    crate::describe::register(m)?;
    m.add_class::<Robot>()?;
    m.add_class::<Gains>()?;
    m.add_class::<Trajectory>()?;
    m.add_class::<Law>()?;
    m.add_function(wrap_pyfunction!(law_kinds, m)?)?;
    m.add_function(wrap_pyfunction!(gain_kinds, m)?)?;
    m.add_function(wrap_pyfunction!(trajectory_kinds, m)?)?;
    Ok(())
}
