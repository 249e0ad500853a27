//! The three ways to choose the gains k1, k2, k3 of eq. (16).
//!
//! Pole placement (eq. 17) matches the characteristic polynomial of the
//! linearised error model's closed loop,
//! det(sI − A + BK) = s³ + (k1 + k3)s² + (k1k3 + k2|v_r| + ω_r²)s + k1k2|v_r| + k3ω_r²,
//! to (s + 2ζω_n)(s² + 2ζω_n s + ω_n²). It depends on the reference speeds,
//! so the gains are recomputed at every step.

use crate::descriptor::{
    kinds, param, Allowed, Args, DefaultValue, Describe, ParamSpec, Params, Shape, Value,
};
use crate::error::{positive, Error};
use crate::math;
use crate::real::Real;

/// Default floor on |v_r| in the pole-placement k2 (m/s); see
/// [`Gains::pole_placement_with_guard`].
pub const DEFAULT_V_MIN: f64 = 1e-3;

/// Gains of eq. (16) at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GainSet<T> {
    /// Gain on e1 (along-track), 1/s.
    pub k1: T,
    /// Gain on e2 (cross-track), 1/(m·s) times sign(v_r) in the law.
    pub k2: T,
    /// Gain on e3 (heading), 1/s.
    pub k3: T,
}

/// How the gains are chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Gains<T> {
    /// Fixed k1, k2, k3, as in the paper's tables.
    Explicit(GainSet<T>),
    /// Eq. (17) with fixed ζ and ω_n: k1 = k3 = 2ζω_n,
    /// k2 = (ω_n² − ω_r²)/max(|v_r|, v_min).
    PolePlacement {
        /// Damping ratio ζ, in (0, 1].
        zeta: T,
        /// Natural frequency ω_n (rad/s), > 0.
        omega_n: T,
        /// Floor on |v_r| in k2's denominator (m/s), > 0.
        v_min: T,
    },
    /// Klančar's schedule ω_n = sqrt(ω_r² + g·v_r²):
    /// k1 = k3 = 2ζω_n, k2 = g·|v_r|.
    Scheduled {
        /// Damping ratio ζ, in (0, 1].
        zeta: T,
        /// Scheduling gain g (1/m²), > 0.
        g: T,
    },
}

fn damping<T: Real>(zeta: T) -> Result<T, Error> {
    Allowed::Fraction.check("zeta", zeta)
}

impl<T: Real> Gains<T> {
    /// Fixed gains; each must be finite and > 0.
    pub fn explicit(k1: T, k2: T, k3: T) -> Result<Self, Error> {
        Ok(Gains::Explicit(GainSet {
            k1: positive("k1", k1)?,
            k2: positive("k2", k2)?,
            k3: positive("k3", k3)?,
        }))
    }

    /// Pole placement with fixed ζ and ω_n and the default |v_r| floor.
    pub fn pole_placement(zeta: T, omega_n: T) -> Result<Self, Error> {
        Self::pole_placement_with_guard(zeta, omega_n, T::of_f64(DEFAULT_V_MIN))
    }

    /// Pole placement with an explicit floor `v_min` on |v_r|.
    ///
    /// k2 = (ω_n² − ω_r²)/|v_r| grows without bound as the reference slows
    /// down (the limitation the paper's introduction names) and is infinite
    /// at v_r = 0. Below `v_min` the denominator is held at `v_min`, so that
    /// k2 stays finite and |k2·v_r|, the cross-track loop's stiffness, never
    /// exceeds |ω_n² − ω_r²|. At v_r = 0 itself the law's sign(v_r) = 0
    /// switches the e2 term off.
    ///
    /// When |ω_r| > ω_n, k2 comes out negative. Eq. (17) is still matched
    /// exactly (the ω_r² terms of the characteristic polynomial carry the
    /// cross-track loop), so this is the design, not an error.
    pub fn pole_placement_with_guard(zeta: T, omega_n: T, v_min: T) -> Result<Self, Error> {
        Ok(Gains::PolePlacement {
            zeta: damping(zeta)?,
            omega_n: positive("omega_n", omega_n)?,
            v_min: positive("v_min", v_min)?,
        })
    }

    /// Klančar's scheduled gains.
    pub fn scheduled(zeta: T, g: T) -> Result<Self, Error> {
        Ok(Gains::Scheduled {
            zeta: damping(zeta)?,
            g: positive("g", g)?,
        })
    }

