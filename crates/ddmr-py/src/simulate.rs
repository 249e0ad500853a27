//! Whole closed-loop runs, with the GIL released.
//!
//! The buffers are sized by the user's duration/dt, so they are reserved
//! fallibly (`MemoryError`, not an abort), and the loop looks at pending
//! signals every [`SIGNAL_CHECK_STEPS`] steps so that Ctrl-C stops it.

use crate::arrays::{dispatch, to_array2};
use crate::classes::{extract_law, Robot, Trajectory};
use crate::errors::{to_py_value, IntoPy, SimulationError};
use crate::guard::{count, pending_signal, try_vec, SIGNAL_CHECK_STEPS};
use ddmr_core::{Controller, Law, Pose, Real, Simulation};
use numpy::{Element, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Flat, row-major buffers a run writes into; the binding owns the memory so
/// that the core never allocates.
struct Buffers<T> {
    t: Vec<T>,
    q: Vec<T>,
    q_ref: Vec<T>,
    u_ref: Vec<T>,
    e: Vec<T>,
    u_cmd: Vec<T>,
    wheel: Vec<T>,
    u: Vec<T>,
    saturated: Vec<bool>,
}

/// Why a run ended before its last sample.
enum Stop {
    /// The core refused step `k`.
    Core(usize, ddmr_core::Error),
    /// A signal handler raised (KeyboardInterrupt for Ctrl-C).
    Signal(PyErr),
}

impl<T: Real> Buffers<T> {
    /// Room for `n` samples, or `MemoryError`.
    fn try_with_capacity(n: usize) -> PyResult<Self> {
        let (n2, n3) = (count(n, 2, "samples")?, count(n, 3, "samples")?);
        Ok(Self {
            t: try_vec(n, "t")?,
            q: try_vec(n3, "q")?,
            q_ref: try_vec(n3, "q_ref")?,
            u_ref: try_vec(n2, "u_ref")?,
            e: try_vec(n3, "e")?,
            u_cmd: try_vec(n2, "u_cmd")?,
            wheel: try_vec(n2, "wheel")?,
            u: try_vec(n2, "u")?,
            saturated: try_vec(n, "saturated")?,
        })
    }

    /// Runs up to `samples` steps into buffers with room for them; on a core
    /// error or a signal keeps what was recorded and says why it stopped.
    fn run<R: ddmr_core::reference::Reference<T>>(
        &mut self,
        mut sim: Simulation<T, R>,
        samples: usize,
    ) -> Option<Stop> {
        let b = self;
        for k in 0..samples {
            if k % SIGNAL_CHECK_STEPS == SIGNAL_CHECK_STEPS - 1 {
                if let Some(e) = pending_signal() {
                    return Some(Stop::Signal(e));
                }
            }
            let r = match sim.step() {
                Ok(r) => r,
                Err(e) => return Some(Stop::Core(k, e)),
            };
            let c = &r.command;
            b.t.push(r.t);
            b.q.extend_from_slice(r.q.as_slice());
            b.q_ref.extend_from_slice(c.reference.pose.as_slice());
            b.u_ref.extend_from_slice(&[c.reference.v, c.reference.w]);
            b.e.extend_from_slice(c.error.as_slice());
            b.u_cmd.extend_from_slice(c.demand.as_slice());
            b.wheel.extend_from_slice(c.wheels.as_slice());
            b.u.extend_from_slice(r.u.as_slice());
            b.saturated.push(c.saturated);
        }
        None
    }
}

#[allow(clippy::too_many_arguments)]
fn simulate_t<'py, T: crate::sampled::Pick + Element>(
    py: Python<'py>,
    trajectory: &Trajectory,
    law: Law<f64>,
    robot: &Robot,
    plant: Option<&Robot>,
    q0: (f64, f64, f64),
    samples: usize,
    dt: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let robot_t = robot.0.cast::<T>().py()?;
    let plant_t = match plant {
        Some(p) => p.0.cast::<T>().py()?,
        None => robot_t,
    };
    let traj = trajectory.0.prepare::<T>()?;
    let ctl = Controller::with_period(robot_t, law.cast::<T>().py()?, traj.source(), dt).py()?;
    let q0 = Pose::new(T::of_f64(q0.0), T::of_f64(q0.1), T::of_f64(q0.2));
    let sim = Simulation::with_plant(ctl, plant_t, q0).py()?;
    let mut b = Buffers::<T>::try_with_capacity(samples)?;
    let stop = py.detach(|| b.run(sim, samples));
    let d = PyDict::new(py);
    d.set_item("t", PyArray1::from_vec(py, b.t))?;
    d.set_item("q", to_array2(py, b.q, 3)?)?;
    d.set_item("q_ref", to_array2(py, b.q_ref, 3)?)?;
    d.set_item("u_ref", to_array2(py, b.u_ref, 2)?)?;
    d.set_item("e", to_array2(py, b.e, 3)?)?;
    d.set_item("u_cmd", to_array2(py, b.u_cmd, 2)?)?;
    d.set_item("wheel", to_array2(py, b.wheel, 2)?)?;
    d.set_item("u", to_array2(py, b.u, 2)?)?;
    d.set_item("saturated", PyArray1::from_vec(py, b.saturated))?;
    d.set_item("dt", dt)?;
    // The result type is Python's (a frozen dataclass with derived
    // properties); the binding only fills it.
    let result = py
        .import("ddmr.simulation")?
        .getattr("SimResult")?
        .call((), Some(&d))?;
    match stop {
        None => Ok(result),
        Some(Stop::Core(k, e)) => Err(SimulationError::new_err((
            format!("step {k}: {e}"),
            k,
            result.unbind(),
            to_py_value(py, e),
        ))),
        Some(Stop::Signal(e)) => {
            e.value(py).setattr("result", result)?;
            Err(e)
        }
    }
}

/// Runs `samples` control steps (t = 0, dt, …) of the closed loop and
/// returns a `ddmr.SimResult`. A step the core refuses raises
/// `ddmr.SimulationError` with the samples before it; a signal handler's
/// exception (KeyboardInterrupt for Ctrl-C) is raised with them as its
/// `.result`.
#[pyfunction]
#[pyo3(signature = (trajectory, law, robot, q0, samples, dt, dtype, plant=None))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    trajectory: PyRef<'py, Trajectory>,
    law: &Bound<'py, PyAny>,
    robot: PyRef<'py, Robot>,
    q0: (f64, f64, f64),
    samples: usize,
    dt: f64,
    dtype: &str,
    plant: Option<PyRef<'py, Robot>>,
) -> PyResult<Bound<'py, PyAny>> {
    let law = extract_law(law)?;
    let plant = plant.as_deref();
    dispatch!(
        dtype,
        simulate_t(py, &trajectory, law, &robot, plant, q0, samples, dt)
    )
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    Ok(())
}
