//! `ddmr._core`: the thin pyo3 layer over `ddmr-core`.
//!
//! **The rule: the binding only converts.** Every number comes from the
//! core; no formula, model, random generator or figure of merit is written
//! here. A module of this crate converts Python arguments to core values
//! (and refuses bad ones, naming the argument), maps core errors to Python
//! exceptions, releases the GIL and spreads independent work over threads,
//! and turns core results into NumPy arrays and dicts. Core errors become
//! `ddmr.errors.ParameterError` (a `ValueError` whose fields are the core
//! error's) and `ddmr.errors.SimulationError` (with the partial result). When a binding needs
//! a number the core does not yet give (a per-sample value, an encoder
//! reading, a shared reference sample), the core grows the function and
//! its doc comment states the operation order; the NumPy reference mirrors
//! it. Friendly signatures, defaults and docs live in the Python package
//! (`python/ddmr`).

mod args;
mod arrays;
mod avx2;
mod batch;
mod can;
mod classes;
mod controller;
mod conventions;
mod describe;
mod dtype;
mod emulator;
mod encoder;
mod errors;
mod guard;
mod ltv;
mod odometry;
mod primitives;
mod records;
mod runspec;
mod sampled;
mod simulate;
mod single;
mod supervision;

use pyo3::prelude::*;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    guard::init_numpy(m.py())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("DEFAULT_TS", ddmr_core::controller::DEFAULT_TS)?;
    m.add("DEFAULT_V_MIN", ddmr_core::gains::DEFAULT_V_MIN)?;
    classes::register(m)?;
    controller::register(m)?;
    dtype::register(m)?;
    ltv::register(m)?;
    sampled::register(m)?;
    primitives::register(m)?;
    single::register(m)?;
    simulate::register(m)?;
    runspec::register(m)?;
    batch::register(m)?;
    can::register(m)?;
    emulator::register(m)?;
    odometry::register(m)?;
    encoder::register(m)?;
    supervision::register(m)?;
    Ok(())
}
