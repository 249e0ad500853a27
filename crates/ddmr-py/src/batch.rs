//! Figures of merit: for one recorded run, and for batches of runs that are
//! simulated and scored without storing their trajectories.
//!
//! Only conversion and scheduling here: each run is the core's
//! [`ScoredRun`] (closed loop, encoder feedback, metrics accumulator), and a
//! group of runs that track the same trajectory reads one
//! [`SharedReference`] sample a step. This module spreads the groups over
//! the cores and hands back arrays.

use crate::arrays::{dispatch, read_rows, read_vec, same_len, to_array2};
use crate::avx2::LANES;
use crate::dtype::Dtype;
use crate::guard::{count, pending_signal, try_vec, SIGNAL_CHECK_STEPS};
use crate::runspec::{RunSpec, Spec};
use ddmr_core::encoder::EncoderFeedback;
use ddmr_core::metrics::{settling_time, Accumulator, RunMetrics, Sample};
use ddmr_core::reference::Reference;
use ddmr_core::sim::{step_lanes, ScoredRun, ScoredStep, SharedReference};
use ddmr_core::{Controller, Pose, Real, Simulation};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;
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

    fn of(m: RunMetrics, signals: &Signals, dt: f64, band: Band) -> Self {
        Score {
            m,
            settle_position: settling_time(&signals.pos, dt, band.frac, band.floor),
            settle_heading: settling_time(&signals.head, dt, band.frac, band.floor),
        }
    }
}

/// The two error signals of one run, which the settling times need whole;
/// the values are the metrics accumulator's own, never recomputed.
struct Signals {
    pos: Vec<f64>,
    head: Vec<f64>,
}

impl Signals {
    /// Room for `capacity` samples, or `MemoryError` (the size is the
    /// user's duration/dt).
    fn try_new(capacity: usize) -> PyResult<Self> {
        Ok(Self {
            pos: try_vec(capacity, "settling-time signal")?,
            head: try_vec(capacity, "settling-time signal")?,
        })
    }

    #[inline]
    fn push(&mut self, s: Sample) {
        self.pos.push(s.position);
        self.head.push(s.heading);
    }

    fn clear(&mut self) {
        self.pos.clear();
        self.head.clear();
    }
}

/// At most this many runs step in lockstep as a group (they share one
/// reference sample a step when they track the same trajectory).
const GROUP: usize = 16;
/// Bytes of settling-time signal a thread may keep for a group; a long run
/// makes the group smaller rather than the memory larger.
const GROUP_SIGNAL_BYTES: usize = 16 << 20;

/// How many runs a group holds for runs of `samples` samples.
fn group_size(samples: usize) -> usize {
    (GROUP_SIGNAL_BYTES / (16 * samples.max(1))).clamp(1, GROUP)
}

/// The two trajectories give the same reference bits at every sample
/// (the same analytic parameters, or the very same sample buffers).
fn same_trajectory(a: &crate::sampled::Kind, b: &crate::sampled::Kind) -> bool {
    use crate::sampled::Kind;
    match (a, b) {
        (Kind::Analytic(x), Kind::Analytic(y)) => x == y,
        (Kind::Sampled(x), Kind::Sampled(y)) => std::sync::Arc::ptr_eq(x, y),
        _ => false,
    }
}

/// Consecutive runs that track the same trajectory, at most `size` a group:
/// index ranges into the batch.
fn groups(specs: &[&Spec], size: usize) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut start = 0;
    for i in 1..=specs.len() {
        let cut = i == specs.len()
            || i - start == size
            || !same_trajectory(&specs[start].trajectory, &specs[i].trajectory);
        if cut {
            out.push(start..i);
            start = i;
        }
    }
    out
}

/// Where run `i` of a batch starts, and what it has of its own besides its
/// spec: a plant and an encoder noise seed (a Monte-Carlo draw's), or the
/// spec's.
#[derive(Clone, Copy)]
struct Start {
    q0: [f64; 3],
    plant: Option<ddmr_core::Robot<f64>>,
    encoder_seed: Option<u64>,
}

