//! Tracking laws: feed-forward of the reference speeds plus feedback of the
//! tracking error.
//!
//! Beside the paper's linear law, the classic alternatives a user would
//! compare it with: Kanayama et al. (1990), the Samson-style nonlinear law in
//! its RAMSETE form, and the linear law with any 2×3 gain matrix (for gains
//! from a generic pole placer).

use crate::descriptor::{
    kinds, param, Allowed, Args, DefaultValue, Describe, ParamSpec, Params, Shape, Value,
};
use crate::error::{finite, Error};
use crate::gains::{GainSet, Gains};
use crate::ltv::GainTable;
use crate::real::Real;
use crate::{math, BodySpeed, TrackingError};
use nalgebra::Matrix2x3;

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

/// Kanayama et al. (1990): v = v_r·cos e3 + Kx·e1,
/// ω = ω_r + v_r·(Ky·e2 + Kθ·sin e3).
///
/// Operation order: ω = ω_r + v_r·((Ky·e2) + (Kθ·sin e3)).
#[inline]
pub fn kanayama<T: Real>(
    e: &TrackingError<T>,
    v_r: T,
    w_r: T,
    kx: T,
    ky: T,
    kth: T,
) -> BodySpeed<T> {
    let v = v_r * math::cos(e[2]) + kx * e[0];
    let w = w_r + v_r * (ky * e[1] + kth * math::sin(e[2]));
    BodySpeed::new(v, w)
}

/// The Samson-style nonlinear law as WPILib's RAMSETE writes it:
/// k = 2ζ·sqrt(ω_r² + b·v_r²), v = v_r·cos e3 + k·e1,
/// ω = ω_r + k·e3 + b·v_r·sinc(e3)·e2.
///
/// Operation order: k = (2·ζ)·sqrt(ω_r·ω_r + b·(v_r·v_r));
/// ω = (ω_r + k·e3) + ((b·v_r)·sinc(e3))·e2.
#[inline]
pub fn ramsete<T: Real>(e: &TrackingError<T>, v_r: T, w_r: T, b: T, zeta: T) -> BodySpeed<T> {
    let k = T::TWO * zeta * math::sqrt(w_r * w_r + b * (v_r * v_r));
    let v = v_r * math::cos(e[2]) + k * e[0];
    let w = w_r + k * e[2] + b * v_r * math::sinc(e[2]) * e[1];
    BodySpeed::new(v, w)
}

/// Feed-forward plus u = K·e for any 2×3 gain matrix:
/// v = v_r·cos e3 + (K·e)₀, ω = ω_r + (K·e)₁.
///
/// The paper's law is the case K = [[k1, 0, 0], [0, sign(v_r)·k2, k3]].
/// Operation order: row i of K·e is ((K_i0·e1 + K_i1·e2) + K_i2·e3), as
/// nalgebra's static-size product computes it.
#[inline]
pub fn matrix_gain<T: Real>(
    e: &TrackingError<T>,
    v_r: T,
    w_r: T,
    k: &Matrix2x3<T>,
) -> BodySpeed<T> {
    let ke = k * e.as_vector();
    BodySpeed::new(v_r * math::cos(e[2]) + ke[0], w_r + ke[1])
}

/// A selectable tracking law.
///
/// An enum rather than a trait object: the firmware and the batched
/// simulator hold it by value, with no allocation and no dynamic dispatch.
/// The LTV variant's inline gain table makes every `Law` a few KB; that is
/// the price of keeping it `Copy` and lifetime-free (see [`crate::ltv`]).
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Law<T> {
    /// The paper's linear law with one of its gain forms.
    Linear(Gains<T>),
    /// Kanayama et al. (1990).
    Kanayama {
        /// Kx (1/s).
        kx: T,
        /// Ky (1/m²).
        ky: T,
        /// Kθ (1/m).
        kth: T,
    },
    /// The RAMSETE (Samson-style) nonlinear law.
    Ramsete {
        /// Aggressiveness b (1/m², rad²/m² in WPILib's units), > 0.
        b: T,
        /// Damping ζ in (0, 1].
        zeta: T,
    },
    /// The linear law with a fixed 2×3 gain matrix.
    MatrixGain(Matrix2x3<T>),
    /// The LTV unicycle law: the linear law with LQR gains K(v_r, ω_r)
    /// interpolated from a precomputed table.
    Ltv(GainTable<T>),
}

impl<T: Real> Law<T> {
    /// Kanayama's law; each gain finite and > 0, as its descriptor states.
    /// Built by [`Describe::from_params`], which checks each number against
    /// its stated range: the kind has no checks of its own.
    pub fn kanayama(kx: T, ky: T, kth: T) -> Result<Self, Error> {
        let s = |x| Some(Value::Scalar(x));
        Self::from_params(LawKind::Kanayama, &[s(kx), s(ky), s(kth)])
    }

    /// RAMSETE with b > 0 and ζ in (0, 1] (checked in that order, the
    /// descriptor's), built as [`Law::kanayama`] is.
    pub fn ramsete(b: T, zeta: T) -> Result<Self, Error> {
        let s = |x| Some(Value::Scalar(x));
        Self::from_params(LawKind::Ramsete, &[s(b), s(zeta)])
    }

    /// A gain matrix; every entry finite.
    pub fn matrix_gain(k: Matrix2x3<T>) -> Result<Self, Error> {
        for x in k.iter() {
            finite("K", *x)?;
        }
        Ok(Law::MatrixGain(k))
    }

