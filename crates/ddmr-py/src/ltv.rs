//! The LTV unicycle law's gain table across the boundary: designed by the
//! core's LQR solver (`ltv_lqr`, `law_ltv_lqr`) or given as numbers
//! (`law_ltv`), read back as plain lists; and the check that a table runs
//! at the period it was designed for.

use crate::classes::Law;
use crate::errors::IntoPy;
use ddmr_core::lqr::{self, Weights};
use ddmr_core::ltv::{Axis, GainTable};
use nalgebra::{Matrix2x3, SMatrix};
use pyo3::exceptions::PyUserWarning;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::ffi::CString;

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
    d.set_item("dt", t.dt())?;
    Ok(())
}

/// A UserWarning (at `stacklevel`) when `law` is an LTV law designed for a
/// period other than the loop's `dt`: its discrete-time gains are then
/// those of another sampling, which can be far from right (or unstable).
pub fn warn_period(
    py: Python<'_>,
    law: &ddmr_core::Law<f64>,
    dt: f64,
    stacklevel: i32,
) -> PyResult<()> {
    let ddmr_core::Law::Ltv(table) = law else {
        return Ok(());
    };
    let Some(design) = table.dt() else {
        return Ok(());
    };
    // Equal up to rounding (1/50 computed two ways): the same period.
    if (design - dt).abs() <= 1e-9 * design.abs().max(dt.abs()) {
        return Ok(());
    }
    let message = format!(
        "the LTV law's gains were designed for dt = {design} s but the loop runs at \
         dt = {dt} s: build it with ddmr.controllers.ltv(dt={dt})"
    );
    let message = CString::new(message).expect("no NUL in a formatted float");
    PyErr::warn(py, &py.get_type::<PyUserWarning>(), &message, stacklevel)
}

fn rows<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Vec<Vec<f64>> {
    (0..R)
        .map(|i| (0..C).map(|j| m[(i, j)]).collect())
        .collect()
}

/// ltv_lqr(v_r, w_r, qelems, relems, dt) -> dict
///
/// The LQR design of the LTV law at reference speeds (v_r m/s, ω_r rad/s)
/// for control period dt (s), weights by Bryson's rule from qelems (m, m,
/// rad) and relems (m/s, rad/s): a dict of K (2×3), P (the discrete
/// Riccati solution, 3×3), Ad (3×3) and Bd (3×2) (the zero-order-hold
/// model) as nested lists, and the Riccati doubling's iterations and last
/// relative change.
#[pyfunction]
fn ltv_lqr<'py>(
    py: Python<'py>,
    v_r: f64,
    w_r: f64,
    qelems: [f64; 3],
    relems: [f64; 2],
    dt: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let d = lqr::gain(v_r, w_r, &Weights { qelems, relems }, dt).py()?;
    let out = PyDict::new(py);
    out.set_item("K", rows(&d.k))?;
    out.set_item("P", rows(&d.p))?;
    out.set_item("Ad", rows(&d.ad))?;
    out.set_item("Bd", rows(&d.bd))?;
    out.set_item("iterations", d.iterations)?;
    out.set_item("change", d.change)?;
    Ok(out)
}

/// law_ltv_lqr(qelems, relems, dt, v_start, v_step, v_nodes, w_start, w_step, w_nodes) -> Law
///
/// The LTV unicycle law with its gain table designed by the core: the LQR
/// gain (`ltv_lqr`) at every node v_r = v_start + iv·v_step (m/s),
/// ω_r = w_start + iw·w_step (rad/s); at most 64 nodes in all. The law
/// keeps dt (`params["dt"]`). Use `ddmr.controllers.ltv`.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn law_ltv_lqr(
    qelems: [f64; 3],
    relems: [f64; 2],
    dt: f64,
    v_start: f64,
    v_step: f64,
    v_nodes: usize,
    w_start: f64,
    w_step: f64,
    w_nodes: usize,
) -> PyResult<Law> {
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
    let table = lqr::gain_table(&Weights { qelems, relems }, dt, v, w).py()?;
    Ok(Law(ddmr_core::Law::Ltv(table)))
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
    m.add_function(wrap_pyfunction!(law_ltv_lqr, m)?)?;
    m.add_function(wrap_pyfunction!(ltv_lqr, m)?)?;
    Ok(())
}
