//! Reference trajectories: where the robot should be at time t, and the
//! feed-forward speeds (v_r, ω_r) that keep it there.
//!
//! Every trajectory is analytic (no integration, so no drift over hours) and
//! a plain `Copy` value (no allocation, no dynamic dispatch).

use crate::descriptor::{
    kinds, param, Allowed, Args, DefaultValue, Describe, ParamSpec, Params, Shape, Value,
};
use crate::error::{finite, positive, Error};
use crate::real::Real;
use crate::{math, Pose};

/// The reference at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefPoint<T> {
    /// Reference pose (x_r, y_r, θ_r). θ_r is not wrapped by
    /// [`Trajectory::sample`]; [`Trajectory::sample_clock`] turns it back by
    /// whole turns at each cycle. Either way the tracking error wraps the
    /// difference.
    pub pose: Pose<T>,
    /// Reference linear speed v_r (m/s).
    pub v: T,
    /// Reference angular speed ω_r (rad/s).
    pub w: T,
}

/// A reference trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Trajectory<T> {
    /// Driven by constant (v_r, ω_r) from a start pose: the paper's reference
    /// (an arc, or a line when ω_r = 0).
    Constant {
        /// Pose at t = 0.
        start: Pose<T>,
        /// v_r (m/s).
        v: T,
        /// ω_r (rad/s).
        w: T,
    },
    /// A circle traced at constant speed.
    Circle {
        /// Centre (x, y).
        cx: T,
        /// Centre y.
        cy: T,
        /// Radius (m).
        radius: T,
        /// Linear speed (m/s); negative drives it in reverse.
        speed: T,
        /// Polar angle of the start point about the centre (rad).
        phase: T,
        /// +1 counter-clockwise, −1 clockwise.
        dir: T,
    },
    /// Klančar's figure-eight, x = cx + ax·sin(Ωt), y = cy + ay·sin(2Ωt).
    FigureEight {
        /// Centre x.
        cx: T,
        /// Centre y.
        cy: T,
        /// Half-width (m).
        ax: T,
        /// Half-height (m).
        ay: T,
        /// Period (s); Ω = 2π/period.
        period: T,
    },
    /// Lemniscate of Gerono, x = cx + a·cos(Ωt), y = cy + a·sin(Ωt)·cos(Ωt).
    Lemniscate {
        /// Centre x.
        cx: T,
        /// Centre y.
        cy: T,
        /// Half-width a (m).
        a: T,
        /// Period (s); Ω = 2π/period.
        period: T,
    },
}

/// The pose after driving an exact arc of length `ds` (m) that turns by
/// `dtheta` (rad) from `start`: what constant (v, ω) over a time t gives
/// (ds = v·t, dtheta = ω·t), for the [`Trajectory::Constant`] reference and
/// for odometry between two encoder readings alike.
///
/// Operation order (mirrored by the reference): half = Δθ·½,
/// chord = Δs·sinc(half), mid = θ0 + half, then
/// (x0 + chord·cos(mid), y0 + chord·sin(mid), θ0 + Δθ). The chord along the
/// mean heading is well-conditioned as Δθ → 0, unlike (Δs/Δθ)·sin.
#[inline]
pub fn exact_arc<T: Real>(start: &Pose<T>, ds: T, dtheta: T) -> Pose<T> {
    let half = dtheta * T::HALF;
    let chord = ds * math::sinc(half);
    let mid = start[2] + half;
    let (s, c) = math::sin_cos(mid);
    Pose::new(
        start[0] + chord * c,
        start[1] + chord * s,
        start[2] + dtheta,
    )
}

/// Heading and speeds of a planar curve from its first and second
/// derivatives: θ = atan2(ẏ, ẋ), v = sqrt(ẋ² + ẏ²), ω = (ẋÿ − ẏẍ)/(ẋ² + ẏ²).
#[inline]
fn from_derivatives<T: Real>(x: T, y: T, dx: T, dy: T, ddx: T, ddy: T) -> RefPoint<T> {
    let v2 = dx * dx + dy * dy;
    RefPoint {
        pose: Pose::new(x, y, math::atan2(dy, dx)),
        v: math::sqrt(v2),
        w: (dx * ddy - dy * ddx) / v2,
    }
}

