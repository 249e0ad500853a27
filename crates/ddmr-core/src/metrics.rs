//! Figures of merit for a closed-loop run, accumulated sample by sample.
//!
//! Evaluation, not control: everything is widened to `f64` whatever the
//! run's scalar type. Streaming, so a batched sweep of thousands of runs
//! never stores their trajectories; only the settling time needs the whole
//! error signal ([`settling_time`]), which the caller keeps.
//!
//! Integrals (IAE = ∫|s|dt, ISE = ∫s²dt, ITAE = ∫t|s|dt) use the trapezoidal
//! rule over the samples t_k = k·dt. "Position error" is
//! s = sqrt(e1² + e2²) ([`position_error`], its one definition); "heading
//! error" is |e3|. [`Accumulator::push`] returns both for the sample, so a
//! caller that keeps the signals (for [`settling_time`]) never recomputes
//! them.

use crate::real::Real;
use crate::tracking::wrap_angle;
use crate::{Pose, TrackingError, WheelSpeeds};

/// Distance to the reference (m) from the tracking error, in `f64`: the one
/// definition every figure and signal of the position error uses.
///
/// Operation order (mirrored by the Python metrics): e1, e2 widened to
/// `f64`, then sqrt(e1·e1 + e2·e2) (not `hypot`, whose extra care changes
/// the last bit and which the reference would have to copy).
#[inline]
pub fn position_error<T: Real>(e: &TrackingError<T>) -> f64 {
    let (e1, e2) = (e[0].widen(), e[1].widen());
    libm::sqrt(e1 * e1 + e2 * e2)
}

/// The per-sample error values of one sample, as the metrics saw them.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Sample {
    /// [`position_error`] (m).
    pub position: f64,
    /// |e3| (rad).
    pub heading: f64,
}

/// Integrals of one non-negative signal.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Integrals {
    /// ∫|s| dt.
    pub iae: f64,
    /// ∫s² dt.
    pub ise: f64,
    /// ∫t·|s| dt.
    pub itae: f64,
    /// Σ s² over samples (for the RMS).
    sum_sq: f64,
    /// Largest sample.
    pub max: f64,
}

impl Integrals {
    fn push(&mut self, prev: Option<(f64, f64)>, t: f64, s: f64, dt: f64) {
        if let Some((tp, sp)) = prev {
            self.iae += 0.5 * dt * (sp + s);
            self.ise += 0.5 * dt * (sp * sp + s * s);
            self.itae += 0.5 * dt * (tp * sp + t * s);
        }
        self.sum_sq += s * s;
        if s > self.max {
            self.max = s;
        }
    }
}

/// The figures of merit of one run.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RunMetrics {
    /// Samples seen.
    pub samples: u64,
    /// Signed mean of (e1, e2, e3): the robot-frame "average of error".
    pub mean_e: [f64; 3],
    /// Signed mean of (x_r − x, y_r − y, wrap(θ_r − θ)): the world-frame one.
    pub mean_world: [f64; 3],
    /// Position-error integrals and max.
    pub position: Integrals,
    /// Heading-error integrals and max.
    pub heading: Integrals,
    /// Time with the wheel limit active (s): `dt` for each saturated sample
    /// but the last, since sample k's command is held over `[t_k, t_{k+1})`
    /// and the last sample's command is never applied within the run;
    /// counted, then multiplied (`n·dt`), never summed.
    pub time_saturated: f64,
    /// Largest |wheel speed| commanded (rad/s).
    pub peak_wheel_speed: f64,
    /// Position error at the last sample (m).
    pub final_position: f64,
    /// |e3| at the last sample (rad).
    pub final_heading: f64,
}

impl RunMetrics {
    /// RMS of the position error over the samples.
    pub fn rms_position(&self) -> f64 {
        libm::sqrt(self.position.sum_sq / self.samples.max(1) as f64)
    }
    /// RMS of the heading error over the samples.
    pub fn rms_heading(&self) -> f64 {
        libm::sqrt(self.heading.sum_sq / self.samples.max(1) as f64)
    }
}

