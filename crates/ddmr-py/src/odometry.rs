//! Wheel odometry for `ddmr.can` and the parity harness: the core's
//! `Odometry`, streaming (one update a feedback frame) or over a whole
//! array of wheel positions.

use crate::arrays::{dispatch, read_rows, rows_to_array};
use crate::classes::Robot;
use crate::errors::IntoPy;
use ddmr_core::{Pose, Real};
use numpy::Element;
use pyo3::prelude::*;

/// Streaming wheel odometry in float64 (the bus's f32 positions widen exactly).
#[pyclass(module = "ddmr._core", name = "Odometry")]
pub struct Odometry(ddmr_core::Odometry<f64>);

#[pymethods]
impl Odometry {
    #[new]
    #[pyo3(signature = (robot, q0=None))]
    fn new(robot: &Bound<'_, PyAny>, q0: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let robot: PyRef<'_, Robot> = robot.extract().map_err(|_| {
            pyo3::exceptions::PyTypeError::new_err(format!(
                "robot must be a ddmr.Robot, got {}",
                robot
                    .get_type()
                    .name()
                    .map(|n| n.to_string())
                    .unwrap_or_default()
            ))
        })?;
        let [x, y, th] = match q0 {
            Some(q) if !q.is_none() => crate::args::finite_n::<3>(q, "q0")?,
            _ => [0.0; 3],
        };
        Ok(Odometry(
            ddmr_core::Odometry::new(robot.0, Pose::new(x, y, th)).py()?,
        ))
    }

    /// Advances with absolute wheel positions (rev; right, left); returns the pose.
    fn update(
        &mut self,
        right_rev: &Bound<'_, PyAny>,
        left_rev: &Bound<'_, PyAny>,
    ) -> PyResult<(f64, f64, f64)> {
        let r = crate::args::finite(right_rev, "right_rev")?;
        let l = crate::args::finite(left_rev, "left_rev")?;
        let q = self.0.update(r, l).py()?;
        Ok((q[0], q[1], q[2]))
    }

    fn reset(&mut self, q: &Bound<'_, PyAny>) -> PyResult<()> {
        let [x, y, th] = crate::args::finite_n::<3>(q, "q")?;
        self.0.reset(Pose::new(x, y, th)).py()
    }

    #[getter]
    fn pose(&self) -> (f64, f64, f64) {
        let q = self.0.pose();
        (q[0], q[1], q[2])
    }

    #[getter]
    fn last_positions(&self) -> Option<(f64, f64)> {
        self.0.last_positions()
    }
}

fn odometry_track_t<'py, T: Real + Element>(
    py: Python<'py>,
    robot: &Robot,
    q0: (f64, f64, f64),
    positions: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let c = T::of_f64;
    let mut odo = ddmr_core::Odometry::new(
        robot.0.cast::<T>().py()?,
        Pose::new(c(q0.0), c(q0.1), c(q0.2)),
    )
    .py()?;
    let rows = read_rows::<T, 2>(positions, "positions")?;
    let mut out = Vec::with_capacity(rows.len());
    for (i, p) in rows.iter().enumerate() {
        let q = odo
            .update(p[0], p[1])
            .map_err(|e| crate::errors::to_py_at(i, e))?;
        out.push(q);
    }
    rows_to_array(py, &out)
}

/// Poses after each row of absolute wheel positions (rev; right, left).
#[pyfunction]
fn odometry_track<'py>(
    py: Python<'py>,
    robot: PyRef<'py, Robot>,
    q0: (f64, f64, f64),
    positions: &Bound<'py, PyAny>,
    dtype: crate::dtype::Dtype,
) -> PyResult<Bound<'py, PyAny>> {
    dispatch!(dtype, odometry_track_t(py, &robot, q0, positions))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(odometry_track, m)?)?;
    m.add_class::<Odometry>()?;
    Ok(())
}