impl Start {
    fn at(q0: [f64; 3]) -> Self {
        Start {
            q0,
            plant: None,
            encoder_seed: None,
        }
    }
}

/// One run of a group, as the core builds it: a controller that reads the
/// group's shared reference.
fn build_run<'s, T: crate::sampled::Pick>(
    s: &Spec,
    start: &Start,
    shared: &'s SharedReference<T>,
    dt: f64,
) -> Result<ScoredRun<T, &'s SharedReference<T>>, ddmr_core::Error> {
    let robot = s.robot.cast::<T>()?;
    let ctl = Controller::with_period(robot, s.law.cast::<T>()?, shared, dt)?;
    let q0 = start.q0;
    let q0 = Pose::new(T::of_f64(q0[0]), T::of_f64(q0[1]), T::of_f64(q0[2]));
    let feedback = match s.encoders {
        Some(e) => {
            let seed = start.encoder_seed.unwrap_or(e.seed);
            Some(EncoderFeedback::new(e.encoder, seed, robot, q0)?)
        }
        None => None,
    };
    let plant = start.plant.unwrap_or(s.plant);
    let sim = Simulation::with_plant(ctl, plant.cast::<T>()?, q0)?;
    Ok(ScoredRun::new(sim, feedback))
}

/// One run's result: its score (or why it stopped) and its last sample's
/// pose and tracking error (NaN where it did not get there).
struct Outcome<T> {
    score: Result<Score, String>,
    last: [T; 6],
}

impl<T: Real> Outcome<T> {
    fn failed(why: String) -> Self {
        Outcome {
            score: Err(why),
            last: [T::of_f64(f64::NAN); 6],
        }
    }
}

/// Where a group's step at sample `k` goes: each run's sample into its
/// settling-time signals, its pose into `poses`, its last pose and error
/// into its outcome, or why it stopped.
struct Keep<'a, T> {
    k: usize,
    samples: usize,
    signals: &'a mut [Signals],
    poses: Option<&'a mut [T]>,
    out: &'a mut [Outcome<T>],
}

impl<T: Real> Keep<'_, T> {
    /// Run `i`'s step. Inlined into both of the group's loops: it runs once
    /// a run-step.
    #[inline(always)]
    fn step(&mut self, i: usize, step: Result<ScoredStep<T>, ddmr_core::Error>) {
        let k = self.k;
        match step {
            Ok(step) => {
                self.signals[i].push(step.sample);
                if let Some(p) = self.poses.as_deref_mut() {
                    let at = (i * self.samples + k) * 3;
                    p[at..at + 3].copy_from_slice(step.q.as_slice());
                }
                if k + 1 == self.samples {
                    self.out[i].last[..3].copy_from_slice(step.q.as_slice());
                    self.out[i].last[3..].copy_from_slice(step.e.as_slice());
                }
            }
            Err(e) => self.out[i] = stopped(k, e),
        }
    }
}

/// A run the core stopped at step `k`.
#[cold]
fn stopped<T: Real>(k: usize, e: ddmr_core::Error) -> Outcome<T> {
    Outcome::failed(format!("step {k}: {e}"))
}

