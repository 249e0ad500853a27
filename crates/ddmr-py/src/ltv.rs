//! The LTV unicycle law's gain table across the boundary: built from the
//! table Python computed (SciPy's Riccati solver), read back as plain lists.

use crate::classes::Law;
use crate::errors::IntoPy;
use ddmr_core::ltv::{Axis, GainTable};
use nalgebra::Matrix2x3;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The table's grid and gains as `Law.params` shows them.
pub fn table_params(d: &Bound<'_, PyDict>, t: &GainTable<f64>) -> PyResult<()> {
    let (v, w) = (t.v_axis(), t.w_axis());
    d.set_item("v_start", v.start)?;
    d.set_item("v_step", v.step)?;
    d.set_item("v_nodes", v.n)?;
    d.set_item("w_start", w.start)?;
    d.set_item("w_step", w.step)?;
    d.set_item("w_nodes", w.n)?;
    let k: Vec<[[f64; 3]; 2]> = t
        .gains()
        .iter()
        .map(|m| {
            [
                [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
                [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
            ]
        })
        .collect();
    d.set_item("K", k)?;
    Ok(())
}

/// law_ltv(v_start, v_step, v_nodes, w_start, w_step, w_nodes, K) -> Law
///
/// The LTV unicycle law over a gain table: K[iv·w_nodes + iw] is the 2×3
/// LQR gain (rows v, ω; columns e1, e2, e3) at v_r = v_start + iv·v_step
/// (m/s), ω_r = w_start + iw·w_step (rad/s); at most 64 nodes in all. Use
/// `ddmr.controllers.ltv`, which computes the table.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn law_ltv(
    v_start: f64,
    v_step: f64,
    v_nodes: usize,
    w_start: f64,
    w_step: f64,
    w_nodes: usize,
    k: Vec<[[f64; 3]; 2]>,
) -> PyResult<Law> {
    let k: Vec<Matrix2x3<f64>> = k
        .iter()
        .map(|m| Matrix2x3::new(m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2]))
        .collect();
    let v = Axis {
        start: v_start,
        step: v_step,
        n: v_nodes,
    };
    let w = Axis {
        start: w_start,
        step: w_step,
        n: w_nodes,
    };
    Ok(Law(ddmr_core::Law::Ltv(GainTable::new(v, w, &k).py()?)))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(law_ltv, m)?)?;
    Ok(())
}
