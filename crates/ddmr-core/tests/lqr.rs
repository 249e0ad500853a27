//! The LTV law's LQR design: the fixed-order linear algebra against exact
//! results, the Riccati solver against closed forms and its own equation,
//! the table without allocation. (SciPy and WPILib check it from Python:
//! tests/core/test_lqr.py.)

use ddmr_core::dare;
use ddmr_core::linalg::{expm, mul, solve};
use ddmr_core::lqr::{self, Weights};
use ddmr_core::ltv::Axis;
use ddmr_core::Error;
use nalgebra::{Matrix1, Matrix2, Matrix3, SMatrix};
mod common;
use common::counting::{allocations_during, Counting};

#[global_allocator]
static GLOBAL: Counting = Counting;

fn name(e: Error) -> &'static str {
    e.name()
}

#[test]
fn products_are_exact_and_solves_within_rounding() {
    let a = Matrix3::new(2.0, 1.0, 0.0, 1.0, 3.0, 1.0, 0.0, 1.0, 4.0);
    let x = Matrix3::new(1.0, -2.0, 3.0, 0.0, 5.0, -1.0, 2.0, 2.0, 0.0);
    let b = mul(&a, &x);
    assert_eq!(b, a * x); // small integers: every sum exact
    let err = (solve(&a, &b).unwrap() - x).abs().max();
    assert!(err <= 8.0 * f64::EPSILON, "{err}");
    // A zero leading entry needs the row swap.
    let p = Matrix2::new(0.0, 1.0, 1.0, 0.0);
    assert_eq!(
        solve(&p, &Matrix2::new(3.0, 4.0, 5.0, 6.0)).unwrap(),
        Matrix2::new(5.0, 6.0, 3.0, 4.0)
    );
    assert!(solve(&Matrix2::new(1.0, 2.0, 2.0, 4.0), &Matrix2::identity()).is_none());
}

#[test]
fn the_exponential_matches_closed_forms() {
    // Nilpotent: exp([[0, t], [0, 0]]) = [[1, t], [0, 1]] exactly.
    let n = Matrix2::new(0.0, 0.37, 0.0, 0.0);
    assert_eq!(expm(&n).unwrap(), Matrix2::new(1.0, 0.37, 0.0, 1.0));
    // A rotation by θ (needing squarings for the larger angles).
    for theta in [1e-9, 0.3, 2.0, 25.0] {
        let r = expm(&Matrix2::new(0.0, theta, -theta, 0.0)).unwrap();
        let (s, c) = (libm::sin(theta), libm::cos(theta));
        let want = Matrix2::new(c, s, -s, c);
        let tol = 4.0 * f64::EPSILON * (1.0 + theta);
        assert!((r - want).abs().max() <= tol, "θ = {theta}: {r} vs {want}");
    }
    // Diagonal: e^a on the diagonal.
    let d = expm(&Matrix2::new(-3.0, 0.0, 0.0, 0.5)).unwrap();
    assert!((d[(0, 0)] / libm::exp(-3.0) - 1.0).abs() < 8.0 * f64::EPSILON);
    assert!((d[(1, 1)] / libm::exp(0.5) - 1.0).abs() < 8.0 * f64::EPSILON);
    assert!(expm(&Matrix2::new(f64::NAN, 0.0, 0.0, 0.0)).is_none());
}

#[test]
fn a_scalar_riccati_equation_gives_the_golden_ratio() {
    // p = p − p²/(1 + p) + 1, i.e. p² = p + 1.
    let one = Matrix1::new(1.0);
    let s = dare::solve(&one, &one, &one, &one).unwrap();
    assert!((s.p[(0, 0)] - (1.0 + libm::sqrt(5.0)) / 2.0).abs() <= 2.0 * f64::EPSILON);
    assert!(s.iterations >= 2 && s.change <= dare::TOLERANCE);
}

#[test]
fn a_double_integrator_satisfies_its_equation() {
    let dt = 0.1;
    let a = Matrix2::new(1.0, dt, 0.0, 1.0);
    let b = SMatrix::<f64, 2, 1>::new(dt * dt / 2.0, dt);
    let q = Matrix2::new(1.0, 0.0, 0.0, 0.5);
    let r = Matrix1::new(0.01);
    let p = dare::solve(&a, &b, &q, &r).unwrap().p;
    let gain = (r + b.transpose() * p * b).try_inverse().unwrap() * b.transpose() * p * a;
    let residual = a.transpose() * p * a - a.transpose() * p * b * gain + q - p;
    assert!(residual.abs().max() <= 1e-12 * p.abs().max(), "{residual}");
    assert_eq!(p, p.transpose());
}

