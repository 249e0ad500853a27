//! The wheel loop's supervision, counted in ticks: what stops a run.
//!
//! The host's loop (`ddmr.can.supervision.Supervisor`) and the firmware
//! (`crates/ddmr-fw`) stop both axes on the same evidence; this module is
//! that evidence's bookkeeping in a form a microcontroller can hold: fixed
//! size, no allocation, one call per received report and one per tick.
//!
//! Between two ticks the caller hands in what arrived, in order:
//! [`Supervisor::heartbeat`] for each status report and
//! [`Supervisor::estimate`] for each encoder estimate (motor rev, rev/s, as
//! the drive sent them). At the tick, [`Supervisor::check`] answers with the
//! first [`Trip`] or `None`; after sending the tick's commands, the caller
//! tells [`Supervisor::commanded`] what each axis was told. The checks, in
//! the host's order (the first that fires wins):
//!
//! 1. heartbeat, axis by axis: silent for [`Limits::heartbeat_ticks`] ticks
//!    ([`Fault::HeartbeatLost`]), or any heartbeat since the last tick with
//!    an error or a state other than closed loop ([`Fault::DriveError`]);
//! 2. stale: [`Limits::stale_ticks`] ticks in a row without a new finite
//!    estimate from an axis ([`Fault::StaleFeedback`]);
//! 3. plausibility: a non-finite estimate, a velocity beyond
//!    `jump_margin × vel_limit`, or a position step larger than that speed
//!    allows over the estimates' spacing plus `stale_ticks` ticks of slack
//!    ([`Fault::ImplausibleFeedback`]), every estimate judged;
//! 4. follow: the newest estimate's velocity farther than
//!    [`Limits::follow_tolerance`] from the previous tick's command (clamped
//!    to `vel_limit`) for [`Limits::follow_ticks`] ticks in a row
//!    ([`Fault::NotFollowing`]).
//!
//! Time is ticks: a report counts for the tick that follows its arrival,
//! and the spacing of two estimates is the ticks between those ticks. The
//! host measures seconds on its clock; for reports that arrive between
//! ticks the two agree, which `tests/parity/test_supervision_parity.py`
//! checks event by event against the host's classes. The refused-send check
//! stays on the host: a firmware's send blocks until the peripheral takes
//! the frame.
//!
//! ```
//! use ddmr_core::supervision::{Fault, Limits, Supervisor};
//!
//! let lim = Limits::new(0.01, 10.0, 3, 2.5, 50, 2.0, 50).unwrap();
//! let mut sup = Supervisor::new(lim);
//! for tick in 0..3 {
//!     sup.heartbeat(0, true, 0);
//!     sup.heartbeat(1, true, 0);
//!     sup.estimate(0, 0.0, 0.0); // only the right axis reports
//!     let trip = sup.check();
//!     if tick < 2 {
//!         assert_eq!(trip, None);
//!     } else {
//!         let t = trip.unwrap();
//!         assert_eq!((t.fault, t.axis), (Fault::StaleFeedback, 1));
//!     }
//! }
//! ```

use crate::error::{positive, Error};
use crate::math;

/// The axes a differential drive supervises: index 0 right, 1 left (the
/// host's order).
pub const AXES: usize = 2;

/// Why supervision stops a run; the values are `ddmr run`'s exit statuses
/// (`ddmr.can.supervision.Fault`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Fault {
    /// A heartbeat reported an axis error or a state other than closed loop.
    DriveError = 3,
    /// An axis's heartbeat stayed away for the heartbeat timeout.
    HeartbeatLost = 4,
    /// No new encoder estimate from an axis for the stale limit.
    StaleFeedback = 5,
    /// A wheel's velocity stayed off its command.
    NotFollowing = 6,
    /// An estimate no wheel can produce (non-finite, too fast, a jump).
    ImplausibleFeedback = 7,
}

/// A fault and the axis (0 right, 1 left) it was found on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Trip {
    /// What was found.
    pub fault: Fault,
    /// On which axis.
    pub axis: usize,
}

