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
///
/// Sized for every sample up front and written by index: a `Vec::push` per
/// column and sample checked the capacity and moved a length nine times a
/// step; here one counter moves, and [`Columns::into_dict`] cuts the columns
/// to the samples written (a run that stopped early).
pub struct Columns<T> {
    /// Samples written so far.
    len: usize,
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

/// `n` zeros, or `MemoryError`.
fn zeros<T: Clone>(n: usize, zero: T, what: &str) -> PyResult<Vec<T>> {
    let mut v = try_vec(n, what)?;
    v.resize(n, zero);
    Ok(v)
}

/// Row `k` of a flat column of rows of `N`.
#[inline]
fn put<T: Copy, const N: usize>(col: &mut [T], k: usize, row: &[T]) {
    col[k * N..k * N + N].copy_from_slice(&row[..N]);
}

impl<T: Real + Element> Columns<T> {
    /// Room for `n` samples (with the pose column if `with_pose`), or
    /// `MemoryError`: `n` is the user's duration/dt.
    pub fn try_with_capacity(n: usize, with_pose: bool) -> PyResult<Self> {
        let (n2, n3) = (count(n, 2, "samples")?, count(n, 3, "samples")?);
        let z = T::ZERO;
        Ok(Self {
            len: 0,
            t: zeros(n, z, "t")?,
            q: if with_pose {
                Some(zeros(n3, z, "q")?)
            } else {
                None
            },
            q_ref: zeros(n3, z, "q_ref")?,
            u_ref: zeros(n2, z, "u_ref")?,
            e: zeros(n3, z, "e")?,
            u_cmd: zeros(n2, z, "u_cmd")?,
            wheel: zeros(n2, z, "wheel")?,
            u: zeros(n2, z, "u")?,
            saturated: zeros(n, false, "saturated")?,
        })
    }

    /// Writes the next sample: its time, the pose (kept if the columns have
    /// room for it), the controller's command and the body speeds applied.
    /// Panics past the `n` samples the columns were made for.
    #[inline]
    pub fn push(&mut self, t: T, q: &Pose<T>, c: &Command<T>, u: &BodySpeed<T>) {
        let k = self.len;
        self.t[k] = t;
        if let Some(col) = self.q.as_mut() {
            put::<T, 3>(col, k, q.as_slice());
        }
        put::<T, 3>(&mut self.q_ref, k, c.reference.pose.as_slice());
        put::<T, 2>(&mut self.u_ref, k, &[c.reference.v, c.reference.w]);
        put::<T, 3>(&mut self.e, k, c.error.as_slice());
        put::<T, 2>(&mut self.u_cmd, k, c.demand.as_slice());
        put::<T, 2>(&mut self.wheel, k, c.wheels.as_slice());
        put::<T, 2>(&mut self.u, k, u.as_slice());
        self.saturated[k] = c.saturated;
        self.len = k + 1;
    }

    /// The columns as a dict of NumPy arrays named as `ddmr.SimResult`'s
    /// fields (no copy: the arrays take the buffers).
    pub fn into_dict(mut self, py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        let n = self.len;
        let d = PyDict::new(py);
        self.t.truncate(n);
        self.saturated.truncate(n);
        d.set_item("t", PyArray1::from_vec(py, self.t))?;
        if let Some(mut q) = self.q {
            q.truncate(3 * n);
            d.set_item("q", to_array2(py, q, 3)?)?;
        }
        let cut = |mut v: Vec<T>, k: usize| {
            v.truncate(k * n);
            v
        };
        d.set_item("q_ref", to_array2(py, cut(self.q_ref, 3), 3)?)?;
        d.set_item("u_ref", to_array2(py, cut(self.u_ref, 2), 2)?)?;
        d.set_item("e", to_array2(py, cut(self.e, 3), 3)?)?;
        d.set_item("u_cmd", to_array2(py, cut(self.u_cmd, 2), 2)?)?;
        d.set_item("wheel", to_array2(py, cut(self.wheel, 2), 2)?)?;
        d.set_item("u", to_array2(py, cut(self.u, 2), 2)?)?;
        d.set_item("saturated", PyArray1::from_vec(py, self.saturated))?;
        Ok(d)
    }
}
