//! The only way the core calls transcendental functions.
//!
//! Free functions so that formulas read like the paper (`math::cos(theta)`)
//! and so that no call can silently resolve to `RealField`'s methods. A
//! contributor adding a formula must use these, never `f64::sin` or
//! `mul_add`: see `docs/parity.md`.

use crate::real::Real;

/// Sine, from the pinned `libm`.
#[inline]
pub fn sin<T: Real>(x: T) -> T {
    x.libm_sin()
}

/// Cosine, from the pinned `libm`.
#[inline]
pub fn cos<T: Real>(x: T) -> T {
    x.libm_cos()
}

/// (sin x, cos x) from one argument reduction, from the pinned `libm`:
/// bit for bit `(sin(x), cos(x))` at half the cost of the reduction.
#[inline]
pub fn sin_cos<T: Real>(x: T) -> (T, T) {
    x.libm_sincos()
}

/// [`sin_cos`] of N arguments at once, lane for lane the same bits (for
/// `f64` the lane-wise port of libm, [`crate::lanes`]).
#[inline(always)]
pub fn sin_cos_lanes<T: Real, const N: usize>(x: [T; N]) -> ([T; N], [T; N]) {
    T::libm_sincos_lanes(x)
}

/// Four-quadrant arctangent of `y/x`, from the pinned `libm`.
#[inline]
pub fn atan2<T: Real>(y: T, x: T) -> T {
    y.libm_atan2(x)
}

/// Square root (correctly rounded).
#[inline]
pub fn sqrt<T: Real>(x: T) -> T {
    x.libm_sqrt()
}

/// Natural logarithm of an `f64`, from the pinned `libm`: only the encoder
/// noise's Box–Muller transform takes one, and it draws in `f64` whatever
/// the run's scalar.
#[inline]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}

/// Largest integer not above `x` (exact).
#[inline]
pub fn floor<T: Real>(x: T) -> T {
    x.libm_floor()
}

/// Smallest integer not below `x` (exact).
#[inline]
pub fn ceil<T: Real>(x: T) -> T {
    x.libm_ceil()
}

/// Absolute value by clearing the sign bit (`abs(-0.0) == +0.0`).
#[inline]
pub fn abs<T: Real>(x: T) -> T {
    x.libm_fabs()
}

/// Sign with `sign(0) = 0` (and `sign(±0) = 0`), as the mathematical signum.
///
/// Rust's `f64::signum` returns 1 for +0, which would switch the e2 feedback
/// of eq. (16) on when the reference stands still, where e2 is not
/// controllable; 0 switches it off.
#[inline]
pub fn sign<T: Real>(x: T) -> T {
    if x > T::ZERO {
        T::ONE
    } else if x < T::ZERO {
        -T::ONE
    } else {
        T::ZERO
    }
}

/// `max(a, b)` for non-NaN arguments, returning `a` on ties (NumPy's
/// `np.maximum` agrees for every non-NaN pair, ±0 aside, which only arises
/// where both are zero).
#[inline]
pub fn max<T: Real>(a: T, b: T) -> T {
    if b > a {
        b
    } else {
        a
    }
}

/// sin(a)/a with sinc(0) = 1: the chord factor of an arc and the RAMSETE
/// law's e2 weight. No series near 0: sin(a)/a is already correctly behaved
/// there (sin(a) = a to within an ulp for |a| < 1e-8).
#[inline]
pub fn sinc<T: Real>(a: T) -> T {
    if a == T::ZERO {
        T::ONE
    } else {
        sin(a) / a
    }
}
