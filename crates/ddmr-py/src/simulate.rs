//! Whole closed-loop runs, with the GIL released.

use crate::arrays::{dispatch, to_array2};
use crate::classes::{extract_law, Robot, Trajectory};
use crate::errors::IntoPy;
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

impl<T: Real> Buffers<T> {
    fn with_capacity(n: usize) -> Self {
        Self {
            t: Vec::with_capacity(n),
            q: Vec::with_capacity(3 * n),
            q_ref: Vec::with_capacity(3 * n),
            u_ref: Vec::with_capacity(2 * n),
            e: Vec::with_capacity(3 * n),
            u_cmd: Vec::with_capacity(2 * n),
            wheel: Vec::with_capacity(2 * n),
            u: Vec::with_capacity(2 * n),
            saturated: Vec::with_capacity(n),
        }
    }

    /// Runs `samples` steps; on a core error keeps what was recorded and
    /// returns the error with the failing step's index.
    fn run<R: ddmr_core::reference::Reference<T>>(
        mut sim: Simulation<T, R>,
        samples: usize,
    ) -> (Self, Option<(usize, ddmr_core::Error)>) {
        let mut b = Self::with_capacity(samples);
        for k in 0..samples {
            let r = match sim.step() {
                Ok(r) => r,
                Err(e) => return (b, Some((k, e))),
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
        (b, None)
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
) -> PyResult<Bound<'py, PyDict>> {
    let robot_t = robot.0.cast::<T>().py()?;
    let plant_t = match plant {
        Some(p) => p.0.cast::<T>().py()?,
        None => robot_t,
    };
    let traj = trajectory.0.prepare::<T>()?;
    let ctl = Controller::new(robot_t, law.cast::<T>().py()?, traj.source(), T::of_f64(dt)).py()?;
    let q0 = Pose::new(T::of_f64(q0.0), T::of_f64(q0.1), T::of_f64(q0.2));
    let sim = Simulation::with_plant(ctl, plant_t, q0).py()?;
    let (b, err) = py.detach(|| Buffers::run(sim, samples));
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
    match err {
        Some((k, e)) => d.set_item("error", (k, e.to_string()))?,
        None => d.set_item("error", py.None())?,
    }
    Ok(d)
}

/// Runs `samples` control steps (t = 0, dt, …) of the closed loop; returns a
/// dict of arrays, and `error` = (step, message) if the core refused a step.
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
) -> PyResult<Bound<'py, PyDict>> {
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
