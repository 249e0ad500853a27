//! The robot, law and reference this firmware runs.
//!
//! Their values are generated, not written here: `ddmr firmware build`
//! writes them as Rust source from a robot file and the `--law` and
//! `--trajectory` words `ddmr run` takes, and `build.rs` includes that file
//! (the path in `DDMR_FW_CONFIG`) or, without it, `src/default_config.rs`
//! (the same generator's output for `examples/geared_robot.toml` and the
//! figure-eight, which `tests/test_firmware_config.py` keeps up to date).
//! So the firmware and `ddmr run` read one robot file the same way.
//!
//! The law and the analytic trajectories come as the core's descriptors (a
//! kind and its parameter values, [`ddmr_core::Describe::from_params`]), so
//! every kind the core has is rebuilt by its own validated constructor; a
//! sampled path comes as six static `f32` columns, which the core's
//! [`Sampled`] borrows. Everything is built in `f64` and cast to the
//! controller's `f32`, as the host's `Controller(..., "float32")` does, so
//! both run on the same bits.

use ddmr_core::descriptor::{Value, MAX_PARAMS};
use ddmr_core::ltv::{Axis, GainTable};
use ddmr_core::reference::Source;
use ddmr_core::sampled::Sampled;
use ddmr_core::{Describe, Error, Gains, KindName, Law, Robot, Trajectory};
use nalgebra::Matrix2x3;