/// `fmod(t, p)` for a period `p` > 0, bit for bit, with the clock's common
/// cases done without libm's general loop.
///
/// Why it is exact: fmod returns the exact remainder t − n·p, n = trunc(t/p)
/// (always representable, so never rounded). For 0 ≤ t < p, n = 0 and the
/// remainder is t itself (−0 included, which fmod also returns as is). For
/// p ≤ t < 2p, n = 1 and the remainder is t − p, which the subtraction gives
/// exactly by Sterbenz's lemma (p/2 ≤ t ≤ 2p); at t = p it is +0, as fmod's.
/// Anything else (t ≥ 2p, negative, non-finite, or p not finite) goes to
/// libm. `tests` checks the two against each other bit for bit.
#[inline]
pub fn reduce_clock(t: f64, p: f64) -> f64 {
    if t >= 0.0 && t < p {
        t
    } else if t >= p && t < p * 2.0 && p.is_finite() {
        t - p
    } else {
        libm::fmod(t, p)
    }
}

impl<T: Real> Trajectory<T> {
    /// Constant (v_r, ω_r) from `start`.
    ///
    /// Every constructor checks its arguments in its descriptor's order
    /// ([`Describe::spec`]), which the NumPy reference follows.
    pub fn constant(v: T, w: T, start: Pose<T>) -> Result<Self, Error> {
        let (v, w) = (finite("v", v)?, finite("w", w)?);
        finite("start.x", start[0])?;
        finite("start.y", start[1])?;
        finite("start.theta", start[2])?;
        Ok(Trajectory::Constant { start, v, w })
    }

    /// A straight line from (x, y) along `heading` at `speed`.
    pub fn line(speed: T, heading: T, x: T, y: T) -> Result<Self, Error> {
        Self::constant(speed, T::ZERO, Pose::new(x, y, heading))
    }

    /// A circle of `radius` about (cx, cy), starting at polar angle `phase`.
    pub fn circle(
        radius: T,
        speed: T,
        cx: T,
        cy: T,
        phase: T,
        clockwise: bool,
    ) -> Result<Self, Error> {
        Ok(Trajectory::Circle {
            radius: positive("radius", radius)?,
            speed: finite("speed", speed)?,
            cx: finite("center.x", cx)?,
            cy: finite("center.y", cy)?,
            phase: finite("phase", phase)?,
            dir: if clockwise { -T::ONE } else { T::ONE },
        })
    }

    /// Klančar's figure-eight with the given centre, half-extents and period.
    pub fn figure_eight(cx: T, cy: T, ax: T, ay: T, period: T) -> Result<Self, Error> {
        Ok(Trajectory::FigureEight {
            cx: finite("center.x", cx)?,
            cy: finite("center.y", cy)?,
            ax: positive("amplitude.x", ax)?,
            ay: positive("amplitude.y", ay)?,
            period: positive("period", period)?,
        })
    }

    /// Klančar et al. (2017)'s benchmark: centre (1.1, 0.9), half-extents
    /// 0.7 m, period 30 s (peak speed 0.33 m/s).
    pub fn klancar_figure_eight() -> Self {
        let c = T::of_f64;
        Trajectory::FigureEight {
            cx: c(1.1),
            cy: c(0.9),
            ax: c(0.7),
            ay: c(0.7),
            period: c(30.0),
        }
    }

    /// A lemniscate of Gerono of half-width `a` and `period`.
    pub fn lemniscate(a: T, period: T, cx: T, cy: T) -> Result<Self, Error> {
        Ok(Trajectory::Lemniscate {
            a: positive("a", a)?,
            period: positive("period", period)?,
            cx: finite("center.x", cx)?,
            cy: finite("center.y", cy)?,
        })
    }

    /// The reference at time `t` (s).
    ///
    /// The operation order of each arm is mirrored by the NumPy reference;
    /// change both together.
    pub fn sample(&self, t: T) -> RefPoint<T> {
        match *self {
            Trajectory::Constant { start, v, w } => RefPoint {
                pose: exact_arc(&start, v * t, w * t),
                v,
                w,
            },
            Trajectory::Circle {
                cx,
                cy,
                radius,
                speed,
                phase,
                dir,
            } => {
                let rate = dir * speed / radius;
                let phi = phase + rate * t;
                let (s, c) = math::sin_cos(phi);
                RefPoint {
                    pose: Pose::new(
                        cx + radius * c,
                        cy + radius * s,
                        phi + dir * (T::PI * T::HALF),
                    ),
                    v: speed,
                    w: rate,
                }
            }
            Trajectory::FigureEight {
                cx,
                cy,
                ax,
                ay,
                period,
            } => {
                let omega = T::TAU / period;
                let ph = omega * t;
                let ph2 = ph * T::TWO;
                let w2 = omega * T::TWO;
                let (s1, c1) = math::sin_cos(ph);
                let (s2, c2) = math::sin_cos(ph2);
                from_derivatives(
                    cx + ax * s1,
                    cy + ay * s2,
                    ax * omega * c1,
                    ay * w2 * c2,
                    -(ax * omega * omega * s1),
                    -(ay * w2 * w2 * s2),
                )
            }
            Trajectory::Lemniscate { cx, cy, a, period } => {
                let omega = T::TAU / period;
                let ph = omega * t;
                let (s, c) = math::sin_cos(ph);
                let aw = a * omega;
                let aww = aw * omega;
                from_derivatives(
                    cx + a * c,
                    cy + a * s * c,
                    -(aw * s),
                    aw * (c * c - s * s),
                    -(aww * c),
                    -(aww * T::of_f64(4.0) * (s * c)),
                )
            }
        }
    }

