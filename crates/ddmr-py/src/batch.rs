//! Figures of merit: for one recorded run, and for batches of runs that are
//! simulated and scored in Rust without storing their trajectories.

use crate::arrays::{dispatch, read_rows, read_vec, same_len, to_array2};
use crate::classes::{extract_law, Robot, Trajectory};
use crate::guard::{pending_signal, try_vec, SIGNAL_CHECK_STEPS};
use ddmr_core::metrics::{settling_time, Accumulator, RunMetrics};
use ddmr_core::tracking::tracking_error;
use ddmr_core::{Controller, Law, Odometry, Pose, Real, Simulation};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// Settling-band parameters.
#[derive(Clone, Copy)]
struct Band {
    frac: f64,
    floor: f64,
}

/// One scored run: the streaming metrics plus the two settling times.
#[derive(Clone, Copy, Default)]
struct Score {
    m: RunMetrics,
    settle_position: f64,
    settle_heading: f64,
}

impl Score {
    fn nan() -> Self {
        let m = RunMetrics {
            final_position: f64::NAN,
            final_heading: f64::NAN,
            ..Default::default()
        };
        Score {
            m,
            settle_position: f64::NAN,
            settle_heading: f64::NAN,
        }
    }
}

/// Wheel encoders the controller closes its loop through, instead of the
/// true pose: positions quantised to `cpr` counts a turn with Gaussian
/// noise of `noise_counts` counts (seeded, so a run repeats exactly), turned
/// into a pose by the core's odometry with the controller's robot model.
#[derive(Clone, Copy)]
struct Encoders {
    cpr: f64,
    noise_counts: f64,
    seed: u64,
}

/// What a batch run needs, extracted while the GIL is held.
#[derive(Clone)]
struct Spec {
    trajectory: crate::sampled::Kind,
    law: Law<f64>,
    robot: ddmr_core::Robot<f64>,
    plant: ddmr_core::Robot<f64>,
    q0: (f64, f64, f64),
    encoders: Option<Encoders>,
}

/// The true wheel angles and what the encoders make of them.
struct EncoderModel<T> {
    enc: Encoders,
    angle: [f64; 2],
    rng: Pcg64,
    noise: Normal<f64>,
    odometry: Odometry<T>,
}

impl<T: Real> EncoderModel<T> {
    fn new(enc: Encoders, robot: ddmr_core::Robot<T>, q0: Pose<T>) -> Result<Self, String> {
        let noise =
            Normal::new(0.0, enc.noise_counts).map_err(|e| format!("encoder noise: {e}"))?;
        let odometry = Odometry::new(robot, q0).map_err(|e| e.to_string())?;
        let mut m = Self {
            enc,
            angle: [0.0; 2],
            rng: Pcg64::seed_from_u64(enc.seed),
            noise,
            odometry,
        };
        m.read()?;
        Ok(m)
    }

    /// Feeds one reading (right, left; rev) to the odometry.
    fn read(&mut self) -> Result<(), String> {
        let mut counts = [0.0; 2];
        for (c, a) in counts.iter_mut().zip(self.angle) {
            let exact = a / core::f64::consts::TAU * self.enc.cpr;
            *c = (exact + self.noise.sample(&mut self.rng)).round() / self.enc.cpr;
        }
        self.odometry
            .update(T::of_f64(counts[0]), T::of_f64(counts[1]))
            .map(|_| ())
            .map_err(|e| e.to_string())
    }

    /// The wheels turn at their commanded speeds over one period.
    fn advance(&mut self, wheels: &ddmr_core::WheelSpeeds<T>, dt: f64) -> Result<(), String> {
        self.angle[0] += wheels[0].widen() * dt;
        self.angle[1] += wheels[1].widen() * dt;
        self.read()
    }
}

/// Streams samples into the metrics, keeping the two error signals the
/// settling times need; one per thread, reused from run to run.
struct Scorer {
    acc: Accumulator,
    pos: Vec<f64>,
    head: Vec<f64>,
}

impl Scorer {
    /// Room for `capacity` samples, or `MemoryError` (the size is the
    /// user's duration/dt).
    fn try_new(capacity: usize) -> PyResult<Self> {
        Ok(Self {
            acc: Accumulator::new(1.0),
            pos: try_vec(capacity, "settling-time signal")?,
            head: try_vec(capacity, "settling-time signal")?,
        })
    }