/// Simulates and scores the runs of one group in lockstep: at each sample
/// the trajectory is sampled once (`sample_clock(k·dt)`, the bits each
/// run's controller would compute) and every live run takes its step.
/// Gives up early once `stop` is set. Run `i` starts at `starts[i]`; with
/// `poses`, its pose at sample k goes to `poses[(i·samples + k)·3 ..][..3]`
/// (NaN from a failed step on).
#[allow(clippy::too_many_arguments)]
fn score_group<T: crate::sampled::Pick>(
    specs: &[&Spec],
    starts: &[Start],
    samples: usize,
    dt: f64,
    band: Band,
    signals: &mut [Signals],
    mut poses: Option<&mut [T]>,
    stop: &AtomicBool,
) -> Vec<Outcome<T>> {
    let err = |e: ddmr_core::Error| e.to_string();
    let shared = SharedReference::<T>::new();
    let traj = match specs[0].trajectory.prepare_core::<T>() {
        Ok(t) => t,
        Err(e) => return specs.iter().map(|_| Outcome::failed(err(e))).collect(),
    };
    let source = traj.source();
    let lanes = crate::avx2::sincos::<T>();
    let mut out: Vec<Outcome<T>> = Vec::with_capacity(specs.len());
    let mut runs = Vec::with_capacity(specs.len());
    for ((s, start), sig) in specs.iter().zip(starts).zip(signals.iter_mut()) {
        sig.clear();
        match build_run::<T>(s, start, &shared, dt) {
            Ok(r) => {
                runs.push(Some(r));
                out.push(Outcome {
                    score: Ok(Score::default()),
                    last: [T::of_f64(f64::NAN); 6],
                });
            }
            Err(e) => {
                runs.push(None);
                out.push(Outcome::failed(err(e)));
            }
        }
    }
    if let Some(p) = poses.as_deref_mut() {
        p.fill(T::of_f64(f64::NAN));
    }
    for k in 0..samples {
        if k % SIGNAL_CHECK_STEPS == 0 && stop.load(Ordering::Relaxed) {
            return specs
                .iter()
                .map(|_| Outcome::failed("interrupted".into()))
                .collect();
        }
        // Controller::clock: t_k = (k as f64)·Ts.
        shared.set(source.sample_clock(k as f64 * dt));
        let mut keep = Keep {
            k,
            samples,
            signals: &mut *signals,
            poses: poses.as_deref_mut(),
            out: &mut out,
        };
        match lanes {
            // The runs' sines and cosines LANES at a time (every run's bits
            // those of its own step_scored); a failed run is set to None.
            Some(sincos) => step_lanes::<T, _, LANES>(&mut runs, sincos, |i, s| keep.step(i, s)),
            None => {
                for (i, run) in runs.iter_mut().enumerate() {
                    if let Some(r) = run {
                        let step = r.step_scored();
                        let failed = step.is_err();
                        keep.step(i, step);
                        if failed {
                            *run = None;
                        }
                    }
                }
            }
        }
    }
    for ((run, sig), res) in runs.iter().zip(signals.iter()).zip(out.iter_mut()) {
        if let Some(r) = run {
            res.score = Ok(Score::of(r.metrics(), sig, dt, band));
        }
    }
    out
}

/// The batch's thread pool: made by a process's first batch and kept for
/// the rest of its life, so that no call starts threads. A pool is kept per
/// process id: a forked child (multiprocessing's default on Linux) inherits
/// the parent's pool but none of its threads, and would wait forever on
/// it; the child makes its own (the inherited one is leaked, as it has no
/// threads to stop). Its size is rayon's default: one thread a core, or
/// `RAYON_NUM_THREADS`.
fn pool() -> PyResult<&'static rayon_core::ThreadPool> {
    static POOL: Mutex<Option<(u32, &'static rayon_core::ThreadPool)>> = Mutex::new(None);
    let pid = std::process::id();
    let mut held = POOL.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((owner, pool)) = *held {
        if owner == pid {
            return Ok(pool);
        }
    }
    let pool = rayon_core::ThreadPoolBuilder::new()
        .thread_name(|i| format!("ddmr-batch-{i}"))
        .build()
        .map_err(|e| {
            pyo3::exceptions::PyRuntimeError::new_err(format!(
                "cannot start the batch's threads: {e}"
            ))
        })?;
    let pool: &'static rayon_core::ThreadPool = Box::leak(Box::new(pool));
    *held = Some((pid, pool));
    Ok(pool)
}