/// Accumulates [`RunMetrics`] one sample at a time.
#[derive(Debug, Clone, Copy)]
pub struct Accumulator {
    dt: f64,
    m: RunMetrics,
    sum_e: [f64; 3],
    sum_world: [f64; 3],
    prev: Option<(f64, f64, f64)>,
    /// Whether the previous sample's command was saturated: its hold
    /// interval is counted once the next sample shows the interval ended.
    prev_saturated: bool,
    /// Hold intervals counted saturated so far.
    saturated_ticks: u64,
}

impl Accumulator {
    /// For samples `dt` seconds apart.
    pub fn new(dt: f64) -> Self {
        Self {
            dt,
            m: RunMetrics::default(),
            sum_e: [0.0; 3],
            sum_world: [0.0; 3],
            prev: None,
            prev_saturated: false,
            saturated_ticks: 0,
        }
    }

    /// Adds the sample at time `t`; returns its per-sample values.
    pub fn push<T: Real>(
        &mut self,
        t: T,
        e: &TrackingError<T>,
        q_ref: &Pose<T>,
        q: &Pose<T>,
        wheels: &WheelSpeeds<T>,
        saturated: bool,
    ) -> Sample {
        let t = t.widen();
        let (e1, e2, e3) = (e[0].widen(), e[1].widen(), e[2].widen());
        let pos = position_error(e);
        let head = libm::fabs(e3);
        let world = [
            q_ref[0].widen() - q[0].widen(),
            q_ref[1].widen() - q[1].widen(),
            wrap_angle(q_ref[2].widen() - q[2].widen()),
        ];
        for i in 0..3 {
            self.sum_e[i] += [e1, e2, e3][i];
            self.sum_world[i] += world[i];
        }
        let dt = self.dt;
        self.m
            .position
            .push(self.prev.map(|(tp, p, _)| (tp, p)), t, pos, dt);
        self.m
            .heading
            .push(self.prev.map(|(tp, _, h)| (tp, h)), t, head, dt);
        self.prev = Some((t, pos, head));
        if self.prev_saturated {
            self.saturated_ticks += 1;
            self.m.time_saturated = self.saturated_ticks as f64 * dt;
        }
        self.prev_saturated = saturated;
        let peak = libm::fmax(libm::fabs(wheels[0].widen()), libm::fabs(wheels[1].widen()));
        self.m.peak_wheel_speed = libm::fmax(self.m.peak_wheel_speed, peak);
        self.m.samples += 1;
        self.m.final_position = pos;
        self.m.final_heading = head;
        Sample {
            position: pos,
            heading: head,
        }
    }

    /// The metrics so far.
    pub fn finish(&self) -> RunMetrics {
        let n = self.m.samples.max(1) as f64;
        let mut m = self.m;
        for i in 0..3 {
            m.mean_e[i] = self.sum_e[i] / n;
            m.mean_world[i] = self.sum_world[i] / n;
        }
        m
    }
}

/// Settling time of a non-negative error signal sampled every `dt`: the time
/// it enters the band `max(frac·peak, floor)` for good, i.e. the sample after
/// its last exit (0 if it never leaves the band, infinity if it is still
/// outside at the last sample).
///
/// The band is relative to the signal's own peak because a tracking error
/// may start at zero (the paper's scenario starts on the reference's
/// position with only a heading offset); `floor` keeps a signal that
/// converges to rounding noise from counting that noise.
pub fn settling_time(signal: &[f64], dt: f64, frac: f64, floor: f64) -> f64 {
    let peak = signal.iter().copied().fold(0.0, libm::fmax);
    let band = libm::fmax(frac * peak, floor);
    match signal.iter().rposition(|&s| s > band) {
        Some(k) if k + 1 < signal.len() => (k + 1) as f64 * dt,
        Some(_) => f64::INFINITY,
        None => 0.0,
    }
}