    fn start(&mut self, dt: f64) {
        self.acc = Accumulator::new(dt);
        self.pos.clear();
        self.head.clear();
    }

    fn push<T: Real>(
        &mut self,
        t: T,
        e: &ddmr_core::TrackingError<T>,
        q_ref: &Pose<T>,
        q: &Pose<T>,
        wheels: &ddmr_core::WheelSpeeds<T>,
        saturated: bool,
    ) {
        self.acc.push(t, e, q_ref, q, wheels, saturated);
        let (e1, e2) = (e[0].widen(), e[1].widen());
        self.pos.push((e1 * e1 + e2 * e2).sqrt());
        self.head.push(e[2].widen().abs());
    }

    fn finish(&self, dt: f64, band: Band) -> Score {
        Score {
            m: self.acc.finish(),
            settle_position: settling_time(&self.pos, dt, band.frac, band.floor),
            settle_heading: settling_time(&self.head, dt, band.frac, band.floor),
        }
    }
}

/// Simulates and scores one run; gives up early once `stop` is set.
fn score_run<T: crate::sampled::Pick>(
    s: &Spec,
    samples: usize,
    dt: f64,
    band: Band,
    scorer: &mut Scorer,
    stop: &AtomicBool,
) -> Result<Score, String> {
    let err = |e: ddmr_core::Error| e.to_string();
    let traj = s.trajectory.prepare_core::<T>().map_err(err)?;
    let ctl = Controller::with_period(
        s.robot.cast::<T>().map_err(err)?,
        s.law.cast::<T>().map_err(err)?,
        traj.source(),
        dt,
    )
    .map_err(err)?;
    let q0 = Pose::new(T::of_f64(s.q0.0), T::of_f64(s.q0.1), T::of_f64(s.q0.2));
    let mut encoders = match s.encoders {
        Some(enc) => Some(EncoderModel::new(enc, *ctl.robot(), q0)?),
        None => None,
    };
    let mut sim =
        Simulation::with_plant(ctl, s.plant.cast::<T>().map_err(err)?, q0).map_err(err)?;
    scorer.start(dt);
    for k in 0..samples {
        if k % SIGNAL_CHECK_STEPS == 0 && stop.load(Ordering::Relaxed) {
            return Err("interrupted".into());
        }
        let measured = encoders.as_ref().map_or(sim.pose(), |m| m.odometry.pose());
        let r = sim
            .step_measured(&measured)
            .map_err(|e| format!("step {k}: {e}"))?;
        let c = &r.command;
        // Scored against the truth, whatever the controller believed.
        let e = tracking_error(&c.reference.pose, &r.q);
        scorer.push(r.t, &e, &c.reference.pose, &r.q, &c.wheels, c.saturated);
        if let Some(m) = encoders.as_mut() {
            m.advance(&c.wheels, dt)
                .map_err(|e| format!("step {k}: {e}"))?;
        }
    }
    Ok(scorer.finish(dt, band))
}

/// How many threads score `runs` runs, and how many runs each takes.
fn split(runs: usize) -> (usize, usize) {
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(runs.max(1));
    let chunk = runs.div_ceil(threads).max(1);
    (runs.div_ceil(chunk).max(1), chunk)
}

/// Scores every run on `scorers.len()` threads. The calling (main) thread
/// only waits, and looks at pending signals while it does: Python runs
/// signal handlers on its main thread alone, so the workers watch a flag
/// that it sets when a handler raised, and that exception is returned.
fn score_all<T: crate::sampled::Pick>(
    specs: &[Spec],
    samples: usize,
    dt: f64,
    band: Band,
    scorers: Vec<Scorer>,
    chunk: usize,
) -> Result<Vec<Result<Score, String>>, PyErr> {
    let stop = AtomicBool::new(false);
    let main = std::thread::current();
    std::thread::scope(|scope| {
        let handles: Vec<_> = specs
            .chunks(chunk)
            .zip(scorers)
            .map(|(part, mut scorer)| {
                let (stop, main) = (&stop, main.clone());
                scope.spawn(move || {
                    let out = part
                        .iter()
                        .map(|s| score_run::<T>(s, samples, dt, band, &mut scorer, stop))
                        .collect::<Vec<_>>();
                    main.unpark();
                    out
                })
            })
            .collect();
        let mut signal = None;
        while !handles.iter().all(|h| h.is_finished()) {
            // Woken early by a finishing worker; the timeout bounds how long
            // a Ctrl-C waits to be seen.
            std::thread::park_timeout(Duration::from_millis(10));
            if signal.is_none() {
                signal = pending_signal();
                if signal.is_some() {
                    stop.store(true, Ordering::Relaxed);
                }
            }
        }
        let scores = handles
            .into_iter()
            .flat_map(|h| h.join().expect("scoring thread panicked"))
            .collect();
        match signal {
            Some(e) => Err(e),
            None => Ok(scores),
        }
    })
}

