//! The emulator's physics (`ddmr_core::drive`) for `ddmr.emulation`.
//!
//! Three classes: an axis's velocity loop, the ground-truth plant, and the
//! drive train that moves both axes and the plant over one control tick with
//! the GIL released (the 100 Hz controller in the same process runs Python
//! meanwhile). The state is plain Copy data: the tick copies it out of the
//! Python objects, computes detached, and writes it back.

use crate::args::{finite, finite_n};
use crate::classes::Robot;
use crate::errors::IntoPy;
use ddmr_core::drive::{
    move_axis, AxisTick, DriveParams, GroundTruth as CoreTruth, HeldSpan, VelocityLoop as CoreLoop,
};
use ddmr_core::Pose;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Substeps one call may run: bounds the time spent detached (125 s of
/// motion at ODrive's 8 kHz), far above any control tick.
const MAX_SUBSTEPS: f64 = 1e6;

fn value(x: f64, name: &str, ok: bool, allowed: &str) -> PyResult<f64> {
    if ok {
        Ok(x)
    } else {
        Err(crate::errors::parameter(
            format!("{name} must be {allowed}, got {x}"),
            name,
            allowed,
            Some(x),
            None,
        ))
    }
}

fn checked_dt(dt: f64, substep: f64) -> PyResult<f64> {
    let ok = dt.is_finite() && dt >= 0.0 && dt / substep <= MAX_SUBSTEPS;
    let allowed = format!(
        "finite, >= 0 and at most {MAX_SUBSTEPS:e} substeps ({} s)",
        MAX_SUBSTEPS * substep
    );
    value(dt, "dt", ok, &allowed)
}

fn setpoint(x: f64, name: &str) -> PyResult<f64> {
    value(x, name, x.is_finite(), "finite (turn/s)")
}

fn amps(x: f64, name: &str) -> PyResult<f64> {
    value(x, name, x.is_finite() && x > 0.0, "finite and > 0 (A)")
}

/// One ODrive axis's velocity loop and shaft (float64).
#[pyclass(module = "ddmr._core", name = "VelocityLoop")]
pub struct VelocityLoop {
    params: DriveParams<f64>,
    state: CoreLoop<f64>,
}

#[pymethods]
impl VelocityLoop {
    #[new]
    #[pyo3(signature = (*, vel_gain, vel_integrator_gain, torque_constant, rotor_inertia,
                        wheel_inertia, gear_ratio, substep))]
    fn new(
        vel_gain: &Bound<'_, PyAny>,
        vel_integrator_gain: &Bound<'_, PyAny>,
        torque_constant: &Bound<'_, PyAny>,
        rotor_inertia: &Bound<'_, PyAny>,
        wheel_inertia: &Bound<'_, PyAny>,
        gear_ratio: &Bound<'_, PyAny>,
        substep: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let params = DriveParams::new(
            finite(vel_gain, "vel_gain")?,
            finite(vel_integrator_gain, "vel_integrator_gain")?,
            finite(torque_constant, "torque_constant")?,
            finite(rotor_inertia, "rotor_inertia")?,
            finite(wheel_inertia, "wheel_inertia")?,
            finite(gear_ratio, "gear_ratio")?,
            finite(substep, "substep")?,
        )
        .py()?;
        Ok(Self {
            params,
            state: CoreLoop::default(),
        })
    }

    /// Runs the loop for `dt` s toward `vel_setpoint`; the shaft's velocity then.
    #[pyo3(signature = (vel_setpoint, dt, load, current_limit))]
    fn step(&mut self, vel_setpoint: f64, dt: f64, load: f64, current_limit: f64) -> PyResult<f64> {
        let sp = setpoint(vel_setpoint, "vel_setpoint")?;
        let dt = checked_dt(dt, self.params.substep())?;
        let load = value(load, "load", load.is_finite(), "finite (Nm)")?;
        let cl = amps(current_limit, "current_limit")?;
        Ok(self.state.step(&self.params, sp, dt, load, cl))
    }

    fn reset(&mut self) {
        self.state.reset();
    }

    #[getter]
    fn inertia(&self) -> f64 {
        self.params.inertia()
    }

    #[getter]
    fn vel(&self) -> f64 {
        self.state.vel
    }
    #[setter]
    fn set_vel(&mut self, v: f64) -> PyResult<()> {
        self.state.vel = value(v, "vel", v.is_finite(), "finite (turn/s)")?;
        Ok(())
    }
    #[getter]
    fn pos(&self) -> f64 {
        self.state.pos
    }
    #[setter]
    fn set_pos(&mut self, v: f64) -> PyResult<()> {
        self.state.pos = value(v, "pos", v.is_finite(), "finite (turns)")?;
        Ok(())
    }
    #[getter]
    fn integrator(&self) -> f64 {
        self.state.integrator
    }
    #[setter]
    fn set_integrator(&mut self, v: f64) -> PyResult<()> {
        self.state.integrator = value(v, "integrator", v.is_finite(), "finite (Nm)")?;
        Ok(())
    }
    #[getter]
    fn torque(&self) -> f64 {
        self.state.torque
    }
    #[setter]
    fn set_torque(&mut self, v: f64) -> PyResult<()> {
        self.state.torque = value(v, "torque", v.is_finite(), "finite (Nm)")?;
        Ok(())
    }
    #[getter]
    fn limited(&self) -> bool {
        self.state.limited
    }
    #[setter]
    fn set_limited(&mut self, v: bool) {
        self.state.limited = v;
    }
}

/// The robot's true pose, integrated by the core's RK4 (float64).
#[pyclass(module = "ddmr._core", name = "GroundTruth")]
pub struct GroundTruth(CoreTruth<f64>);

