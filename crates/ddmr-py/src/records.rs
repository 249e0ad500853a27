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
/// Reserved for every sample up front and written by index into the
/// reserved room: a `Vec::push` per column and sample checked the capacity
/// and moved a length nine times a step, and zeroing the columns first
/// (`resize`, `calloc`) wrote the whole result once more than the loop does
/// (a `memset` of a sixth of a step's instructions). Here one counter moves,
/// and [`Columns::into_dict`] gives each column the length of the samples
/// written (fewer if a run stopped early).
pub struct Columns<T> {
    /// Samples written so far: rows `0..len` of every column are written,
    /// nothing beyond.
    len: usize,
    /// The samples the columns have room for.
    cap: usize,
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

/// Writes row `k` of a flat column of rows of `N` into its reserved room
/// (the vector's length stays 0 until [`filled`]).
///
/// # Safety
/// `col` must have capacity for at least `(k + 1)·N` elements.
#[inline(always)]
unsafe fn put<T: Copy, const N: usize>(col: &mut Vec<T>, k: usize, row: &[T; N]) {
    let p = col.as_mut_ptr();
    for (i, &v) in row.iter().enumerate() {
        // SAFETY: k·N + i < (k + 1)·N <= capacity (the caller's promise).
        unsafe { p.add(k * N + i).write(v) };
    }
}

/// The column with its first `n` rows of `N`, which `put` wrote.
fn filled<T: Copy, const N: usize>(mut col: Vec<T>, n: usize) -> Vec<T> {
    assert!(n * N <= col.capacity());
    // SAFETY: `Columns::push` wrote elements 0..n·N of this column (every
    // row k < n, all N of its elements, through `put`) within the reserved
    // capacity checked above; the vector's length was 0 until here, and a
    // `T: Copy` needs no drop.
    unsafe { col.set_len(n * N) };
    col
}

impl<T: Real + Element> Columns<T> {
    /// Room for `n` samples (with the pose column if `with_pose`), or
    /// `MemoryError`: `n` is the user's duration/dt.
    pub fn try_with_capacity(n: usize, with_pose: bool) -> PyResult<Self> {
        let (n2, n3) = (count(n, 2, "samples")?, count(n, 3, "samples")?);
        Ok(Self {
            len: 0,
            cap: n,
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

    /// Writes the next sample: its time, the pose (kept if the columns have
    /// room for it), the controller's command and the body speeds applied.
    /// Panics past the `n` samples the columns were made for.
    #[inline]
    pub fn push(&mut self, t: T, q: &Pose<T>, c: &Command<T>, u: &BodySpeed<T>) {
        let k = self.len;
        assert!(k < self.cap, "more samples than the columns were made for");
        // SAFETY: every column was reserved for `cap` rows of its width
        // (`try_with_capacity`), and k < cap.
        unsafe {
            put(&mut self.t, k, &[t]);
            if let Some(col) = self.q.as_mut() {
                put(col, k, &[q[0], q[1], q[2]]);
            }
            put(&mut self.q_ref, k, &[c.q_ref[0], c.q_ref[1], c.q_ref[2]]);
            put(&mut self.u_ref, k, &[c.u_ref[0], c.u_ref[1]]);
            put(&mut self.e, k, &[c.e[0], c.e[1], c.e[2]]);
            put(&mut self.u_cmd, k, &[c.u_cmd[0], c.u_cmd[1]]);
            put(&mut self.wheel, k, &[c.wheel[0], c.wheel[1]]);
            put(&mut self.u, k, &[u[0], u[1]]);
            put(&mut self.saturated, k, &[c.saturated]);
        }
        self.len = k + 1;
    }

    /// The columns as a dict of NumPy arrays named as `ddmr.SimResult`'s
    /// fields (no copy: the arrays take the buffers).
    pub fn into_dict(self, py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        let n = self.len;
        let d = PyDict::new(py);
        d.set_item("t", PyArray1::from_vec(py, filled::<T, 1>(self.t, n)))?;
        if let Some(q) = self.q {
            d.set_item("q", to_array2(py, filled::<T, 3>(q, n), 3)?)?;
        }
        d.set_item("q_ref", to_array2(py, filled::<T, 3>(self.q_ref, n), 3)?)?;
        d.set_item("u_ref", to_array2(py, filled::<T, 2>(self.u_ref, n), 2)?)?;
        d.set_item("e", to_array2(py, filled::<T, 3>(self.e, n), 3)?)?;
        d.set_item("u_cmd", to_array2(py, filled::<T, 2>(self.u_cmd, n), 2)?)?;
        d.set_item("wheel", to_array2(py, filled::<T, 2>(self.wheel, n), 2)?)?;
        d.set_item("u", to_array2(py, filled::<T, 2>(self.u, n), 2)?)?;
        let sat = filled::<bool, 1>(self.saturated, n);
        d.set_item("saturated", PyArray1::from_vec(py, sat))?;
        Ok(d)
    }
}