/// Scores as a dict of arrays, one row a run; `error` lists a message per
/// run (None where it completed).
fn scores_dict<'py>(
    py: Python<'py>,
    scores: &[Result<Score, String>],
) -> PyResult<Bound<'py, PyDict>> {
    let s: Vec<Score> = scores
        .iter()
        .map(|r| r.as_ref().copied().unwrap_or_else(|_| Score::nan()))
        .collect();
    let d = PyDict::new(py);
    let col = |f: &dyn Fn(&Score) -> f64| PyArray1::from_vec(py, s.iter().map(f).collect());
    d.set_item(
        "mean_e",
        to_array2(py, s.iter().flat_map(|x| x.m.mean_e).collect(), 3)?,
    )?;
    d.set_item(
        "mean_world",
        to_array2(py, s.iter().flat_map(|x| x.m.mean_world).collect(), 3)?,
    )?;
    d.set_item("iae_position", col(&|x| x.m.position.iae))?;
    d.set_item("ise_position", col(&|x| x.m.position.ise))?;
    d.set_item("itae_position", col(&|x| x.m.position.itae))?;
    d.set_item("rms_position", col(&|x| x.m.rms_position()))?;
    d.set_item("max_position", col(&|x| x.m.position.max))?;
    d.set_item("final_position", col(&|x| x.m.final_position))?;
    d.set_item("iae_heading", col(&|x| x.m.heading.iae))?;
    d.set_item("ise_heading", col(&|x| x.m.heading.ise))?;
    d.set_item("itae_heading", col(&|x| x.m.heading.itae))?;
    d.set_item("rms_heading", col(&|x| x.m.rms_heading()))?;
    d.set_item("max_heading", col(&|x| x.m.heading.max))?;
    d.set_item("final_heading", col(&|x| x.m.final_heading))?;
    d.set_item("settling_position", col(&|x| x.settle_position))?;
    d.set_item("settling_heading", col(&|x| x.settle_heading))?;
    d.set_item("time_saturated", col(&|x| x.m.time_saturated))?;
    d.set_item("peak_wheel_speed", col(&|x| x.m.peak_wheel_speed))?;
    let errors: Vec<Option<&str>> = scores
        .iter()
        .map(|r| r.as_ref().err().map(String::as_str))
        .collect();
    d.set_item("error", PyList::new(py, errors)?)?;
    Ok(d)
}