/// Scores every run in one parallel region on `pool`, whose threads live
/// as long as the process (no thread is started per call).
/// `scratch` holds one worker's settling-time signals per entry: that many
/// workers are spawned, and each takes groups one at a time from a shared
/// counter, so that a worker slowed by other work on the machine takes
/// fewer. The calling (main) thread only waits, and looks at pending
/// signals while it does: Python runs signal handlers on its main thread
/// alone, so the workers watch a flag that it sets when a handler raised,
/// and that exception is returned. Run `i` is `specs[i]` from `starts[i]`;
/// with `poses` (room for every run's samples), its poses go there.
/// Which worker runs which group changes no bit of any result.
#[allow(clippy::too_many_arguments)]
fn score_all<T: crate::sampled::Pick>(
    pool: &rayon_core::ThreadPool,
    specs: &[&Spec],
    starts: &[Start],
    samples: usize,
    dt: f64,
    band: Band,
    mut scratch: Vec<Vec<Signals>>,
    poses: Option<&mut [T]>,
) -> Result<Vec<Outcome<T>>, PyErr> {
    let size = scratch.first().map_or(1, Vec::len);
    let parts = groups(specs, size);
    // Each group's own stretch of `poses`, taken by the one worker that
    // scores it (the lock is never contended).
    let mut slots: Vec<Mutex<Option<&mut [T]>>> = Vec::with_capacity(parts.len());
    match poses {
        Some(mut rest) => {
            for r in &parts {
                let (head, tail) = rest.split_at_mut(r.len() * samples * 3);
                slots.push(Mutex::new(Some(head)));
                rest = tail;
            }
        }
        None => slots.extend(parts.iter().map(|_| Mutex::new(None))),
    }
    let next = AtomicUsize::new(0);
    let finished = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let main = std::thread::current();
    let workers = scratch.len();
    let done: Mutex<Vec<(usize, Vec<Outcome<T>>)>> = Mutex::new(Vec::new());
    let mut signal = None;
    pool.in_place_scope(|scope| {
        for signals in scratch.iter_mut() {
            let (stop, main, next, parts, slots) = (&stop, main.clone(), &next, &parts, &slots);
            let (finished, done) = (&finished, &done);
            scope.spawn(move |_| {
                // Unparks the waiting thread even if a run panics.
                struct Finish<'a>(&'a AtomicUsize, std::thread::Thread);
                impl Drop for Finish<'_> {
                    fn drop(&mut self) {
                        self.0.fetch_add(1, Ordering::Release);
                        self.1.unpark();
                    }
                }
                let _finish = Finish(finished, main);
                let mut mine = Vec::new();
                loop {
                    let g = next.fetch_add(1, Ordering::Relaxed);
                    let Some(range) = parts.get(g) else { break };
                    let (part, starts) = (&specs[range.clone()], &starts[range.clone()]);
                    let mut slot = slots[g].lock().expect("pose slot poisoned");
                    let poses = slot.as_deref_mut();
                    let res =
                        score_group::<T>(part, starts, samples, dt, band, signals, poses, stop);
                    mine.push((range.start, res));
                }
                done.lock().expect("results poisoned").extend(mine);
            });
        }
        while finished.load(Ordering::Acquire) < workers {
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
    });
    if let Some(e) = signal {
        return Err(e);
    }
    let mut outcomes: Vec<Option<Outcome<T>>> = (0..specs.len()).map(|_| None).collect();
    for (start, res) in done.into_inner().expect("results poisoned") {
        for (i, r) in res.into_iter().enumerate() {
            outcomes[start + i] = Some(r);
        }
    }
    Ok(outcomes
        .into_iter()
        .map(|o| o.expect("every group is scored"))
        .collect())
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

