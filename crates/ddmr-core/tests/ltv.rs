//! The LTV law's gain table: nodes exact, bilinear between, edges held.

use ddmr_core::ltv::{Axis, GainTable, TABLE_CAPACITY};
use ddmr_core::{Error, Law, TrackingError};
use nalgebra::Matrix2x3;

fn m(x: f64) -> Matrix2x3<f64> {
    Matrix2x3::new(x, 2.0 * x, -x, 0.5 * x, x + 1.0, 3.0)
}

fn table() -> GainTable<f64> {
    // v nodes −0.5, 0, 0.5; ω nodes −1, 1; K = m(iv·10 + iw).
    let k: Vec<_> = (0..3)
        .flat_map(|iv| (0..2).map(move |iw| m(f64::from(iv * 10 + iw))))
        .collect();
    let v = Axis {
        start: -0.5,
        step: 0.5,
        n: 3,
    };
    let w = Axis {
        start: -1.0,
        step: 2.0,
        n: 2,
    };
    GainTable::new(v, w, &k).unwrap()
}

#[test]
fn nodes_return_their_gain_exactly() {
    let t = table();
    for iv in 0..3 {
        for iw in 0..2 {
            let v = -0.5 + 0.5 * f64::from(iv);
            let w = -1.0 + 2.0 * f64::from(iw);
            assert_eq!(t.at(v, w), m(f64::from(iv * 10 + iw)));
        }
    }
}

#[test]
fn between_nodes_is_bilinear_and_beyond_is_held() {
    let t = table();
    // Centre of the cell (iv 0..1, iw 0..1): the mean of its corners, m is affine.
    let want = m((0.0 + 1.0 + 10.0 + 11.0) / 4.0);
    assert!((t.at(-0.25, 0.0) - want).abs().max() < 1e-12);
    assert_eq!(t.at(-9.0, -9.0), m(0.0));
    assert_eq!(t.at(9.0, 9.0), m(21.0));
    assert_eq!(t.at(9.0, -9.0), m(20.0));
}

#[test]
fn the_law_is_feed_forward_plus_interpolated_k_times_e() {
    let law = Law::Ltv(table());
    let e = TrackingError::new(0.1, -0.2, 0.3);
    let u = law.command(&e, 0.0, 1.0);
    let ke = m(11.0) * e.as_vector();
    assert_eq!(u[0], 0.0 * libm::cos(0.3) + ke[0]);
    assert_eq!(u[1], 1.0 + ke[1]);
}

#[test]
fn malformed_tables_are_refused_by_name() {
    let name = |e: Error| match e {
        Error::InvalidParameter { name, .. } => name,
        Error::NonFinite { what } => what,
    };
    let one = Axis {
        start: 0.0,
        step: 1.0,
        n: 1,
    };
    let k = [m(1.0); TABLE_CAPACITY + 1];
    let big = Axis {
        start: 0.0,
        step: 1.0,
        n: TABLE_CAPACITY + 1,
    };
    assert_eq!(name(GainTable::new(big, one, &k).unwrap_err()), "nodes");
    assert_eq!(name(GainTable::new(one, one, &k[..2]).unwrap_err()), "K");
    let flat = Axis {
        start: 0.0,
        step: 0.0,
        n: 2,
    };
    assert_eq!(
        name(GainTable::new(flat, one, &k[..2]).unwrap_err()),
        "v_step"
    );
    let mut bad = [m(1.0)];
    bad[0][(1, 2)] = f64::NAN;
    assert_eq!(name(GainTable::new(one, one, &bad).unwrap_err()), "K");
    // A value fine in f64 but infinite in f32 is refused by the cast.
    let huge = [m(1e300)];
    let t = GainTable::new(one, one, &huge).unwrap();
    assert_eq!(name(t.cast::<f32>().unwrap_err()), "K");
}