/// One parameter value of a [`Spec`], in the shape of a descriptor's `Value`.
pub enum Arg {
    /// A number.
    S(f64),
    /// A pair.
    P([f64; 2]),
    /// A triple.
    T([f64; 3]),
    /// A flag.
    F(bool),
    /// A 2×3 matrix, by rows.
    M([[f64; 3]; 2]),
    /// A nested descriptor (the linear law's gain form).
    G(&'static Spec),
}

/// A law's, gain form's or trajectory's kind and parameter values.
pub struct Spec {
    /// The kind's name, as the core's `KindName` spells it.
    pub kind: &'static str,
    /// Its parameter values, in the descriptor's order.
    pub args: &'static [Arg],
}

/// The LTV law's gain table as numbers: each axis's (start, step, nodes),
/// the gains row-major in v_r, and the period they were designed for.
pub struct Table {
    /// The v_r axis (m/s).
    pub v: (f64, f64, usize),
    /// The ω_r axis (rad/s).
    pub w: (f64, f64, usize),
    /// One 2×3 gain matrix per node, by rows.
    pub k: &'static [[[f64; 3]; 2]],
    /// The design period (s), if the table says.
    pub dt: Option<f64>,
}

/// The tracking law: a descriptor, or the LTV law's table.
pub enum LawSpec {
    /// Any law but the LTV one, by its descriptor.
    Described(Spec),
    /// The LTV law.
    Ltv(Table),
}

/// The reference: an analytic trajectory or a sampled path.
pub enum ReferenceSpec {
    /// A trajectory by its descriptor.
    Analytic(Spec),
    /// A path's columns t (s), x, y (m), θ (rad), v (m/s), ω (rad/s).
    Sampled([&'static [f32]; 6]),
}

mod generated {
    #[allow(unused_imports)] // each configuration uses some of them
    use super::{Arg, LawSpec, ReferenceSpec, Spec, Table};
    include!(concat!(env!("OUT_DIR"), "/config.rs"));
}

pub use generated::*;

/// Ticks in a row without a new encoder estimate from an axis that stop the
/// run (`ddmr run --stale-ticks`' default).
pub const STALE_TICKS: u32 = 20;
/// Seconds without a heartbeat from an axis that stop the run
/// (`ddmr run --heartbeat-timeout`' default).
pub const HEARTBEAT_TIMEOUT: f64 = 0.5;

/// The loop period (s).
pub fn period() -> f64 {
    1.0 / RATE
}

/// The number of ticks the run lasts.
pub fn steps() -> u64 {
    round(DURATION * RATE)
}

/// Heartbeat timeout in ticks.
pub fn heartbeat_ticks() -> u32 {
    round(HEARTBEAT_TIMEOUT * RATE) as u32
}

fn round(x: f64) -> u64 {
    ddmr_core::math::floor(x + 0.5) as u64
}

/// The robot in f64, for the odometry (as the host's, which runs in f64).
pub fn robot_f64() -> Result<Robot<f64>, Error> {
    Robot::new(WHEEL_RADIUS, HALF_TRACK, MAX_WHEEL_SPEED)
}

/// The robot, in the controller's scalar.
pub fn robot() -> Result<Robot<f32>, Error> {
    robot_f64()?.cast()
}

/// The value `spec` describes, rebuilt (and validated) by its constructor.
fn build<D: Describe<f64>>(spec: &Spec) -> Result<D, Error> {
    let bad = || Error::invalid("kind", "a kind of the core's descriptors", f64::NAN);
    let kind = D::Kind::from_name(spec.kind).ok_or_else(bad)?;
    if spec.args.len() > MAX_PARAMS {
        return Err(bad());
    }
    // Matrices and gain forms are passed by reference: built here first.
    let mut mats = [Matrix2x3::zeros(); MAX_PARAMS];
    let mut gains: [Option<Gains<f64>>; MAX_PARAMS] = [None; MAX_PARAMS];
    for (i, a) in spec.args.iter().enumerate() {
        match a {
            Arg::M(k) => mats[i] = matrix(k),
            Arg::G(g) => gains[i] = Some(build::<Gains<f64>>(g)?),
            _ => {}
        }
    }
    let mut values: [Option<Value<'_, f64>>; MAX_PARAMS] = [None; MAX_PARAMS];
    for (i, a) in spec.args.iter().enumerate() {
        values[i] = Some(match a {
            Arg::S(x) => Value::Scalar(*x),
            Arg::P(p) => Value::Pair(*p),
            Arg::T(t) => Value::Triple(*t),
            Arg::F(f) => Value::Flag(*f),
            Arg::M(_) => Value::Matrix(&mats[i]),
            Arg::G(_) => Value::Gains(gains[i].as_ref().ok_or_else(bad)?),
        });
    }
    D::from_params(kind, &values)
}

fn matrix(k: &[[f64; 3]; 2]) -> Matrix2x3<f64> {
    Matrix2x3::new(k[0][0], k[0][1], k[0][2], k[1][0], k[1][1], k[1][2])
}

/// The tracking law, in the controller's scalar.
pub fn law() -> Result<Law<f32>, Error> {
    let law: Law<f64> = match &LAW {
        LawSpec::Described(spec) => build(spec)?,
        LawSpec::Ltv(t) => {
            let mut k = [Matrix2x3::zeros(); ddmr_core::ltv::TABLE_CAPACITY];
            if t.k.len() > k.len() {
                return Err(Error::invalid("K", "at most 64 matrices", t.k.len() as f64));
            }
            for (slot, m) in k.iter_mut().zip(t.k) {
                *slot = matrix(m);
            }
            let axis = |(start, step, n): (f64, f64, usize)| Axis { start, step, n };
            let table = GainTable::new(axis(t.v), axis(t.w), &k[..t.k.len()])?;
            Law::Ltv(match t.dt {
                Some(dt) => table.with_dt(dt)?,
                None => table,
            })
        }
    };
    law.cast()
}

/// The reference, in the controller's scalar.
pub fn trajectory() -> Result<Source<'static, f32>, Error> {
    Ok(match &REFERENCE {
        ReferenceSpec::Analytic(spec) => Source::Analytic(build::<Trajectory<f64>>(spec)?.cast()?),
        ReferenceSpec::Sampled([t, x, y, theta, v, w]) => {
            Source::Sampled(Sampled::new(t, x, y, theta, v, w)?)
        }
    })
}

/// `kind:a,b,…` with each argument as Rust prints it (shortest round trip),
/// pairs and triples joined by `/`, a nested gain form as `(kind:…)`: what
/// the firmware says it runs, compared by the tests with the host's
/// descriptors.
impl core::fmt::Display for Spec {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{}:", self.kind)?;
        for (i, a) in self.args.iter().enumerate() {
            if i > 0 {
                f.write_str(",")?;
            }
            match a {
                Arg::S(x) => write!(f, "{x:?}")?,
                Arg::P([a, b]) => write!(f, "{a:?}/{b:?}")?,
                Arg::T([a, b, c]) => write!(f, "{a:?}/{b:?}/{c:?}")?,
                Arg::F(b) => write!(f, "{b}")?,
                Arg::M(k) => write!(f, "{k:?}")?,
                Arg::G(g) => write!(f, "({g})")?,
            }
        }
        Ok(())
    }
}

impl core::fmt::Display for LawSpec {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            LawSpec::Described(s) => write!(f, "{s}"),
            LawSpec::Ltv(t) => write!(f, "ltv:{}x{}", t.v.2, t.w.2),
        }
    }
}

impl core::fmt::Display for ReferenceSpec {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ReferenceSpec::Analytic(s) => write!(f, "{s}"),
            ReferenceSpec::Sampled(c) => write!(f, "sampled:{}", c[0].len()),
        }
    }
}
