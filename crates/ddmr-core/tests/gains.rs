//! Gains against eq. (17) through the linearised closed loop, eq. (15)+(16).

// The truth is computed independently, with std's own float functions:
// the core's float rules (clippy.toml) bind the core, not its checks.
#![allow(clippy::disallowed_methods)]

use ddmr_core::{Error, Gains};
use nalgebra::Matrix3;
use proptest::prelude::*;

/// A_cl = A − B·K of the linearised error model.
fn closed_loop(k1: f64, k2: f64, k3: f64, v_r: f64, w_r: f64) -> Matrix3<f64> {
    let s = if v_r > 0.0 {
        1.0
    } else if v_r < 0.0 {
        -1.0
    } else {
        0.0
    };
    let a = Matrix3::new(0.0, w_r, 0.0, -w_r, 0.0, v_r, 0.0, 0.0, 0.0);
    let bk = Matrix3::new(k1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, s * k2, k3);
    a - bk
}

/// Coefficients (c2, c1, c0) of det(sI − M) = s³ + c2 s² + c1 s + c0, from
/// the matrix invariants: trace, principal 2×2 minors, determinant.
fn char_poly(m: &Matrix3<f64>) -> (f64, f64, f64) {
    let minors = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)] + m[(0, 0)] * m[(2, 2)]
        - m[(0, 2)] * m[(2, 0)]
        + m[(1, 1)] * m[(2, 2)]
        - m[(1, 2)] * m[(2, 1)];
    (-m.trace(), minors, -m.determinant())
}

/// (s + 2ζω)(s² + 2ζω s + ω²), eq. (17).
fn desired(zeta: f64, wn: f64) -> (f64, f64, f64) {
    (
        4.0 * zeta * wn,
        4.0 * zeta * zeta * wn * wn + wn * wn,
        2.0 * zeta * wn * wn * wn,
    )
}

fn close(a: (f64, f64, f64), b: (f64, f64, f64), rel: f64) -> bool {
    let ok = |x: f64, y: f64| (x - y).abs() <= rel * (1.0 + y.abs());
    ok(a.0, b.0) && ok(a.1, b.1) && ok(a.2, b.2)
}

proptest! {
    #[test]
    fn pole_placement_places_the_poles_of_eq_17(
        zeta in 0.05f64..=1.0,
        wn in 0.1f64..10.0,
        v_abs in 0.01f64..2.0,
        forward in any::<bool>(),
        w_r in -3.0f64..3.0,
    ) {
        let v_r = if forward { v_abs } else { -v_abs };
        let k = Gains::pole_placement(zeta, wn).unwrap().at(v_r, w_r);
        prop_assert_eq!(k.k1, k.k3);
        let got = char_poly(&closed_loop(k.k1, k.k2, k.k3, v_r, w_r));
        prop_assert!(close(got, desired(zeta, wn), 1e-9), "{:?} vs {:?}", got, desired(zeta, wn));
    }

    #[test]
    fn scheduled_gains_place_poles_at_the_scheduled_frequency(
        zeta in 0.05f64..=1.0,
        g in 0.1f64..100.0,
        v_abs in 0.01f64..2.0,
        forward in any::<bool>(),
        w_r in -3.0f64..3.0,
    ) {
        let v_r = if forward { v_abs } else { -v_abs };
        let k = Gains::scheduled(zeta, g).unwrap().at(v_r, w_r);
        let wn = (w_r * w_r + g * v_r * v_r).sqrt();
        let got = char_poly(&closed_loop(k.k1, k.k2, k.k3, v_r, w_r));
        prop_assert!(close(got, desired(zeta, wn), 1e-9), "{:?} vs {:?}", got, desired(zeta, wn));
    }

    #[test]
    fn guard_keeps_k2_finite_and_the_loop_frequency_bounded(
        v_r in -1e-3f64..1e-3, w_r in -1.0f64..1.0, wn in 0.5f64..5.0,
    ) {
        let v_min = 1e-3;
        let k = Gains::<f64>::pole_placement(0.7, wn).unwrap().at(v_r, w_r);
        prop_assert!(k.k2.is_finite());
        prop_assert!((k.k2 - (wn * wn - w_r * w_r) / v_min).abs() <= 1e-9 * k.k2.abs().max(1.0));
        prop_assert!(k.k2.abs() * v_r.abs() <= (wn * wn - w_r * w_r).abs() + 1e-12);
    }
}

#[test]
fn guard_handles_v_r_exactly_zero_and_denormal() {
    for v_r in [0.0, -0.0, 1e-300, -5e-324] {
        let k = Gains::<f64>::pole_placement(0.6, 2.0)
            .unwrap()
            .at(v_r, 0.02);
        assert!(k.k2.is_finite(), "k2 at v_r = {v_r:e}");
        assert_eq!(k.k2, (4.0 - 0.02 * 0.02) / 1e-3);
    }
    // Above the floor the formula is the paper's: 399.96 at the paper's v_r.
    let k = Gains::<f64>::pole_placement(0.6, 2.0)
        .unwrap()
        .at(0.01, 0.02);
    assert!((k.k2 - 399.96).abs() < 1e-9);
    assert!((k.k1 - 2.4).abs() < 1e-15 && k.k1 == k.k3);
}

#[test]
fn scheduled_gains_match_klancar_at_rest() {
    // ω_n = sqrt(ω_r² + g v_r²) → 0 when the reference stops: all gains 0.
    let k = Gains::scheduled(0.9, 85.0).unwrap().at(0.0, 0.0);
    assert_eq!((k.k1, k.k2, k.k3), (0.0, 0.0, 0.0));
}

#[test]
fn out_of_range_parameters_are_errors_naming_them() {
    let name = |e: Error| match e {
        Error::InvalidParameter { name, .. } => name,
        other => panic!("{other:?}"),
    };
    for zeta in [0.0, -0.1, 1.0001, f64::NAN, f64::INFINITY] {
        assert_eq!(name(Gains::pole_placement(zeta, 2.0).unwrap_err()), "zeta");
        assert_eq!(name(Gains::scheduled(zeta, 1.0).unwrap_err()), "zeta");
    }
    assert!(Gains::pole_placement(1.0, 2.0).is_ok(), "ζ = 1 is allowed");
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert_eq!(
            name(Gains::pole_placement(0.5, bad).unwrap_err()),
            "omega_n"
        );
        assert_eq!(name(Gains::scheduled(0.5, bad).unwrap_err()), "g");
        assert_eq!(
            name(Gains::pole_placement_with_guard(0.5, 1.0, bad).unwrap_err()),
            "v_min"
        );
        assert_eq!(name(Gains::explicit(bad, 1.0, 1.0).unwrap_err()), "k1");
        assert_eq!(name(Gains::explicit(1.0, bad, 1.0).unwrap_err()), "k2");
        assert_eq!(name(Gains::explicit(1.0, 1.0, bad).unwrap_err()), "k3");
    }
    let msg = Gains::<f64>::pole_placement(1.5, 2.0)
        .unwrap_err()
        .to_string();
    assert_eq!(msg, "zeta must be in (0, 1], got 1.5");
}