/// Simulates every run in `runs` (tuples of trajectory, law, robot, plant or
/// None, q0, and encoders as (counts per turn, noise in counts, seed) or
/// None) for `samples` samples and returns their metrics, scored against
/// the true pose, without the GIL and on all cores.
#[pyfunction]
#[pyo3(signature = (runs, samples, dt, dtype, settle_frac=0.02, settle_floor=1e-9))]
#[allow(clippy::too_many_arguments)]
fn simulate_batch<'py>(
    py: Python<'py>,
    runs: &Bound<'py, PyList>,
    samples: usize,
    dt: f64,
    dtype: &str,
    settle_frac: f64,
    settle_floor: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let mut specs = Vec::with_capacity(runs.len());
    for (i, item) in runs.iter().enumerate() {
        let t = item.cast::<PyTuple>().map_err(|_| {
            pyo3::exceptions::PyTypeError::new_err(format!(
                "runs[{i}] must be a tuple (trajectory, law, robot, plant, q0, encoders)"
            ))
        })?;
        let trajectory = t.get_item(0)?.cast::<Trajectory>()?.get().0.clone();
        let law = extract_law(&t.get_item(1)?)?;
        let robot = t.get_item(2)?.cast::<Robot>()?.get().0;
        let plant_obj = t.get_item(3)?;
        let plant = if plant_obj.is_none() {
            robot
        } else {
            plant_obj.cast::<Robot>()?.get().0
        };
        let q0: (f64, f64, f64) = t.get_item(4)?.extract()?;
        let enc_obj = t.get_item(5)?;
        let encoders = if enc_obj.is_none() {
            None
        } else {
            let (cpr, noise_counts, seed): (f64, f64, u64) = enc_obj.extract()?;
            if !(cpr.is_finite() && cpr >= 1.0) {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "runs[{i}] encoder counts per turn must be finite and >= 1, got {cpr}"
                )));
            }
            if !(noise_counts.is_finite() && noise_counts >= 0.0) {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "runs[{i}] encoder noise must be finite and >= 0 counts, got {noise_counts}"
                )));
            }
            Some(Encoders {
                cpr,
                noise_counts,
                seed,
            })
        };
        specs.push(Spec {
            trajectory,
            law,
            robot,
            plant,
            q0,
            encoders,
        });
    }
    let band = Band {
        frac: settle_frac,
        floor: settle_floor,
    };
    let (threads, chunk) = split(specs.len());
    let scorers = (0..threads)
        .map(|_| Scorer::try_new(samples))
        .collect::<PyResult<Vec<_>>>()?;
    let scores = match dtype {
        "float64" => py.detach(|| score_all::<f64>(&specs, samples, dt, band, scorers, chunk))?,
        "float32" => py.detach(|| score_all::<f32>(&specs, samples, dt, band, scorers, chunk))?,
        other => {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "dtype must be 'float64' or 'float32', got {other:?}"
            )))
        }
    };
    scores_dict(py, &scores)
}

fn run_metrics_t<'py, T: Real + numpy::Element>(
    py: Python<'py>,
    arrays: [&Bound<'py, PyAny>; 6],
    dt: f64,
    band: Band,
) -> PyResult<Bound<'py, PyDict>> {
    let [t, e, q_ref, q, wheel, saturated] = arrays;
    let t = read_vec::<T>(t, "t")?;
    let e = read_rows::<T, 3>(e, "e")?;
    let q_ref = read_rows::<T, 3>(q_ref, "q_ref")?;
    let q = read_rows::<T, 3>(q, "q")?;
    let wheel = read_rows::<T, 2>(wheel, "wheel")?;
    let sat: Vec<bool> = saturated.extract()?;
    same_len(&[
        ("t", t.len()),
        ("e", e.len()),
        ("q_ref", q_ref.len()),
        ("q", q.len()),
        ("wheel", wheel.len()),
        ("saturated", sat.len()),
    ])?;
    let mut scorer = Scorer::try_new(t.len())?;
    scorer.start(dt);
    for k in 0..t.len() {
        scorer.push(
            t[k],
            &e[k].into(),
            &q_ref[k].into(),
            &q[k].into(),
            &wheel[k].into(),
            sat[k],
        );
    }
    scores_dict(py, &[Ok(scorer.finish(dt, band))])
}

/// Metrics of one recorded run (the arrays of a `SimResult`).
#[pyfunction]
#[pyo3(signature = (t, e, q_ref, q, wheel, saturated, dt, dtype, settle_frac=0.02, settle_floor=1e-9))]
#[allow(clippy::too_many_arguments)]
fn run_metrics<'py>(
    py: Python<'py>,
    t: &Bound<'py, PyAny>,
    e: &Bound<'py, PyAny>,
    q_ref: &Bound<'py, PyAny>,
    q: &Bound<'py, PyAny>,
    wheel: &Bound<'py, PyAny>,
    saturated: &Bound<'py, PyAny>,
    dt: f64,
    dtype: &str,
    settle_frac: f64,
    settle_floor: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let band = Band {
        frac: settle_frac,
        floor: settle_floor,
    };
    dispatch!(
        dtype,
        run_metrics_t(py, [t, e, q_ref, q, wheel, saturated], dt, band)
    )
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simulate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(run_metrics, m)?)?;
    Ok(())
}
