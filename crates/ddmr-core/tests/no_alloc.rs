//! The control step and the RK4 plant never touch the heap.

use ddmr_core::{Controller, Gains, Law, Pose, Robot, Simulation, Trajectory};
mod common;
use common::counting::{allocations_during, Counting};

#[global_allocator]
static GLOBAL: Counting = Counting;

fn run<T: ddmr_core::Real>(law: Law<T>, traj: Trajectory<T>) -> (u64, T) {
    let ctl = Controller::new(Robot::turtlebot3_burger(), law, traj, T::of_f64(0.01)).unwrap();
    let mut sim = Simulation::new(ctl, Pose::new(T::of_f64(1.1), T::of_f64(0.8), T::ZERO)).unwrap();
    let mut saturated = 0;
    for _ in 0..100_000 {
        let r = sim.step().unwrap();
        saturated += u64::from(r.command.saturated);
    }
    (saturated, sim.pose()[0])
}

#[test]
fn zero_allocations_over_1e5_controller_and_rk4_steps() {
    let (allocations, (a, b, c)) = allocations_during(|| {
        let a = run::<f64>(
            Gains::scheduled(0.9, 85.0).unwrap().into(),
            Trajectory::klancar_figure_eight(),
        );
        let b = run::<f64>(
            Gains::pole_placement(0.6, 2.0).unwrap().into(),
            Trajectory::constant(0.01, 0.02, Pose::new(0.0, 0.0, 0.0)).unwrap(),
        );
        let c = run::<f32>(
            Gains::scheduled(0.9, 85.0).unwrap().into(),
            Trajectory::klancar_figure_eight(),
        );
        (a, b, c)
    });
    assert_eq!(allocations, 0, "allocations during 3 × 10⁵ steps");
    // The runs did real work (the fast figure-eight saturates a Burger).
    assert!(a.0 > 0 && c.0 > 0);
    assert!(a.1.is_finite() && b.1.is_finite() && c.1.is_finite());
}

#[test]
fn the_counter_sees_an_allocation() {
    let (allocations, boxed) = allocations_during(|| Box::new([0u8; 64]));
    assert!(allocations >= 1 && boxed.len() == 64);
}
