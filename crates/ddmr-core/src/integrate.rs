//! Fixed-step fourth-order Runge–Kutta over a [`Dynamics`] trait.
//!
//! A trait rather than a closure so that a firmware can integrate without
//! boxing and the optimiser can inline the model. The input is held constant
//! over the step (zero-order hold), as a digital controller applies it.

use crate::real::Real;
use nalgebra::SVector;

/// A continuous-time system ẋ = f(x, u).
pub trait Dynamics<T: Real, const N: usize> {
    /// The input held over a step.
    type Input;
    /// f(x, u).
    fn derivative(&self, x: &SVector<T, N>, u: &Self::Input) -> SVector<T, N>;
}

/// One classic RK4 step of length `h` with the input `u` held.
///
/// The operation order is fixed (the NumPy reference repeats it):
/// k2 at x + k1·(h/2), k3 at x + k2·(h/2), k4 at x + k3·h, then
/// x + (((k1 + k2·2) + k3·2) + k4)·(h/6), all elementwise.
///
/// The state comes back in the type it came in (a plain vector, or a named
/// wrapper of one such as [`crate::Pose`]).
#[inline]
pub fn rk4_step<T, D, X, const N: usize>(sys: &D, x: &X, u: &D::Input, h: T) -> X
where
    T: Real,
    D: Dynamics<T, N>,
    X: Copy + Into<SVector<T, N>> + From<SVector<T, N>>,
{
    let x: SVector<T, N> = (*x).into();
    let x = &x;
    let half = h * T::HALF;
    let sixth = h / T::of_f64(6.0);
    let k1 = sys.derivative(x, u);
    let k2 = sys.derivative(&(x + k1 * half), u);
    let k3 = sys.derivative(&(x + k2 * half), u);
    let k4 = sys.derivative(&(x + k3 * h), u);
    X::from(x + (k1 + k2 * T::TWO + k3 * T::TWO + k4) * sixth)
}