    /// The gains at reference speeds (v_r, ω_r).
    ///
    /// Operation order (mirrored by the reference): 2ζω_n = (2·ζ)·ω_n;
    /// pole placement k2 = (ω_n·ω_n − ω_r·ω_r)/max(|v_r|, v_min);
    /// scheduled ω_n = sqrt(ω_r·ω_r + g·(v_r·v_r)), k2 = g·|v_r|.
    #[inline(always)]
    pub fn at(&self, v_r: T, w_r: T) -> GainSet<T> {
        match *self {
            Gains::Explicit(k) => k,
            Gains::PolePlacement {
                zeta,
                omega_n,
                v_min,
            } => {
                let k13 = T::TWO * zeta * omega_n;
                let k2 = (omega_n * omega_n - w_r * w_r) / math::max(math::abs(v_r), v_min);
                GainSet {
                    k1: k13,
                    k2,
                    k3: k13,
                }
            }
            Gains::Scheduled { zeta, g } => {
                let omega_n = math::sqrt(w_r * w_r + g * (v_r * v_r));
                let k13 = T::TWO * zeta * omega_n;
                GainSet {
                    k1: k13,
                    k2: g * math::abs(v_r),
                    k3: k13,
                }
            }
        }
    }

    /// Converts to another scalar type, validating again.
    pub fn cast<U: Real>(&self) -> Result<Gains<U>, Error> {
        let c = |x: T| U::of_f64(x.widen());
        match *self {
            Gains::Explicit(k) => Gains::explicit(c(k.k1), c(k.k2), c(k.k3)),
            Gains::PolePlacement {
                zeta,
                omega_n,
                v_min,
            } => Gains::pole_placement_with_guard(c(zeta), c(omega_n), c(v_min)),
            Gains::Scheduled { zeta, g } => Gains::scheduled(c(zeta), c(g)),
        }
    }
}

kinds! {
    /// The three gain forms, by the name of the constructor that builds each.
    pub enum GainsKind {
        /// [`Gains::Explicit`].
        Explicit = "explicit",
        /// [`Gains::PolePlacement`].
        PolePlacement = "pole_placement",
        /// [`Gains::Scheduled`].
        Scheduled = "scheduled",
    }
}

impl<T: Real> Describe<T> for Gains<T> {
    type Kind = GainsKind;

    /// The defaults are the standard instances of the parity matrix and the
    /// command line's: the paper's fixed gains, eq. (17) with ζ = 0.6,
    /// ω_n = 2 rad/s, and Klančar's schedule with ζ = 0.9, g = 85.
    fn spec(kind: GainsKind) -> &'static [ParamSpec] {
        use Allowed::{Fraction, Positive};
        use DefaultValue::Scalar as Or;
        use Shape::Scalar;
        match kind {
            GainsKind::Explicit => {
                const {
                    &[
                        param("k1", Scalar, Positive).or(Or(2.4)),
                        param("k2", Scalar, Positive).or(Or(0.8)),
                        param("k3", Scalar, Positive).or(Or(2.4)),
                    ]
                }
            }
            GainsKind::PolePlacement => {
                const {
                    &[
                        param("zeta", Scalar, Fraction).or(Or(0.6)),
                        param("omega_n", Scalar, Positive).or(Or(2.0)),
                        param("v_min", Scalar, Positive).or(Or(DEFAULT_V_MIN)),
                    ]
                }
            }
            GainsKind::Scheduled => {
                const {
                    &[
                        param("zeta", Scalar, Fraction).or(Or(0.9)),
                        param("g", Scalar, Positive).or(Or(85.0)),
                    ]
                }
            }
        }
    }

    fn kind(&self) -> GainsKind {
        match self {
            Gains::Explicit(_) => GainsKind::Explicit,
            Gains::PolePlacement { .. } => GainsKind::PolePlacement,
            Gains::Scheduled { .. } => GainsKind::Scheduled,
        }
    }

    fn params(&self) -> Params<'_, T> {
        let s = Value::Scalar;
        let spec = Self::spec(self.kind());
        match *self {
            Gains::Explicit(k) => Params::of(spec, [s(k.k1), s(k.k2), s(k.k3)]),
            Gains::PolePlacement {
                zeta,
                omega_n,
                v_min,
            } => Params::of(spec, [s(zeta), s(omega_n), s(v_min)]),
            Gains::Scheduled { zeta, g } => Params::of(spec, [s(zeta), s(g)]),
        }
    }

    fn from_params(kind: GainsKind, values: &[Option<Value<'_, T>>]) -> Result<Self, Error> {
        let a = Args::new(values, Self::spec(kind))?;
        match kind {
            GainsKind::Explicit => Gains::explicit(a.scalar(0)?, a.scalar(1)?, a.scalar(2)?),
            GainsKind::PolePlacement => {
                Gains::pole_placement_with_guard(a.scalar(0)?, a.scalar(1)?, a.scalar(2)?)
            }
            GainsKind::Scheduled => Gains::scheduled(a.scalar(0)?, a.scalar(1)?),
        }
    }
}