/// The checks' limits, in ticks and in the drive's units (rev, rev/s): the
/// host's `SupervisorLimits` with its seconds turned into ticks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// The control period (s): the spacing of two estimates a tick apart.
    pub dt: f64,
    /// The drives' vel_limit (rev/s).
    pub vel_limit: f64,
    /// Ticks in a row without a new estimate that stop the run.
    pub stale_ticks: u32,
    /// |velocity − command| (rev/s) above which a wheel is off its command.
    pub follow_tolerance: f64,
    /// Ticks in a row off the command that stop the run.
    pub follow_ticks: u32,
    /// A velocity or step beyond `jump_margin × vel_limit` is implausible.
    pub jump_margin: f64,
    /// Ticks without a heartbeat that stop the run.
    pub heartbeat_ticks: u32,
}

impl Limits {
    /// Checked limits: every count ≥ 1 and every quantity finite and > 0, so
    /// that no check is off by accident (the host's `RunConfig` refuses the
    /// same values).
    pub fn new(
        dt: f64,
        vel_limit: f64,
        stale_ticks: u32,
        follow_tolerance: f64,
        follow_ticks: u32,
        jump_margin: f64,
        heartbeat_ticks: u32,
    ) -> Result<Self, Error> {
        let count = |name, v: u32| {
            if v >= 1 {
                Ok(v)
            } else {
                Err(Error::invalid(name, "an integer >= 1", v as f64))
            }
        };
        Ok(Limits {
            dt: positive("dt", dt)?,
            vel_limit: positive("vel_limit", vel_limit)?,
            stale_ticks: count("stale_ticks", stale_ticks)?,
            follow_tolerance: positive("follow_tolerance", follow_tolerance)?,
            follow_ticks: count("follow_ticks", follow_ticks)?,
            jump_margin: positive("jump_margin", jump_margin)?,
            heartbeat_ticks: count("heartbeat_ticks", heartbeat_ticks)?,
        })
    }

    /// The host's defaults (`ddmr run`'s `RunConfig`) at `rate` Hz for drives
    /// limited to `vel_limit` rev/s: heartbeat timeout 0.5 s, stale limit 20
    /// ticks, a quarter of vel_limit for 0.5 s off the command (velocity
    /// commands passed through, no ramp), jump margin 2.
    pub fn defaults(rate: f64, vel_limit: f64) -> Result<Self, Error> {
        if !(rate.is_finite() && (1.0..=1000.0).contains(&rate)) {
            return Err(Error::invalid("rate", "in [1, 1000] Hz", rate));
        }
        let ticks = |s: f64| (math::floor(s * rate + 0.5) as u32).max(1);
        Limits::new(
            1.0 / rate,
            vel_limit,
            20,
            0.25 * vel_limit,
            (math::ceil(0.5 * rate) as u32).max(1),
            2.0,
            ticks(0.5),
        )
    }
}

/// One axis's evidence since the run started.
#[derive(Debug, Clone, Copy)]
struct Watch {
    /// Ticks checked since the last heartbeat.
    silent: u32,
    /// A heartbeat arrived since the last check.
    heard: bool,
    /// A heartbeat with an error or out of closed loop arrived (kept: an
    /// error followed by a good heartbeat within a tick still stops).
    alarm: bool,
    /// Finite estimates since the last check.
    fresh: u32,
    /// Ticks in a row without one.
    empty: u32,
    /// A non-finite or implausible estimate since the last check.
    implausible: bool,
    /// The last plausible estimate's position (rev) and the tick it counts for.
    last: Option<(f32, u64)>,
    /// The newest finite estimate's velocity (rev/s).
    vel: Option<f32>,
    /// The previous tick's command, clamped to vel_limit (rev/s).
    commanded: Option<f64>,
    /// Ticks in a row off the command.
    off: u32,
}

impl Watch {
    const NEW: Watch = Watch {
        silent: 0,
        heard: false,
        alarm: false,
        fresh: 0,
        empty: 0,
        implausible: false,
        last: None,
        vel: None,
        commanded: None,
        off: 0,
    };
}

/// The supervision of both axes between ticks (see the module's docs).
///
/// Built when start-up has seen both axes' heartbeats, in the period
/// before the first tick's: the heartbeat and stale counts start there.
#[derive(Debug, Clone)]
pub struct Supervisor {
    lim: Limits,
    axes: [Watch; AXES],
    /// Ticks checked.
    tick: u64,
    /// Axis-ticks without a new estimate, over the run (the host's figure).
    stale: u64,
}