#[pymethods]
impl GroundTruth {
    #[new]
    #[pyo3(signature = (robot, start, radius_scale))]
    fn new(
        robot: PyRef<'_, Robot>,
        start: &Bound<'_, PyAny>,
        radius_scale: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let [x, y, th] = finite_n::<3>(start, "start")?;
        let [sr, sl] = finite_n::<2>(radius_scale, "radius_scale")?;
        Ok(Self(
            CoreTruth::new(robot.0, Pose::new(x, y, th), (sr, sl)).py()?,
        ))
    }

    /// Drives `dt` s with the wheels at (θ̇_R, θ̇_L) rad/s, held.
    fn advance(&mut self, w_right: f64, w_left: f64, dt: f64) -> PyResult<()> {
        let wr = value(w_right, "w_right", w_right.is_finite(), "finite (rad/s)")?;
        let wl = value(w_left, "w_left", w_left.is_finite(), "finite (rad/s)")?;
        let dt = value(dt, "dt", dt.is_finite(), "finite (s)")?;
        self.0.advance(wr, wl, dt);
        Ok(())
    }

    #[getter]
    fn pose(&self) -> (f64, f64, f64) {
        let q = self.0.pose;
        (q[0], q[1], q[2])
    }

    #[getter]
    fn distance(&self) -> f64 {
        self.0.distance
    }
}

/// Both axes and the plant, one control tick at a time.
#[pyclass(module = "ddmr._core", name = "DriveTrain")]
pub struct DriveTrain {
    right: Option<Py<VelocityLoop>>,
    left: Option<Py<VelocityLoop>>,
    truth: Py<GroundTruth>,
    span: HeldSpan<f64>,
}

type Drive = Option<(DriveParams<f64>, CoreLoop<f64>)>;

fn take(py: Python<'_>, lp: &Option<Py<VelocityLoop>>) -> Drive {
    lp.as_ref().map(|l| {
        let l = l.borrow(py);
        (l.params, l.state)
    })
}

fn put(py: Python<'_>, lp: &Option<Py<VelocityLoop>>, d: &Drive) {
    if let (Some(l), Some((_, state))) = (lp, d) {
        l.borrow_mut(py).state = *state;
    }
}

fn tick_of(sp: f64, armed: bool, cl: f64, side: &str) -> PyResult<AxisTick<f64>> {
    Ok(AxisTick {
        setpoint: setpoint(sp, &format!("{side}_setpoint"))?,
        armed,
        current_limit: amps(cl, &format!("{side}_current_limit"))?,
    })
}

#[pymethods]
impl DriveTrain {
    #[new]
    #[pyo3(signature = (right, left, truth, gear_ratio, directions))]
    fn new(
        right: Option<Py<VelocityLoop>>,
        left: Option<Py<VelocityLoop>>,
        truth: Py<GroundTruth>,
        gear_ratio: &Bound<'_, PyAny>,
        directions: (i8, i8),
    ) -> PyResult<Self> {
        if let (Some(r), Some(l)) = (&right, &left) {
            if r.is(l) {
                return Err(PyValueError::new_err(
                    "left must be another VelocityLoop than right, got the same object",
                ));
            }
        }
        let span = HeldSpan::new(finite(gear_ratio, "gear_ratio")?, directions).py()?;
        Ok(Self {
            right,
            left,
            truth,
            span,
        })
    }

    /// Moves both axes `dt` s and adds the tick to the plant's held span;
    /// returns (right velocity, right turns, left velocity, left turns).
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (right_setpoint, right_armed, right_current_limit,
                        left_setpoint, left_armed, left_current_limit, dt))]
    fn tick(
        &mut self,
        py: Python<'_>,
        right_setpoint: f64,
        right_armed: bool,
        right_current_limit: f64,
        left_setpoint: f64,
        left_armed: bool,
        left_current_limit: f64,
        dt: f64,
    ) -> PyResult<(f64, f64, f64, f64)> {
        let cr = tick_of(right_setpoint, right_armed, right_current_limit, "right")?;
        let cl = tick_of(left_setpoint, left_armed, left_current_limit, "left")?;
        let mut r = take(py, &self.right);
        let mut l = take(py, &self.left);
        let substep = [&r, &l]
            .iter()
            .filter_map(|d| d.as_ref().map(|(p, _)| p.substep()))
            .fold(f64::INFINITY, f64::min);
        let dt = checked_dt(dt, substep)?;
        let mut truth = self.truth.borrow(py).0;
        let mut span = self.span;
        let (mr, ml) = py.detach(|| {
            let mr = move_axis(r.as_mut().map(|(p, s)| (&*p, s)), &cr, dt);
            let ml = move_axis(l.as_mut().map(|(p, s)| (&*p, s)), &cl, dt);
            span.add(&mut truth, (mr.vel, ml.vel), dt);
            (mr, ml)
        });
        put(py, &self.right, &r);
        put(py, &self.left, &l);
        self.truth.borrow_mut(py).0 = truth;
        self.span = span;
        Ok((mr.vel, mr.turns, ml.vel, ml.turns))
    }

    /// Drives the span held since the speeds last changed: the plant is
    /// then where the ticks so far took it.
    fn flush(&mut self, py: Python<'_>) {
        let mut truth = self.truth.borrow(py).0;
        self.span.flush(&mut truth);
        self.truth.borrow_mut(py).0 = truth;
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<VelocityLoop>()?;
    m.add_class::<GroundTruth>()?;
    m.add_class::<DriveTrain>()?;
    Ok(())
}
