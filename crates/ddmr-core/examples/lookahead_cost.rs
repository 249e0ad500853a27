//! `step_cost` with the reference sampled 8 steps ahead in lanes
//! ([`ddmr_core::lookahead::Lookahead`]), for `valgrind --tool=callgrind`:
//!
//!     cargo build --release -p ddmr-core --example lookahead_cost
//!     valgrind --tool=callgrind target/release/examples/lookahead_cost f64 1000 avx2
//!
//! A third argument `avx2` fills the blocks with the lanes compiled for
//! AVX2, as `ddmr.simulate` does on a CPU that has it; without it they are
//! compiled for the target's baseline (SSE2 on x86-64). A binary of its
//! own, not a mode of `step_cost`: a second caller of the plain trajectory's
//! sampling there would change what LLVM inlines into the plain loop.

use ddmr_core::lookahead::Lookahead;
use ddmr_core::reference::Reference;
use ddmr_core::{Controller, Gains, Pose, Real, RefPoint, Robot, Simulation, Trajectory};
use std::hint::black_box;

fn run<T: Real>(steps: u64, how: &str) -> T {
    let c = T::of_f64;
    let traj = Trajectory::figure_eight(c(1.1), c(0.9), c(0.7), c(0.7), c(60.0)).unwrap();
    let period = c(0.01).widen();
    match how {
        #[cfg(target_arch = "x86_64")]
        "avx2" => {
            assert!(std::arch::is_x86_feature_detected!("avx2"), "no AVX2 here");
            looped(
                Lookahead::with_sampler(traj, period, sample_avx2::<T, 8>),
                steps,
            )
        }
        _ => looped(Lookahead::<T, _, 8>::new(traj, period), steps),
    }
}

/// The block's samples compiled for AVX2 (never FMA, another feature).
/// Only called where `run` found AVX2.
#[cfg(target_arch = "x86_64")]
fn sample_avx2<T: Real, const N: usize>(r: &Trajectory<T>, t: [f64; N]) -> [RefPoint<T>; N] {
    #[target_feature(enable = "avx2")]
    unsafe fn sample<T: Real, const N: usize>(r: &Trajectory<T>, t: [f64; N]) -> [RefPoint<T>; N] {
        r.sample_clock_lanes(t)
    }
    // SAFETY: installed only after the CPU was found to have AVX2.
    unsafe { sample(r, t) }
}

fn looped<T: Real, R: Reference<T>>(traj: R, steps: u64) -> T {
    let c = T::of_f64;
    let law = Gains::scheduled(c(0.9), c(85.0)).unwrap().into();
    let ctl =
        Controller::with_period(Robot::turtlebot3_burger(), law, traj, c(0.01).widen()).unwrap();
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
    let how = args.next().unwrap_or_default();
    let x = match dtype.as_str() {
        "f32" => run::<f32>(steps, &how).widen(),
        _ => run::<f64>(steps, &how),
    };
    println!("{dtype} {steps} steps, x = {x}");
}