impl Supervisor {
    /// A supervisor with nothing seen yet.
    pub fn new(lim: Limits) -> Self {
        Supervisor {
            lim,
            axes: [Watch::NEW; AXES],
            tick: 0,
            stale: 0,
        }
    }

    /// The limits it checks against.
    pub fn limits(&self) -> &Limits {
        &self.lim
    }

    /// Axis-ticks without a new estimate so far (both axes summed).
    pub fn stale_ticks(&self) -> u64 {
        self.stale
    }

    /// A heartbeat from `axis`: in closed-loop control (`armed`) and its
    /// error bits (`faults`, 0 when healthy).
    pub fn heartbeat(&mut self, axis: usize, armed: bool, faults: u32) {
        if let Some(w) = self.axes.get_mut(axis) {
            w.heard = true;
            w.alarm |= faults != 0 || !armed;
        }
    }

    /// An encoder estimate from `axis`: position (rev) and velocity (rev/s).
    /// Judged at once against the last plausible one; a non-finite one is
    /// no new estimate and is kept out of the follow check.
    pub fn estimate(&mut self, axis: usize, pos: f32, vel: f32) {
        let lim = self.lim;
        let tick = self.tick;
        let Some(w) = self.axes.get_mut(axis) else {
            return;
        };
        if !(pos.is_finite() && vel.is_finite()) {
            w.implausible = true;
            return;
        }
        w.fresh += 1;
        w.vel = Some(vel);
        let max_vel = lim.jump_margin * lim.vel_limit;
        if math::abs(vel as f64) > max_vel {
            w.implausible = true;
            return;
        }
        if let Some((old, at)) = w.last {
            let step = math::abs(pos as f64 - old as f64);
            let spacing = (tick - at) as f64 * lim.dt;
            let slack = lim.stale_ticks as f64 * lim.dt;
            // Both finite (the estimates are, and the limits), so this is
            // the host's `not step <= allowed`.
            if step > max_vel * (spacing + slack) {
                w.implausible = true;
                return;
            }
        }
        w.last = Some((pos, tick));
    }

    /// The tick: what arrived since the last one, judged in the host's
    /// order. After a trip the run is over; the counts are left as found.
    pub fn check(&mut self) -> Option<Trip> {
        let lim = self.lim;
        let trip = |fault, axis| Some(Trip { fault, axis });
        self.tick += 1;
        for (i, w) in self.axes.iter_mut().enumerate() {
            if core::mem::take(&mut w.heard) {
                w.silent = 0;
            } else {
                w.silent += 1;
            }
            if w.silent >= lim.heartbeat_ticks {
                return trip(Fault::HeartbeatLost, i);
            }
            if w.alarm {
                return trip(Fault::DriveError, i);
            }
        }
        for w in self.axes.iter_mut() {
            if core::mem::take(&mut w.fresh) == 0 {
                w.empty += 1;
                self.stale += 1;
            } else {
                w.empty = 0;
            }
        }
        for (i, w) in self.axes.iter().enumerate() {
            if w.empty >= lim.stale_ticks {
                return trip(Fault::StaleFeedback, i);
            }
        }
        for (i, w) in self.axes.iter_mut().enumerate() {
            if core::mem::take(&mut w.implausible) {
                return trip(Fault::ImplausibleFeedback, i);
            }
        }
        for (i, w) in self.axes.iter_mut().enumerate() {
            let (Some(cmd), Some(vel)) = (w.commanded, w.vel) else {
                continue;
            };
            if math::abs(vel as f64 - cmd) > lim.follow_tolerance {
                w.off += 1;
            } else {
                w.off = 0;
            }
            if w.off >= lim.follow_ticks {
                return trip(Fault::NotFollowing, i);
            }
        }
        None
    }