#[test]
fn a_pair_that_cannot_be_stabilised_is_refused() {
    // An unstable mode the input does not reach.
    let a = Matrix2::new(1.5, 0.0, 0.0, 0.5);
    let b = SMatrix::<f64, 2, 1>::new(0.0, 1.0);
    let e = dare::solve(&a, &b, &Matrix2::identity(), &Matrix1::new(1.0)).unwrap_err();
    assert_eq!(name(e), "A, B");
    let q = Matrix2::new(1.0, 2.0, 2.0, 1.0); // indefinite
    let e = dare::solve(&a, &b, &q, &Matrix1::new(1.0)).unwrap_err();
    assert_eq!(name(e), "Q");
    let e = dare::solve(&a, &b, &Matrix2::identity(), &Matrix1::new(0.0)).unwrap_err();
    assert_eq!(name(e), "R");
}

#[test]
fn the_ltv_gains_solve_the_riccati_equation_and_stabilise() {
    for (v, w) in [
        (0.2, 0.0),
        (-0.15, 0.0),
        (0.1, 1.5),
        (0.0, 0.0),
        (1e-5, -0.8),
        (2.0, 3.0),
    ] {
        let d = lqr::gain(v, w, &Weights::WPILIB, 0.02).unwrap();
        let (a, b, p) = (d.ad, d.bd, d.p);
        let (q, r) = Weights::WPILIB.q_r();
        let k = (r + b.transpose() * p * b).try_inverse().unwrap() * b.transpose() * p * a;
        assert!(
            (k - d.k).abs().max() <= 1e-9 * (1.0 + k.abs().max()),
            "K at {v}, {w}"
        );
        let residual = a.transpose() * p * a - a.transpose() * p * b * k + q - p;
        assert!(
            residual.abs().max() <= 1e-10 * p.abs().max(),
            "at {v}, {w}: {residual}"
        );
        // The closed loop decays: a high power of A_d − B_d·K is small.
        let mut m = a - b * d.k;
        for _ in 0..40 {
            m = m * m; // m^(2^40)
        }
        assert!(m.abs().max() < 1e-6, "at {v}, {w}");
        assert!(d.iterations <= 40, "{} steps at {v}, {w}", d.iterations);
    }
}

#[test]
fn a_table_is_built_without_allocating_and_keeps_its_period() {
    let v = Axis {
        start: -0.3,
        step: 0.05,
        n: 12,
    };
    let w = Axis {
        start: -1.0,
        step: 1.0,
        n: 3,
    };
    let (allocations, table) =
        allocations_during(|| lqr::gain_table(&Weights::WPILIB, 0.01, v, w).unwrap());
    assert_eq!(allocations, 0);
    assert_eq!(table.dt(), Some(0.01));
    assert_eq!(table.gains().len(), 36);
    let node = lqr::gain(-0.3 + 5.0 * 0.05, 1.0, &Weights::WPILIB, 0.01)
        .unwrap()
        .k;
    assert_eq!(table.gains()[5 * 3 + 2], node);
    assert_eq!(table.cast::<f32>().unwrap().dt(), Some(0.01f32));
}

#[test]
fn bad_designs_name_the_argument() {
    let v = Axis {
        start: -0.3,
        step: 0.1,
        n: 6,
    };
    let one = Axis {
        start: 0.0,
        step: 1.0,
        n: 1,
    };
    let bad = |q: [f64; 3], dt: f64, v: Axis<f64>| {
        let weights = Weights {
            qelems: q,
            relems: [1.0, 2.0],
        };
        name(lqr::gain_table(&weights, dt, v, one).unwrap_err())
    };
    assert_eq!(bad([0.1, 0.0, 1.0], 0.01, v), "qelems");
    assert_eq!(bad([0.1, 0.1, 1.0], -0.01, v), "dt");
    assert_eq!(
        bad([0.1, 0.1, 1.0], 0.01, Axis { step: 0.0, ..v }),
        "v_step"
    );
    assert_eq!(bad([0.1, 0.1, 1.0], 0.01, Axis { n: 65, ..v }), "nodes");
    assert_eq!(bad([0.1, 0.1, 1.0], 1e300, v), "qelems, relems, dt");
    let w = Weights::WPILIB;
    assert_eq!(name(lqr::gain(f64::NAN, 0.0, &w, 0.01).unwrap_err()), "v_r");
    assert_eq!(
        name(lqr::gain(0.1, f64::INFINITY, &w, 0.01).unwrap_err()),
        "w_r"
    );
}
