//! The cost of one run-step of the `batch_cost` example's group (16 scored
//! runs of a gain grid on one figure-eight, one [`SharedReference`] sample
//! a step) stepped with `ddmr_core::sim::step_lanes`: the runs' sines and
//! cosines 8 at a time, for `valgrind --tool=callgrind`
//! (`benches/step_cost.sh` takes the difference of two lengths):
//!
//!     batch_lanes_cost f64 1000 avx2
//!
//! The third argument: `lanes` compiles the lanes for the target's baseline
//! (SSE2 on x86-64), `avx2` for AVX2, as `ddmr.simulate_batch` runs them on
//! a CPU that has it. A binary of its own, so that `batch_cost`'s loop is
//! compiled as before.

use ddmr_core::sim::{step_lanes, ScoredRun, SharedReference};
use ddmr_core::{math, Controller, Gains, Pose, Real, Robot, Simulation, Trajectory};
use std::hint::black_box;

const GROUP: usize = 16;

/// Sine and cosine of 8 lanes at once.
type SinCos<T> = fn([T; 8]) -> ([T; 8], [T; 8]);

/// The group's 16 runs, each a gain of a grid, from one start.
fn group<T: Real>(shared: &SharedReference<T>) -> Vec<ScoredRun<T, &SharedReference<T>>> {
    let c = T::of_f64;
    (0..GROUP)
        .map(|i| {
            let law = Gains::scheduled(c(0.3 + 0.04 * i as f64), c(10.0 + 5.0 * i as f64))
                .unwrap()
                .into();
            let ctl =
                Controller::with_period(Robot::turtlebot3_burger(), law, shared, 0.01).unwrap();
            ScoredRun::new(
                Simulation::new(ctl, Pose::new(c(1.1), c(0.8), T::ZERO)).unwrap(),
                None,
            )
        })
        .collect()
}

fn trajectory<T: Real>() -> Trajectory<T> {
    let c = T::of_f64;
    Trajectory::figure_eight(c(1.1), c(0.9), c(0.7), c(0.7), c(30.0)).unwrap()
}

fn run_lanes<T: Real>(steps: u64, sincos: SinCos<T>) -> f64 {
    let traj = trajectory::<T>();
    let shared = SharedReference::<T>::new();
    let mut runs: Vec<_> = group(&shared).into_iter().map(Some).collect();
    let mut total = 0.0;
    for k in 0..steps {
        shared.set(traj.sample_clock(k as f64 * 0.01));
        step_lanes::<T, _, 8>(&mut runs, sincos, |_, r| {
            total += black_box(r.unwrap().sample).position;
        });
    }
    total
}

fn main() {
    let mut args = std::env::args().skip(1);
    let dtype = args.next().unwrap_or_else(|| "f64".into());
    let steps: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(1000);
    let how = args.next().unwrap_or_else(|| "avx2".into());
    let x = match dtype.as_str() {
        "f32" => run_lanes(steps, pick::<f32>(&how)),
        _ => run_lanes(steps, pick::<f64>(&how)),
    };
    println!("{dtype} {steps} steps x {GROUP} runs ({how}), sum = {x}");
}

fn pick<T: Real>(how: &str) -> SinCos<T> {
    match how {
        "lanes" => math::sin_cos_lanes::<T, 8>,
        "avx2" => {
            assert!(std::arch::is_x86_feature_detected!("avx2"), "no AVX2 here");
            sincos_avx2::<T>
        }
        _ => panic!("lanes or avx2, got {how}"),
    }
}

fn sincos_avx2<T: Real>(x: [T; 8]) -> ([T; 8], [T; 8]) {
    #[target_feature(enable = "avx2")]
    unsafe fn avx2<T: Real>(x: [T; 8]) -> ([T; 8], [T; 8]) {
        math::sin_cos_lanes(x)
    }
    // SAFETY: `pick` hands this out only after checking for AVX2.
    unsafe { avx2(x) }
}
