//! Whole closed-loop runs, with the GIL released.
//!
//! The buffers are sized by the user's duration/dt, so they are reserved
//! fallibly (`MemoryError`, not an abort), and the loop looks at pending
//! signals every [`SIGNAL_CHECK_STEPS`] steps so that Ctrl-C stops it.

use crate::arrays::dispatch;
use crate::classes::{extract_law, Robot, Trajectory};
use crate::errors::{to_py_value, IntoPy, SimulationError};
use crate::guard::{pending_signal, SIGNAL_CHECK_STEPS};
use crate::records::Columns;
use ddmr_core::lookahead::Lookahead;
use ddmr_core::reference::Reference;
use ddmr_core::{Controller, Law, Pose, Real, Simulation};
use numpy::Element;
use pyo3::prelude::*;

/// Why a run ended before its last sample.
enum Stop {
    /// The core refused step `k`.
    Core(usize, ddmr_core::Error),
    /// A signal handler raised (KeyboardInterrupt for Ctrl-C).
    Signal(PyErr),
}

/// Runs up to `samples` steps into columns with room for them; on a core
/// error or a signal keeps what was recorded and says why it stopped.
fn run<T: Real + Element, R: Reference<T>>(
    b: &mut Columns<T>,
    mut sim: Simulation<T, R>,
    samples: usize,
) -> Option<Stop> {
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
        b.push(r.t, &r.q, &r.command, &r.u);
    }
    None
}

/// The run, its checks in the order the caller's arguments are checked.
fn start<T: Real, R: Reference<T>>(
    robot: ddmr_core::Robot<T>,
    law: Law<T>,
    r: R,
    dt: f64,
    plant: ddmr_core::Robot<T>,
    q0: Pose<T>,
) -> PyResult<Simulation<T, R>> {
    let ctl = Controller::with_period(robot, law, r, dt).py()?;
    Simulation::with_plant(ctl, plant, q0).py()
}

/// The columns reserved, then the loop with the GIL released.
fn go<T: Real + Element, R: Reference<T> + Send>(
    py: Python<'_>,
    sim: Simulation<T, R>,
    samples: usize,
) -> PyResult<(Option<Stop>, Columns<T>)> {
    let mut b = Columns::<T>::try_with_capacity(samples, true)?;
    let stop = py.detach(|| run(&mut b, sim, samples));
    Ok((stop, b))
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
    let law_t = law.cast::<T>().py()?;
    let q0 = Pose::new(T::of_f64(q0.0), T::of_f64(q0.1), T::of_f64(q0.2));
    let source = traj.source();
    let (robot, plant) = (robot_t, plant_t);
    // The reference sampled 8 steps ahead in lanes where that pays (the
    // same bits either way: ddmr_core::lookahead).
    let (stop, b) = match crate::avx2::sampler(&source) {
        Some(sampler) => {
            let r = Lookahead::with_sampler(source, dt, sampler);
            go(py, start(robot, law_t, r, dt, plant, q0)?, samples)?
        }
        None => go(py, start(robot, law_t, source, dt, plant, q0)?, samples)?,
    };
    let d = b.into_dict(py)?;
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
    dtype: crate::dtype::Dtype,
    plant: Option<PyRef<'py, Robot>>,
) -> PyResult<Bound<'py, PyAny>> {
    let law = extract_law(law)?;
    // Level 2: the caller of ddmr.simulate, which calls this.
    crate::ltv::warn_period(py, &law, dt, 2)?;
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
