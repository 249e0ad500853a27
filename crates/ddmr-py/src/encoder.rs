//! The core's incremental-encoder model for `ddmr.encoder` (the emulator's
//! axes and anyone who wants the counts the batch scorer's encoders read),
//! and libm's `log` for the NumPy reference's twin of its noise.

use crate::errors::IntoPy;
use ddmr_core::encoder::{Encoder as CoreEncoder, Noise};
use pyo3::prelude::*;

/// An incremental encoder: the floor of position·cpr (+ seeded Gaussian
/// noise of `noise_counts` counts standard deviation).
///
/// Encoder(cpr, noise_counts=0.0, seed=0)
///
/// The very model `ddmr.experiments.batch.Encoders` closes the batch
/// scorer's loop through. Raises ValueError naming the argument and its
/// allowed range.
#[pyclass(module = "ddmr._core", name = "Encoder")]
pub struct Encoder {
    model: CoreEncoder<f64>,
    noise: Noise,
    seed: u64,
}

#[pymethods]
impl Encoder {
    #[new]
    #[pyo3(signature = (cpr, noise_counts=None, seed=None))]
    fn new(
        cpr: &Bound<'_, PyAny>,
        noise_counts: Option<&Bound<'_, PyAny>>,
        seed: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let cpr = crate::args::real(cpr, "cpr")?;
        let noise_counts = match noise_counts {
            Some(n) => crate::args::real(n, "noise_counts")?,
            None => 0.0,
        };
        let seed: u64 = match seed {
            None => 0,
            Some(s) => {
                let refused = || {
                    crate::errors::parameter_obj(
                        format!("seed must be an int in [0, 2**64), got {s}"),
                        "seed",
                        "an int in [0, 2**64)",
                        s,
                    )
                };
                if s.is_instance_of::<pyo3::types::PyBool>() {
                    return Err(refused());
                }
                s.extract().map_err(|_| refused())?
            }
        };
        Ok(Self {
            model: CoreEncoder::new(cpr, noise_counts).py()?,
            noise: Noise::seeded(seed),
            seed,
        })
    }

    /// The count at `position_rev` (rev); draws noise if `noise_counts` > 0.
    fn count(&mut self, position_rev: &Bound<'_, PyAny>) -> PyResult<f64> {
        let x = crate::args::finite(position_rev, "position_rev")?;
        Ok(self.model.count(x, &mut self.noise))
    }

    /// The position the encoder reports (rev): `count(position_rev) / cpr`.
    fn read(&mut self, position_rev: &Bound<'_, PyAny>) -> PyResult<f64> {
        let x = crate::args::finite(position_rev, "position_rev")?;
        Ok(self.model.read(x, &mut self.noise))
    }

    #[getter]
    fn cpr(&self) -> f64 {
        self.model.cpr()
    }

    #[getter]
    fn noise_counts(&self) -> f64 {
        self.model.noise_counts()
    }

    #[getter]
    fn seed(&self) -> u64 {
        self.seed
    }

    fn __repr__(&self) -> String {
        format!(
            "Encoder(cpr={}, noise_counts={}, seed={})",
            self.model.cpr(),
            self.model.noise_counts(),
            self.seed
        )
    }
}

/// libm's natural logarithm, elementwise (float64): the reference's only
/// route to the `log` of the encoder noise.
#[pyfunction]
fn libm_log<'py>(
    py: Python<'py>,
    x: numpy::PyReadonlyArray1<'py, f64>,
) -> Bound<'py, numpy::PyArray1<f64>> {
    let out: Vec<f64> = x.as_array().iter().map(|&v| libm::log(v)).collect();
    numpy::PyArray1::from_vec(py, out)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Encoder>()?;
    m.add_function(wrap_pyfunction!(libm_log, m)?)?;
    Ok(())
}
