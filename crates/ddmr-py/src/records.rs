//! The per-sample arrays of a run (`ddmr.simulate`) or of a batch of
//! control steps (`Controller.step_many`): one builder for both, so that the
//! two dicts have the same keys, order and dtypes by construction.

use crate::arrays::to_array2;
use crate::guard::{count, try_vec};
use ddmr_core::{BodySpeed, Command, Pose, Real};
use numpy::{Element, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Flat, row-major columns in the run's scalar type; the binding owns the
/// memory so that the core never allocates.
pub struct Columns<T> {
    t: Vec<T>,
    /// The true pose, for a simulated run; `None` where the caller gave the
    /// poses (step_many), which are not repeated back.
    q: Option<Vec<T>>,
    q_ref: Vec<T>,
    u_ref: Vec<T>,
    e: Vec<T>,
    u_cmd: Vec<T>,
    wheel: Vec<T>,
    u: Vec<T>,
    saturated: Vec<bool>,
}

impl<T: Real + Element> Columns<T> {
    /// Room for `n` samples (with the pose column if `with_pose`), or
    /// `MemoryError`: `n` is the user's duration/dt.
    pub fn try_with_capacity(n: usize, with_pose: bool) -> PyResult<Self> {
        let (n2, n3) = (count(n, 2, "samples")?, count(n, 3, "samples")?);
        Ok(Self {
            t: try_vec(n, "t")?,
            q: if with_pose {
                Some(try_vec(n3, "q")?)
            } else {
                None
            },
            q_ref: try_vec(n3, "q_ref")?,
            u_ref: try_vec(n2, "u_ref")?,
            e: try_vec(n3, "e")?,
            u_cmd: try_vec(n2, "u_cmd")?,
            wheel: try_vec(n2, "wheel")?,
            u: try_vec(n2, "u")?,
            saturated: try_vec(n, "saturated")?,
        })
    }

    /// Appends one sample: its time, the pose (kept if the columns have
    /// room for it), the controller's command and the body speeds applied.
    #[inline]
    pub fn push(&mut self, t: T, q: &Pose<T>, c: &Command<T>, u: &BodySpeed<T>) {
        self.t.push(t);
        if let Some(col) = self.q.as_mut() {
            col.extend_from_slice(q.as_slice());
        }
        self.q_ref.extend_from_slice(c.reference.pose.as_slice());
        self.u_ref
            .extend_from_slice(&[c.reference.v, c.reference.w]);
        self.e.extend_from_slice(c.error.as_slice());
        self.u_cmd.extend_from_slice(c.demand.as_slice());
        self.wheel.extend_from_slice(c.wheels.as_slice());
        self.u.extend_from_slice(u.as_slice());
        self.saturated.push(c.saturated);
    }

    /// The columns as a dict of NumPy arrays named as `ddmr.SimResult`'s
    /// fields (no copy: the arrays take the buffers).
    pub fn into_dict(self, py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("t", PyArray1::from_vec(py, self.t))?;
        if let Some(q) = self.q {
            d.set_item("q", to_array2(py, q, 3)?)?;
        }
        d.set_item("q_ref", to_array2(py, self.q_ref, 3)?)?;
        d.set_item("u_ref", to_array2(py, self.u_ref, 2)?)?;
        d.set_item("e", to_array2(py, self.e, 3)?)?;
        d.set_item("u_cmd", to_array2(py, self.u_cmd, 2)?)?;
        d.set_item("wheel", to_array2(py, self.wheel, 2)?)?;
        d.set_item("u", to_array2(py, self.u, 2)?)?;
        d.set_item("saturated", PyArray1::from_vec(py, self.saturated))?;
        Ok(d)
    }
}
