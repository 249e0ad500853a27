//! What keeps a long or large call from taking the process down: allocation
//! that fails as `MemoryError` instead of aborting, and a look at pending
//! signals every few thousand steps so that Ctrl-C stops a loop that runs
//! with the GIL released.

use pyo3::exceptions::PyMemoryError;
use pyo3::prelude::*;

/// Steps between two looks at pending signals. A control step costs well
/// under a microsecond, so this is a few milliseconds of work: Ctrl-C is
/// seen long before a human notices, and re-taking the GIL this rarely costs
/// nothing measurable.
pub const SIGNAL_CHECK_STEPS: usize = 4096;

/// An empty vector with room for `n` elements, or `MemoryError`.
///
/// `Vec::with_capacity` aborts the process when the allocator refuses;
/// sizes here come from the user (duration/dt), so refusal must be an
/// exception the caller can handle.
pub fn try_vec<T>(n: usize, what: &str) -> PyResult<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| {
        PyMemoryError::new_err(format!(
            "cannot allocate {what}: {n} elements of {} bytes",
            core::mem::size_of::<T>()
        ))
    })?;
    Ok(v)
}

/// `n·k` elements, or `MemoryError` if the count itself overflows.
pub fn count(n: usize, k: usize, what: &str) -> PyResult<usize> {
    n.checked_mul(k)
        .ok_or_else(|| PyMemoryError::new_err(format!("cannot allocate {what}: {n}×{k} elements")))
}

/// The exception a pending signal raises (KeyboardInterrupt for SIGINT),
/// if any; briefly re-acquires the GIL, so it may be called from code that
/// runs detached. Python runs signal handlers on its main thread only, so
/// worker threads must not call this: they watch a flag the main thread sets.
pub fn pending_signal() -> Option<PyErr> {
    Python::attach(|py| py.check_signals().err())
}

/// Loads NumPy's C API now, while the module is imported, rather than at
/// the first array call: loading it imports Python modules, and if that
/// happens while a Ctrl-C is pending, rust-numpy panics (a PanicException
/// with a Rust backtrace) instead of letting the KeyboardInterrupt through.
/// Here, an import that fails makes `import ddmr._core` fail normally.
pub fn init_numpy(py: Python<'_>) -> PyResult<()> {
    let numpy = py.import("numpy")?;
    let major: u32 = numpy
        .getattr("__version__")?
        .extract::<String>()?
        .split('.')
        .next()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2);
    py.import(if major >= 2 {
        "numpy._core.multiarray"
    } else {
        "numpy.core.multiarray"
    })?;
    // SAFETY: a call with no arguments that only reads the ABI version; it
    // initialises rust-numpy's table of the C API as a side effect.
    let _ = unsafe { numpy::PY_ARRAY_API.PyArray_GetNDArrayCVersion(py) };
    Ok(())
}
