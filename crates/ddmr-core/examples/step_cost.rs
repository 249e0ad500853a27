//! The cost of one 100 Hz control step plus one RK4 plant step, for
//! `valgrind --tool=callgrind` (instruction counts are stable where
//! wall-clock time is not):
//!
//!     cargo build --release -p ddmr-core --example step_cost
//!     valgrind --tool=callgrind target/release/examples/step_cost f64 1000
//!     valgrind --tool=callgrind target/release/examples/step_cost f64 2000
//!
//! The difference of the two totals over 1000 is the per-step count
//! (`benches/step_cost.sh` does this).

use ddmr_core::{Controller, Gains, Pose, Real, Robot, Simulation, Trajectory};
use std::hint::black_box;

fn run<T: Real>(steps: u64) -> T {
    let c = T::of_f64;
    let traj = Trajectory::figure_eight(c(1.1), c(0.9), c(0.7), c(0.7), c(60.0)).unwrap();
    let law = Gains::scheduled(c(0.9), c(85.0)).unwrap().into();
    let ctl = Controller::new(Robot::turtlebot3_burger(), law, traj, c(0.01)).unwrap();
    let mut sim = Simulation::new(ctl, Pose::new(c(1.1), c(0.8), T::ZERO)).unwrap();
    for _ in 0..steps {
        black_box(sim.step().unwrap());
    }
    sim.pose()[0]
}

fn main() {
    let mut args = std::env::args().skip(1);
    let dtype = args.next().unwrap_or_else(|| "f64".into());
    let steps: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(1000);
    let x = match dtype.as_str() {
        "f32" => run::<f32>(steps).widen(),
        _ => run::<f64>(steps),
    };
    println!("{dtype} {steps} steps, x = {x}");
}
