//! The cost of one run-step of a batch of scored runs (closed loop plus
//! metrics), for `valgrind --tool=callgrind`: a group of 16 runs (a gain
//! grid) tracking one figure-eight, in lockstep, reading one
//! [`SharedReference`] sample a step, as `ddmr.experiments.batch.run_batch`
//! runs them (`benches/step_cost.sh` takes the difference of two lengths).

use ddmr_core::sim::{ScoredRun, SharedReference};
use ddmr_core::{Controller, Gains, Pose, Real, Robot, Simulation, Trajectory};
use std::hint::black_box;

const GROUP: usize = 16;

fn run<T: Real>(steps: u64) -> f64 {
    let c = T::of_f64;
    let traj = Trajectory::figure_eight(c(1.1), c(0.9), c(0.7), c(0.7), c(30.0)).unwrap();
    let shared = SharedReference::<T>::new();
    let mut runs: Vec<_> = (0..GROUP)
        .map(|i| {
            let law = Gains::scheduled(c(0.3 + 0.04 * i as f64), c(10.0 + 5.0 * i as f64))
                .unwrap()
                .into();
            let ctl =
                Controller::with_period(Robot::turtlebot3_burger(), law, &shared, 0.01).unwrap();
            ScoredRun::new(
                Simulation::new(ctl, Pose::new(c(1.1), c(0.8), T::ZERO)).unwrap(),
                None,
            )
        })
        .collect();
    let mut total = 0.0;
    for k in 0..steps {
        shared.set(traj.sample_clock(k as f64 * 0.01));
        for r in runs.iter_mut() {
            total += black_box(r.step().unwrap()).position;
        }
    }
    total
}

fn main() {
    let mut args = std::env::args().skip(1);
    let dtype = args.next().unwrap_or_else(|| "f64".into());
    let steps: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(1000);
    let x = match dtype.as_str() {
        "f32" => run::<f32>(steps),
        _ => run::<f64>(steps),
    };
    println!("{dtype} {steps} steps x {GROUP} runs, sum = {x}");
}