    /// The body-speed command (before saturation) for tracking error `e`
    /// against a reference moving at (v_r, ω_r).
    #[inline(always)]
    pub fn command(&self, e: &TrackingError<T>, v_r: T, w_r: T) -> BodySpeed<T> {
        match self {
            Law::Linear(g) => linear_feedback(e, v_r, w_r, &g.at(v_r, w_r)),
            Law::Kanayama { kx, ky, kth } => kanayama(e, v_r, w_r, *kx, *ky, *kth),
            Law::Ramsete { b, zeta } => ramsete(e, v_r, w_r, *b, *zeta),
            Law::MatrixGain(k) => matrix_gain(e, v_r, w_r, k),
            Law::Ltv(table) => matrix_gain(e, v_r, w_r, &table.at(v_r, w_r)),
        }
    }

    /// Converts to another scalar type, validating again (a number may
    /// round out of its range: to 0 or to infinity).
    pub fn cast<U: Real>(&self) -> Result<Law<U>, Error> {
        let c = |x: T| U::of_f64(x.widen());
        let s = |x: &T| Some(Value::Scalar(c(*x)));
        let kind = self.kind();
        match self {
            Law::Linear(g) => Ok(Law::Linear(g.cast()?)),
            Law::Kanayama { kx, ky, kth } => Law::from_params(kind, &[s(kx), s(ky), s(kth)]),
            Law::Ramsete { b, zeta } => Law::from_params(kind, &[s(b), s(zeta)]),
            Law::MatrixGain(k) => Law::matrix_gain(k.map(c)),
            Law::Ltv(table) => Ok(Law::Ltv(table.cast()?)),
        }
    }
}

kinds! {
    /// The kinds of [`Law`], by the name of the constructor that builds each.
    pub enum LawKind {
        /// [`Law::Linear`].
        Linear = "linear",
        /// [`Law::Kanayama`].
        Kanayama = "kanayama",
        /// [`Law::Ramsete`].
        Ramsete = "ramsete",
        /// [`Law::MatrixGain`].
        MatrixGain = "matrix_gain",
        /// [`Law::Ltv`].
        Ltv = "ltv",
    }
}

impl<T: Real> Describe<T> for Law<T> {
    type Kind = LawKind;

    fn spec(kind: LawKind) -> &'static [ParamSpec] {
        use Allowed::{Finite, Fraction, Positive};
        use DefaultValue::Scalar as Or;
        use Shape::Scalar;
        match kind {
            LawKind::Linear => const { &[param("gains", Shape::Gains, Allowed::Gains)] },
            // Kanayama et al.'s values for v_r = 0.3 m/s.
            LawKind::Kanayama => {
                const {
                    &[
                        param("kx", Scalar, Positive).or(Or(10.0)),
                        param("ky", Scalar, Positive).or(Or(64.0)),
                        param("kth", Scalar, Positive).or(Or(16.0)),
                    ]
                }
            }
            // WPILib's defaults.
            LawKind::Ramsete => {
                const {
                    &[
                        param("b", Scalar, Positive).or(Or(2.0)),
                        param("zeta", Scalar, Fraction).or(Or(0.7)),
                    ]
                }
            }
            LawKind::MatrixGain => const { &[param("K", Shape::Matrix, Finite)] },
            LawKind::Ltv => const { &[param("table", Shape::GainTable, Allowed::GainTable)] },
        }
    }

    fn kind(&self) -> LawKind {
        match self {
            Law::Linear(_) => LawKind::Linear,
            Law::Kanayama { .. } => LawKind::Kanayama,
            Law::Ramsete { .. } => LawKind::Ramsete,
            Law::MatrixGain(_) => LawKind::MatrixGain,
            Law::Ltv(_) => LawKind::Ltv,
        }
    }

    fn params(&self) -> Params<'_, T> {
        let s = Value::Scalar;
        let spec = Self::spec(self.kind());
        match self {
            Law::Linear(g) => Params::of(spec, [Value::Gains(g)]),
            Law::Kanayama { kx, ky, kth } => Params::of(spec, [s(*kx), s(*ky), s(*kth)]),
            Law::Ramsete { b, zeta } => Params::of(spec, [s(*b), s(*zeta)]),
            Law::MatrixGain(k) => Params::of(spec, [Value::Matrix(k)]),
            Law::Ltv(t) => Params::of(spec, [Value::GainTable(t)]),
        }
    }

    fn from_params(kind: LawKind, values: &[Option<Value<'_, T>>]) -> Result<Self, Error> {
        let a = Args::new(values, Self::spec(kind))?;
        match kind {
            LawKind::Linear => Ok(Law::Linear(a.gains(0)?)),
            LawKind::Kanayama => Ok(Law::Kanayama {
                kx: a.number(0)?,
                ky: a.number(1)?,
                kth: a.number(2)?,
            }),
            LawKind::Ramsete => Ok(Law::Ramsete {
                b: a.number(0)?,
                zeta: a.number(1)?,
            }),
            LawKind::MatrixGain => Law::matrix_gain(a.matrix(0)?),
            LawKind::Ltv => Ok(Law::Ltv(a.table(0)?)),
        }
    }
}

impl<T> From<Gains<T>> for Law<T> {
    fn from(g: Gains<T>) -> Self {
        Law::Linear(g)
    }
}