/// Simulates every run in `runs` (a list of `RunSpec`) for `samples`
/// samples and returns their metrics, scored against the true pose, without
/// the GIL and on all cores.
#[pyfunction]
#[pyo3(signature = (runs, samples, dt, dtype, settle_frac=0.02, settle_floor=1e-9))]
#[allow(clippy::too_many_arguments)]
fn simulate_batch<'py>(
    py: Python<'py>,
    runs: &Bound<'py, PyList>,
    samples: usize,
    dt: f64,
    dtype: Dtype,
    settle_frac: f64,
    settle_floor: f64,
) -> PyResult<Bound<'py, PyDict>> {
    // Borrowed, not copied: a RunSpec is frozen, and the list keeps it alive
    // for the whole call (a spec holds its law by value, some kB).
    let mut held = Vec::with_capacity(runs.len());
    for (i, item) in runs.iter().enumerate() {
        let kind = item
            .get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_default();
        let spec = item.cast_into::<RunSpec>().map_err(|_| {
            pyo3::exceptions::PyTypeError::new_err(format!(
                "runs[{i}] must be a ddmr._core.RunSpec, got {kind}"
            ))
        })?;
        held.push(spec);
    }
    let specs: Vec<&Spec> = held.iter().map(|b| &b.get().0).collect();
    let starts: Vec<Start> = specs.iter().map(|s| Start::at(s.q0)).collect();
    for s in &specs {
        crate::ltv::warn_period(py, &s.law, dt, 1)?;
    }
    let band = Band {
        frac: settle_frac,
        floor: settle_floor,
    };
    let job = Job {
        specs: &specs,
        starts: &starts,
        samples,
        dt,
        band,
        poses: false,
        workers: None,
    };
    dispatch!(dtype, score_dtype(py, job, false))
}

/// A batch to score: run `i` is `specs[i]` from `starts[i]`.
#[derive(Clone, Copy)]
struct Job<'a> {
    specs: &'a [&'a Spec],
    starts: &'a [Start],
    samples: usize,
    dt: f64,
    band: Band,
    /// Keep every run's pose at every sample.
    poses: bool,
    /// Workers on the pool (None: one a pool thread).
    workers: Option<usize>,
}

/// Scores a [`Job`] in `T` in one parallel region (the GIL released once)
/// and returns the dict of arrays; with `finals`, also each run's last pose
/// and error (`final_pose`, `final_error`), and with `job.poses` every pose
/// (`q`, (N, samples, 3)).
fn score_dtype<'py, T: crate::sampled::Pick + numpy::Element>(
    py: Python<'py>,
    job: Job<'_>,
    finals: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let n = job.specs.len();
    let pool = pool()?;
    let threads = job
        .workers
        .unwrap_or_else(|| pool.current_num_threads())
        .clamp(1, n.max(1));
    let size = group_size(job.samples).min(n.max(1));
    let scratch = (0..threads)
        .map(|_| (0..size).map(|_| Signals::try_new(job.samples)).collect())
        .collect::<PyResult<Vec<Vec<_>>>>()?;
    let mut poses: Vec<T> = Vec::new();
    if job.poses {
        let len = count(count(n, job.samples, "poses")?, 3, "poses")?;
        poses = try_vec(len, "poses")?;
        poses.resize(len, T::of_f64(f64::NAN));
    }
    let out = py.detach(|| {
        let poses = job.poses.then_some(poses.as_mut_slice());
        score_all::<T>(
            pool,
            job.specs,
            job.starts,
            job.samples,
            job.dt,
            job.band,
            scratch,
            poses,
        )
    })?;
    let scores: Vec<Result<Score, String>> = out.iter().map(|o| o.score.clone()).collect();
    let d = scores_dict(py, &scores)?;
    if finals {
        let last = |from: usize| {
            out.iter()
                .flat_map(|o| o.last[from..from + 3].to_vec())
                .collect()
        };
        d.set_item("final_pose", to_array2(py, last(0), 3)?)?;
        d.set_item("final_error", to_array2(py, last(3), 3)?)?;
    }
    if job.poses {
        let q = PyArray1::from_vec(py, poses).reshape([n, job.samples, 3])?;
        d.set_item("q", q)?;
    }
    Ok(d)
}

