//! Tracking laws: feed-forward of the reference speeds plus feedback of the
//! tracking error.

use crate::gains::{GainSet, Gains};
use crate::real::Real;
use crate::{math, BodySpeed, TrackingError};

/// The paper's law, eqs. (12) and (16):
/// v = v_r·cos e3 + k1·e1, ω = ω_r + sign(v_r)·k2·e2 + k3·e3.
///
/// Operation order: v = v_r·cos(e3) + k1·e1;
/// ω = (ω_r + (sign(v_r)·k2)·e2) + k3·e3.
#[inline]
pub fn linear_feedback<T: Real>(
    e: &TrackingError<T>,
    v_r: T,
    w_r: T,
    k: &GainSet<T>,
) -> BodySpeed<T> {
    let v = v_r * math::cos(e[2]) + k.k1 * e[0];
    let w = w_r + math::sign(v_r) * k.k2 * e[1] + k.k3 * e[2];
    BodySpeed::new(v, w)
}

/// A selectable tracking law.
///
/// An enum rather than a trait object: the firmware and the batched
/// simulator hold it by value, with no allocation and no dynamic dispatch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Law<T> {
    /// The paper's linear law with one of its gain forms.
    Linear(Gains<T>),
}

impl<T: Real> Law<T> {
    /// The body-speed command (before saturation) for tracking error `e`
    /// against a reference moving at (v_r, ω_r).
    #[inline]
    pub fn command(&self, e: &TrackingError<T>, v_r: T, w_r: T) -> BodySpeed<T> {
        match self {
            Law::Linear(g) => linear_feedback(e, v_r, w_r, &g.at(v_r, w_r)),
        }
    }

    /// Converts to another scalar type, validating again.
    pub fn cast<U: Real>(&self) -> Result<Law<U>, crate::Error> {
        Ok(match self {
            Law::Linear(g) => Law::Linear(g.cast()?),
        })
    }
}

impl<T> From<Gains<T>> for Law<T> {
    fn from(g: Gains<T>) -> Self {
        Law::Linear(g)
    }
}
