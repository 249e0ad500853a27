//! `RunSpec`: one run of a batch, converted and validated once, while the
//! GIL is held, so that the scorer threads only read plain Rust values.

use crate::args::finite_n;
use crate::classes::{extract_law, Robot, Trajectory};
use crate::errors::IntoPy;
use ddmr_core::encoder::Encoder;
use ddmr_core::Law;
use pyo3::prelude::*;

/// Encoder feedback of a run: the quantiser and its noise seed.
#[derive(Clone, Copy, Debug)]
pub struct Encoders {
    pub encoder: Encoder<f64>,
    pub seed: u64,
}

/// What a batch run needs, in the core's types.
#[derive(Clone)]
pub struct Spec {
    pub trajectory: crate::sampled::Kind,
    pub law: Law<f64>,
    pub robot: ddmr_core::Robot<f64>,
    pub plant: ddmr_core::Robot<f64>,
    pub q0: [f64; 3],
    pub encoders: Option<Encoders>,
}

/// One run of `simulate_batch`: what to track, how, with which robot (and
/// plant), from where, and optionally through which encoders.
///
/// RunSpec(trajectory, law, robot, q0, plant=None, encoder_cpr=None,
///         encoder_noise_counts=0.0, encoder_seed=0)
///
/// Without `encoder_cpr` the controller sees the true pose; with it, the
/// pose its odometry makes of wheel encoders of that many counts a turn
/// (`ddmr.encoder`'s model). Raises ValueError naming the argument and its
/// allowed range (the core's names: `cpr`, `noise_counts`).
#[pyclass(module = "ddmr._core", name = "RunSpec", frozen)]
pub struct RunSpec(pub Spec);

#[pymethods]
impl RunSpec {
    #[new]
    #[pyo3(signature = (trajectory, law, robot, q0, plant=None, encoder_cpr=None, encoder_noise_counts=0.0, encoder_seed=0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        trajectory: PyRef<'_, Trajectory>,
        law: &Bound<'_, PyAny>,
        robot: PyRef<'_, Robot>,
        q0: &Bound<'_, PyAny>,
        plant: Option<PyRef<'_, Robot>>,
        encoder_cpr: Option<f64>,
        encoder_noise_counts: f64,
        encoder_seed: u64,
    ) -> PyResult<Self> {
        let encoders = match encoder_cpr {
            None => None,
            Some(cpr) => Some(Encoders {
                encoder: Encoder::new(cpr, encoder_noise_counts).py()?,
                seed: encoder_seed,
            }),
        };
        Ok(RunSpec(Spec {
            trajectory: trajectory.0.clone(),
            law: extract_law(law)?,
            robot: robot.0,
            plant: plant.map_or(robot.0, |p| p.0),
            q0: finite_n::<3>(q0, "q0")?,
            encoders,
        }))
    }

    fn __repr__(&self) -> String {
        let s = &self.0;
        let enc = s.encoders.map_or("None".to_string(), |e| {
            format!(
                "(cpr={}, noise_counts={}, seed={})",
                e.encoder.cpr(),
                e.encoder.noise_counts(),
                e.seed
            )
        });
        format!(
            "RunSpec(q0=({}, {}, {}), encoders={enc})",
            s.q0[0], s.q0[1], s.q0[2]
        )
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<RunSpec>()
}