    /// The time (s) after which the reference repeats, computed in `f64`
    /// from the stored parameters; `None` for a line, which never does.
    ///
    /// A constant-(v, ω) arc closes after 2π/|ω| (its heading having turned
    /// by ±2π), a circle after (2π·radius)/|speed|, the figure-eight and the
    /// lemniscate after their period.
    pub fn cycle(&self) -> Option<f64> {
        let tau = core::f64::consts::TAU;
        let p = match *self {
            Trajectory::Constant { w, .. } => tau / libm::fabs(w.widen()),
            Trajectory::Circle { radius, speed, .. } => {
                tau * radius.widen() / libm::fabs(speed.widen())
            }
            Trajectory::FigureEight { period, .. } | Trajectory::Lemniscate { period, .. } => {
                period.widen()
            }
        };
        // |ω| or |speed| = 0 gives +inf: no cycle.
        p.is_finite().then_some(p)
    }

    /// The reference at time `t` (s) given in `f64`, the controller's
    /// clock k·Ts: `t` is first reduced modulo [`Trajectory::cycle`] in `f64`
    /// (`fmod`, which is exact), and only the reduced time is rounded to
    /// `T` and sampled by [`Trajectory::sample`].
    ///
    /// Why: a `f32` t has a spacing of 0.25 s after 30 days, and the phase
    /// Ω·t of a periodic trajectory computed from it would be off by
    /// radians; reduced, t stays below one cycle and keeps `f32`'s
    /// resolution there. A line is not reduced (it has no cycle): its
    /// position grows with t, and `T`'s resolution of that position is the
    /// limit, whatever the clock. Headings come out wrapped by whole turns
    /// once t passes a cycle (the tracking error wraps its e3 anyway).
    pub fn sample_clock(&self, t: f64) -> RefPoint<T> {
        let t = match self.cycle() {
            Some(p) => reduce_clock(t, p),
            None => t,
        };
        self.sample(T::of_f64(t))
    }

    /// [`Trajectory::sample`] at N times, lane for lane the same bits: the
    /// sines and cosines of the N phases are taken together
    /// ([`math::sin_cos_lanes`]), every other operation is `sample`'s, in
    /// its order (a constant-(v, ω) arc is sampled lane by lane).
    #[inline(always)]
    pub fn sample_lanes<const N: usize>(&self, t: [T; N]) -> [RefPoint<T>; N] {
        match *self {
            Trajectory::Constant { .. } => core::array::from_fn(|i| self.sample(t[i])),
            Trajectory::Circle {
                cx,
                cy,
                radius,
                speed,
                phase,
                dir,
            } => {
                let rate = dir * speed / radius;
                let phi: [T; N] = core::array::from_fn(|i| phase + rate * t[i]);
                let (s, c) = math::sin_cos_lanes(phi);
                core::array::from_fn(|i| RefPoint {
                    pose: Pose::new(
                        cx + radius * c[i],
                        cy + radius * s[i],
                        phi[i] + dir * (T::PI * T::HALF),
                    ),
                    v: speed,
                    w: rate,
                })
            }
            Trajectory::FigureEight {
                cx,
                cy,
                ax,
                ay,
                period,
            } => {
                let omega = T::TAU / period;
                let ph: [T; N] = core::array::from_fn(|i| omega * t[i]);
                let ph2: [T; N] = core::array::from_fn(|i| ph[i] * T::TWO);
                let w2 = omega * T::TWO;
                let (s1, c1) = math::sin_cos_lanes(ph);
                let (s2, c2) = math::sin_cos_lanes(ph2);
                core::array::from_fn(|i| {
                    from_derivatives(
                        cx + ax * s1[i],
                        cy + ay * s2[i],
                        ax * omega * c1[i],
                        ay * w2 * c2[i],
                        -(ax * omega * omega * s1[i]),
                        -(ay * w2 * w2 * s2[i]),
                    )
                })
            }
            Trajectory::Lemniscate { cx, cy, a, period } => {
                let omega = T::TAU / period;
                let ph: [T; N] = core::array::from_fn(|i| omega * t[i]);
                let (s, c) = math::sin_cos_lanes(ph);
                let aw = a * omega;
                let aww = aw * omega;
                core::array::from_fn(|i| {
                    let (s, c) = (s[i], c[i]);
                    from_derivatives(
                        cx + a * c,
                        cy + a * s * c,
                        -(aw * s),
                        aw * (c * c - s * s),
                        -(aww * c),
                        -(aww * T::of_f64(4.0) * (s * c)),
                    )
                })
            }
        }
    }