/// `simulate_batch` of one run template from each row of `starts`, an
/// (N, 3) float64 array of finite start poses: one call and one parallel
/// region for the whole batch, the template converted once (the runs share
/// it, and one reference sample a step in groups), no `RunSpec` a run.
/// The template's own `q0` is not used. Besides the metrics, the dict has
/// each run's `final_pose` and `final_error` (N, 3) and, with `poses`,
/// every pose `q` (N, samples, 3), in the run's dtype. `workers` (>= 1)
/// caps how many of the pool's threads score the batch; the results are
/// the same bits for any number. `plants` ((N, 2): wheel radius and half
/// track) and `encoder_seeds` ((N,) uint64) give each run its own plant
/// (the template plant's wheel limit) and encoder noise seed, as a
/// Monte-Carlo draw does.
#[pyfunction]
#[pyo3(signature = (template, starts, samples, dt, dtype, settle_frac=0.02, settle_floor=1e-9, poses=false, workers=None, plants=None, encoder_seeds=None))]
#[allow(clippy::too_many_arguments)]
fn simulate_starts<'py>(
    py: Python<'py>,
    template: PyRef<'py, RunSpec>,
    starts: &Bound<'py, PyAny>,
    samples: usize,
    dt: f64,
    dtype: Dtype,
    settle_frac: f64,
    settle_floor: f64,
    poses: bool,
    workers: Option<usize>,
    plants: Option<&Bound<'py, PyAny>>,
    encoder_seeds: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let rows = read_rows::<f64, 3>(starts, "starts")?;
    let mut runs = Vec::with_capacity(rows.len());
    for (i, r) in rows.iter().enumerate() {
        if !r.iter().all(|x| x.is_finite()) {
            return Err(crate::errors::parameter(
                format!("starts[{i}] must be finite, got a NaN or infinite element"),
                "starts",
                "finite",
                None,
                Some(i),
            ));
        }
        runs.push(Start::at([r[0], r[1], r[2]]));
    }
    if runs.is_empty() {
        return Err(pyo3::exceptions::PyValueError::new_err(
            "starts must hold at least one row",
        ));
    }
    if workers == Some(0) {
        return Err(crate::errors::parameter(
            "workers must be >= 1, got 0".into(),
            "workers",
            ">= 1",
            Some(0.0),
            None,
        ));
    }
    let spec = &template.0;
    if let Some(p) = plants {
        // Each run's plant: (wheel_radius, half_track), the template
        // plant's wheel limit.
        let sizes = read_rows::<f64, 2>(p, "plants")?;
        same_len(&[("starts", runs.len()), ("plants", sizes.len())])?;
        let limit = spec.plant.max_wheel_speed();
        for (i, (run, rb)) in runs.iter_mut().zip(&sizes).enumerate() {
            let plant = ddmr_core::Robot::new(rb[0], rb[1], limit)
                .map_err(|e| crate::errors::to_py_at(i, e))?;
            run.plant = Some(plant);
        }
    }
    if let Some(s) = encoder_seeds {
        if spec.encoders.is_none() {
            return Err(pyo3::exceptions::PyValueError::new_err(
                "encoder_seeds needs a template with encoders",
            ));
        }
        let seeds = read_vec::<u64>(s, "encoder_seeds")?;
        same_len(&[("starts", runs.len()), ("encoder_seeds", seeds.len())])?;
        for (run, seed) in runs.iter_mut().zip(seeds) {
            run.encoder_seed = Some(seed);
        }
    }
    crate::ltv::warn_period(py, &spec.law, dt, 1)?;
    let specs: Vec<&Spec> = vec![spec; runs.len()];
    let job = Job {
        specs: &specs,
        starts: &runs,
        samples,
        dt,
        band: Band {
            frac: settle_frac,
            floor: settle_floor,
        },
        poses,
        workers,
    };
    dispatch!(dtype, score_dtype(py, job, true))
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
    let mut signals = Signals::try_new(t.len())?;
    let mut acc = Accumulator::new(dt);
    for k in 0..t.len() {
        signals.push(acc.push(
            t[k],
            &e[k].into(),
            &q_ref[k].into(),
            &q[k].into(),
            &wheel[k].into(),
            sat[k],
        ));
    }
    scores_dict(py, &[Ok(Score::of(acc.finish(), &signals, dt, band))])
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
    dtype: Dtype,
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
    m.add_function(wrap_pyfunction!(simulate_starts, m)?)?;
    m.add_function(wrap_pyfunction!(run_metrics, m)?)?;
    Ok(())
}
