//! The robot, law and reference this firmware runs.
//!
//! Their values are generated, not written here: `ddmr firmware build`
//! writes them as Rust source from a robot file and the `--law` and
//! `--trajectory` words `ddmr run` takes, and `build.rs` includes that file
//! (the path in `DDMR_FW_CONFIG`) or, without it, `src/default_config.rs`
//! (the same generator's output for `examples/geared_robot.toml` and the
//! figure-eight, which `tests/parity/test_firmware_build.py` keeps up to date).
//! So the firmware and `ddmr run` read one robot file the same way.
//!
//! The law and the analytic trajectories come as the core's descriptors (a
//! kind and its parameter values, [`ddmr_core::Describe::from_params`]), so
//! every kind the core has is rebuilt by its own validated constructor; a
//! sampled path comes as six static `f32` columns, which the core's
//! [`Sampled`] borrows. Everything is built in `f64` and cast to the
//! controller's `f32`, as the host's `Controller(..., "float32")` does, so
//! both run on the same bits.

use ddmr_core::descriptor::matrix_of_rows;
use ddmr_core::ltv::{Axis, GainTable};
use ddmr_core::reference::Source;
use ddmr_core::sampled::Sampled;
use ddmr_core::supervision::Limits;
use ddmr_core::{Error, Law, Robot, Trajectory};
use nalgebra::Matrix2x3;

pub use ddmr_core::descriptor::{Arg, Spec};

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

/// The loop period (s).
pub fn period() -> f64 {
    1.0 / RATE
}

/// The number of ticks the run lasts.
pub fn steps() -> u64 {
    round(DURATION * RATE)
}

/// The drives' vel_limit (motor rev/s) the supervision judges against, as
/// the host's `RunConfig.bus_vel_limit` gives it when no limits are sent
/// (the firmware sends none): 5 % above the wheel limit through the gearbox,
/// or 10 for a robot without one.
pub fn bus_vel_limit() -> f64 {
    match MAX_WHEEL_SPEED {
        Some(w) => 1.05 * w / core::f64::consts::TAU * GEAR_RATIO,
        None => 10.0,
    }
}

/// The supervision's limits: `ddmr run`'s defaults (heartbeat timeout
/// 0.5 s, stale-ticks 20, follow 0.5 s within a quarter of vel_limit, jump
/// margin 2) at this loop's rate, in ticks.
pub fn limits() -> Result<Limits, Error> {
    Limits::defaults(RATE, bus_vel_limit())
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

/// The tracking law, in the controller's scalar.
pub fn law() -> Result<Law<f32>, Error> {
    let law: Law<f64> = match &LAW {
        LawSpec::Described(spec) => spec.build()?,
        LawSpec::Ltv(t) => {
            let mut k = [Matrix2x3::zeros(); ddmr_core::ltv::TABLE_CAPACITY];
            if t.k.len() > k.len() {
                return Err(Error::invalid("K", "at most 64 matrices", t.k.len() as f64));
            }
            for (slot, m) in k.iter_mut().zip(t.k) {
                *slot = matrix_of_rows(m);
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
        ReferenceSpec::Analytic(spec) => Source::Analytic(spec.build::<Trajectory<f64>>()?.cast()?),
        ReferenceSpec::Sampled([t, x, y, theta, v, w]) => {
            Source::Sampled(Sampled::new(t, x, y, theta, v, w)?)
        }
    })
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