    /// [`Trajectory::sample_clock`] at N clock times, lane for lane the same
    /// bits ([`Trajectory::sample_lanes`] of the reduced times).
    #[inline(always)]
    pub fn sample_clock_lanes<const N: usize>(&self, t: [f64; N]) -> [RefPoint<T>; N] {
        let cycle = self.cycle();
        self.sample_lanes(core::array::from_fn(|i| {
            T::of_f64(match cycle {
                Some(p) => reduce_clock(t[i], p),
                None => t[i],
            })
        }))
    }

    /// Converts to another scalar type, validating again.
    pub fn cast<U: Real>(&self) -> Result<Trajectory<U>, Error> {
        let c = |x: T| U::of_f64(x.widen());
        match *self {
            Trajectory::Constant { start, v, w } => {
                Trajectory::constant(c(v), c(w), Pose::new(c(start[0]), c(start[1]), c(start[2])))
            }
            Trajectory::Circle {
                cx,
                cy,
                radius,
                speed,
                phase,
                dir,
            } => Trajectory::circle(c(radius), c(speed), c(cx), c(cy), c(phase), dir < T::ZERO),
            Trajectory::FigureEight {
                cx,
                cy,
                ax,
                ay,
                period,
            } => Trajectory::figure_eight(c(cx), c(cy), c(ax), c(ay), c(period)),
            Trajectory::Lemniscate { cx, cy, a, period } => {
                Trajectory::lemniscate(c(a), c(period), c(cx), c(cy))
            }
        }
    }
}

kinds! {
    /// The kinds of [`Trajectory`], by the name of the constructor that builds
    /// each (a line is a [`TrajectoryKind::Constant`] with ω = 0).
    pub enum TrajectoryKind {
        /// [`Trajectory::Constant`].
        Constant = "constant",
        /// [`Trajectory::Circle`].
        Circle = "circle",
        /// [`Trajectory::FigureEight`].
        FigureEight = "figure_eight",
        /// [`Trajectory::Lemniscate`].
        Lemniscate = "lemniscate",
    }
}

impl<T: Real> Describe<T> for Trajectory<T> {
    type Kind = TrajectoryKind;

