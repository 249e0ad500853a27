//! The core's tick-counted supervision (`ddmr_core::supervision`), for the
//! test that ties it to the host's `ddmr.can.supervision` checks: a whole
//! run's reports in, the first trip out.

use crate::errors::IntoPy;
use ddmr_core::supervision::{Limits, Supervisor};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// One report between two ticks: `("heartbeat", axis, armed, faults)` or
/// `("estimate", axis, pos, vel)`; positions and velocities rounded to the
/// bus's f32.
#[derive(FromPyObject)]
enum Event {
    Heartbeat(String, usize, bool, u32),
    Estimate(String, usize, f64, f64),
}

/// One tick: the reports before it, the (right, left) commands after it.
type Tick = (Vec<Event>, Option<(f64, f64)>);

/// Runs `ticks`, each `(reports, commands)`: the reports that arrived
/// before the tick, then the (right, left) commands (rev/s) sent after it,
/// or None. Returns `(tick, fault, axis)` of the first trip (`fault` as
/// `ddmr run`'s exit status, axis 0 right, 1 left), or None.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (dt, vel_limit, stale_ticks, follow_tolerance, follow_ticks, jump_margin, heartbeat_ticks, ticks))]
fn supervise(
    dt: f64,
    vel_limit: f64,
    stale_ticks: u32,
    follow_tolerance: f64,
    follow_ticks: u32,
    jump_margin: f64,
    heartbeat_ticks: u32,
    ticks: Vec<Tick>,
) -> PyResult<Option<(usize, u8, usize)>> {
    let lim = Limits::new(
        dt,
        vel_limit,
        stale_ticks,
        follow_tolerance,
        follow_ticks,
        jump_margin,
        heartbeat_ticks,
    )
    .py()?;
    let mut sup = Supervisor::new(lim);
    let axis = |a: usize| {
        if a < ddmr_core::supervision::AXES {
            Ok(a)
        } else {
            Err(PyValueError::new_err(format!(
                "axis must be 0 or 1, got {a}"
            )))
        }
    };
    for (k, (events, commands)) in ticks.into_iter().enumerate() {
        for e in events {
            match e {
                Event::Heartbeat(kind, a, armed, faults) if kind == "heartbeat" => {
                    sup.heartbeat(axis(a)?, armed, faults)
                }
                Event::Estimate(kind, a, pos, vel) if kind == "estimate" => {
                    sup.estimate(axis(a)?, pos as f32, vel as f32)
                }
                _ => {
                    return Err(PyValueError::new_err(
                        "a report must be (\"heartbeat\", axis, armed, faults) or \
                         (\"estimate\", axis, pos, vel)",
                    ))
                }
            }
        }
        if let Some(t) = sup.check() {
            return Ok(Some((k, t.fault as u8, t.axis)));
        }
        if let Some((r, l)) = commands {
            sup.commanded(0, r);
            sup.commanded(1, l);
        }
    }
    Ok(None)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(supervise, m)?)?;
    Ok(())
}
