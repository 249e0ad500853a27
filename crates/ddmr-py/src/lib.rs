//! `ddmr._core`: the thin pyo3 layer over `ddmr-core`.
//!
//! Nothing here computes: every number comes from the core. The layer
//! converts arguments, maps core errors to `ddmr.errors.ParameterError`
//! (a `ValueError` whose fields are the core error's), releases the GIL for
//! loops and hands results back as NumPy arrays. Friendly signatures,
//! defaults and docs live in the Python package (`python/ddmr`).

mod args;
mod arrays;
mod batch;
mod can;
mod classes;
mod controller;
mod conventions;
mod emulator;
mod errors;
mod guard;
mod ltv;
mod primitives;
mod sampled;
mod simulate;
mod single;

use pyo3::prelude::*;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    guard::init_numpy(m.py())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("DEFAULT_TS", ddmr_core::controller::DEFAULT_TS)?;
    m.add("DEFAULT_V_MIN", ddmr_core::gains::DEFAULT_V_MIN)?;
    classes::register(m)?;
    controller::register(m)?;
    ltv::register(m)?;
    sampled::register(m)?;
    primitives::register(m)?;
    single::register(m)?;
    simulate::register(m)?;
    batch::register(m)?;
    can::register(m)?;
    emulator::register(m)?;
    Ok(())
}