    /// In the order of the Python constructors' arguments, which is also
    /// the Rust constructors' order with pairs and triples spread out. The
    /// figure-eight's defaults are Klančar et al.'s benchmark
    /// ([`Trajectory::klancar_figure_eight`]).
    fn spec(kind: TrajectoryKind) -> &'static [ParamSpec] {
        use Allowed::{Finite, Positive};
        use DefaultValue::{Pair as Or2, Scalar as Or};
        use Shape::{Pair, Scalar};
        match kind {
            TrajectoryKind::Constant => {
                const {
                    &[
                        param("v", Scalar, Finite),
                        param("w", Scalar, Finite),
                        param("start", Shape::Triple, Finite).or(DefaultValue::Triple([0.0; 3])),
                    ]
                }
            }
            TrajectoryKind::Circle => {
                const {
                    &[
                        param("radius", Scalar, Positive),
                        param("speed", Scalar, Finite),
                        param("center", Pair, Finite).or(Or2([0.0, 0.0])),
                        param("phase", Scalar, Finite).or(Or(0.0)),
                        param("clockwise", Shape::Flag, Allowed::Flag)
                            .or(DefaultValue::Flag(false)),
                    ]
                }
            }
            TrajectoryKind::FigureEight => {
                const {
                    &[
                        param("center", Pair, Finite).or(Or2([1.1, 0.9])),
                        param("amplitude", Pair, Positive).or(Or2([0.7, 0.7])),
                        param("period", Scalar, Positive).or(Or(30.0)),
                    ]
                }
            }
            TrajectoryKind::Lemniscate => {
                const {
                    &[
                        param("a", Scalar, Positive).or(Or(1.0)),
                        param("period", Scalar, Positive).or(Or(40.0)),
                        param("center", Pair, Finite).or(Or2([0.0, 0.0])),
                    ]
                }
            }
        }
    }

    fn kind(&self) -> TrajectoryKind {
        match self {
            Trajectory::Constant { .. } => TrajectoryKind::Constant,
            Trajectory::Circle { .. } => TrajectoryKind::Circle,
            Trajectory::FigureEight { .. } => TrajectoryKind::FigureEight,
            Trajectory::Lemniscate { .. } => TrajectoryKind::Lemniscate,
        }
    }

    fn params(&self) -> Params<'_, T> {
        let s = Value::Scalar;
        let spec = Self::spec(self.kind());
        match *self {
            Trajectory::Constant { start, v, w } => Params::of(
                spec,
                [s(v), s(w), Value::Triple([start[0], start[1], start[2]])],
            ),
            Trajectory::Circle {
                cx,
                cy,
                radius,
                speed,
                phase,
                dir,
            } => Params::of(
                spec,
                [
                    s(radius),
                    s(speed),
                    Value::Pair([cx, cy]),
                    s(phase),
                    Value::Flag(dir < T::ZERO),
                ],
            ),
            Trajectory::FigureEight {
                cx,
                cy,
                ax,
                ay,
                period,
            } => Params::of(
                spec,
                [Value::Pair([cx, cy]), Value::Pair([ax, ay]), s(period)],
            ),
            Trajectory::Lemniscate { cx, cy, a, period } => {
                Params::of(spec, [s(a), s(period), Value::Pair([cx, cy])])
            }
        }
    }

    fn from_params(kind: TrajectoryKind, values: &[Option<Value<'_, T>>]) -> Result<Self, Error> {
        let a = Args::new(values, Self::spec(kind))?;
        match kind {
            TrajectoryKind::Constant => {
                let [x, y, th] = a.triple(2)?;
                Trajectory::constant(a.scalar(0)?, a.scalar(1)?, Pose::new(x, y, th))
            }
            TrajectoryKind::Circle => {
                let [cx, cy] = a.pair(2)?;
                let (radius, speed) = (a.scalar(0)?, a.scalar(1)?);
                Trajectory::circle(radius, speed, cx, cy, a.scalar(3)?, a.flag(4)?)
            }
            TrajectoryKind::FigureEight => {
                let ([cx, cy], [ax, ay]) = (a.pair(0)?, a.pair(1)?);
                Trajectory::figure_eight(cx, cy, ax, ay, a.scalar(2)?)
            }
            TrajectoryKind::Lemniscate => {
                let [cx, cy] = a.pair(2)?;
                Trajectory::lemniscate(a.scalar(0)?, a.scalar(1)?, cx, cy)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    extern crate std;

    use super::reduce_clock;

    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    /// The fast paths return libm's `fmod` bits: on the clock k·Ts of every
    /// trajectory period a loop meets, around the branch edges (0, p, 2p and
    /// their neighbours), on random t of every magnitude below 3p and random
    /// periods, and on the inputs libm alone handles.
    #[test]
    fn reduce_clock_is_fmod_bit_for_bit() {
        let mut seed = 0x2545_F491_4F6C_DD1Du64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        let unit = |r: u64| (r >> 11) as f64 / (1u64 << 53) as f64;
        let mut periods = std::vec![
            30.0,
            60.0,
            core::f64::consts::TAU / 0.3,
            core::f64::consts::TAU * 1.5 / 0.22,
            1e-300,
            f64::MIN_POSITIVE,
            5e-324,
            1e300,
            f64::MAX,
            f64::INFINITY,
        ];
        for _ in 0..200 {
            periods.push(1e-3 + unit(next()) * 1e4);
            periods.push(f64::from_bits(next() >> 1)); // any positive, NaN and inf among them
        }
        for &p in &periods {
            let mut ts = std::vec![0.0, -0.0, 5e-324, -5e-324, f64::NAN, f64::INFINITY];
            ts.extend([f64::NEG_INFINITY, f64::MAX, -f64::MAX, -p, p * 3.0]);
            for edge in [p, p * 2.0] {
                let b = edge.to_bits();
                for d in 0..4u64 {
                    ts.push(f64::from_bits(b.wrapping_add(d)));
                    ts.push(f64::from_bits(b.wrapping_sub(d)));
                }
            }
            for k in 0..20_000u64 {
                ts.push(k as f64 * 0.01);
                ts.push(unit(next()) * p * 3.0);
            }
            for &t in &ts {
                assert!(
                    same(reduce_clock(t, p), libm::fmod(t, p)),
                    "fmod({t:e}, {p:e})"
                );
            }
        }
    }
}
