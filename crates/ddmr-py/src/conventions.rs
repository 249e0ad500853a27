//! The two ways to give a robot's track: the paper's half-track b, or the
//! full wheel separation 2b that ROS (`wheel_separation`) and WPILib
//! (`trackwidth`) take. Exactly one, so that neither is silently ignored.

use pyo3::exceptions::PyTypeError;
use pyo3::PyResult;

/// The half-track b (m) from exactly one of `half_track`, `wheel_separation`.
///
/// Halving is exact in binary floating point (short of subnormals), so
/// `wheel_separation=0.16` gives the same robot as `half_track=0.08`.
pub fn half_track_of(half_track: Option<f64>, wheel_separation: Option<f64>) -> PyResult<f64> {
    match (half_track, wheel_separation) {
        (Some(b), None) => Ok(b),
        (None, Some(s)) => {
            if s.is_finite() && s > 0.0 {
                Ok(s * 0.5)
            } else {
                Err(crate::errors::parameter(
                    format!("wheel_separation must be finite and > 0, got {s}"),
                    "wheel_separation",
                    "finite and > 0",
                    Some(s),
                    None,
                ))
            }
        }
        (Some(_), Some(_)) => Err(PyTypeError::new_err(
            "Robot takes half_track (b, the paper's) or wheel_separation (2b, ROS's and WPILib's), not both",
        )),
        (None, None) => Err(PyTypeError::new_err(
            "Robot needs half_track (b, m) or wheel_separation (2b, m)",
        )),
    }
}