    /// What `axis` was just told (motor rev/s), for the next tick's follow
    /// check; clamped to vel_limit, as the drive clamps it.
    pub fn commanded(&mut self, axis: usize, rev_s: f64) {
        let vl = self.lim.vel_limit;
        if let Some(w) = self.axes.get_mut(axis) {
            w.commanded = Some(rev_s.max(-vl).min(vl));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lim() -> Limits {
        Limits::new(0.01, 10.0, 5, 2.5, 4, 2.0, 10).unwrap()
    }

    /// A healthy tick: both heartbeats and both estimates at `pos`.
    fn healthy(s: &mut Supervisor, pos: f32) -> Option<Trip> {
        for a in 0..AXES {
            s.heartbeat(a, true, 0);
            s.estimate(a, pos, 0.0);
        }
        s.check()
    }

    #[test]
    fn a_healthy_run_never_trips() {
        let mut s = Supervisor::new(lim());
        for k in 0..1000 {
            assert_eq!(healthy(&mut s, k as f32 * 0.01), None);
            s.commanded(0, 0.0);
            s.commanded(1, 0.0);
        }
        assert_eq!(s.stale_ticks(), 0);
    }

    #[test]
    fn heartbeat_silence_trips_at_the_limit() {
        let mut s = Supervisor::new(lim());
        for k in 1..=10 {
            s.estimate(0, 0.0, 0.0);
            s.estimate(1, 0.0, 0.0);
            let t = s.check();
            if k < 10 {
                assert_eq!(t, None, "tick {k}");
            } else {
                assert_eq!(
                    t,
                    Some(Trip {
                        fault: Fault::HeartbeatLost,
                        axis: 0
                    })
                );
            }
        }
    }

    #[test]
    fn an_error_heartbeat_followed_by_a_good_one_still_trips() {
        let mut s = Supervisor::new(lim());
        s.heartbeat(1, true, 0x40);
        s.heartbeat(1, true, 0);
        s.heartbeat(0, false, 0);
        assert_eq!(
            s.check(),
            Some(Trip {
                fault: Fault::DriveError,
                axis: 0
            })
        );
    }

    #[test]
    fn a_stale_axis_trips_after_stale_ticks_and_counts() {
        let mut s = Supervisor::new(lim());
        for k in 1..=5 {
            s.heartbeat(0, true, 0);
            s.heartbeat(1, true, 0);
            s.estimate(0, 0.0, 0.0);
            let t = s.check();
            assert_eq!(t.is_some(), k == 5);
        }
        assert_eq!(s.stale_ticks(), 5);
    }

    #[test]
    fn implausible_estimates_trip() {
        for (pos, vel) in [
            (f32::NAN, 0.0),
            (0.0, 20.1),
            (0.0, f32::INFINITY),
            (1.1, 0.0),
        ] {
            let mut s = Supervisor::new(lim());
            healthy(&mut s, 0.0);
            s.heartbeat(0, true, 0);
            s.heartbeat(1, true, 0);
            s.estimate(0, 0.0, 0.0);
            // 20 rev/s × (1 tick + 5 ticks of slack) = 1.2 rev allowed; 1.1 passes.
            s.estimate(1, pos, vel);
            let want = (pos != 1.1).then_some(Trip {
                fault: Fault::ImplausibleFeedback,
                axis: 1,
            });
            assert_eq!(s.check(), want, "{pos} {vel}");
        }
    }

    #[test]
    fn a_wheel_off_its_command_trips_after_follow_ticks() {
        let mut s = Supervisor::new(lim());
        for k in 1..=4 {
            s.commanded(0, 50.0); // clamped to 10: the wheel at 7 is 3 off
            s.commanded(1, 0.0);
            for a in 0..AXES {
                s.heartbeat(a, true, 0);
            }
            s.estimate(0, 0.0, 7.0);
            s.estimate(1, 0.0, 0.0);
            assert_eq!(s.check().is_some(), k == 4);
        }
    }

    #[test]
    fn limits_refuse_what_would_switch_a_check_off() {
        assert!(Limits::new(0.01, 10.0, 0, 2.5, 4, 2.0, 10).is_err());
        assert!(Limits::new(0.01, f64::NAN, 5, 2.5, 4, 2.0, 10).is_err());
        let d = Limits::defaults(100.0, 8.0).unwrap();
        assert_eq!(
            (d.stale_ticks, d.heartbeat_ticks, d.follow_ticks),
            (20, 50, 50)
        );
        assert_eq!(d.follow_tolerance, 2.0);
        assert!(Limits::defaults(0.0, 8.0).is_err());
    }
}
