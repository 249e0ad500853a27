//! The LTV unicycle law's design: LQR gains of the error model, and the
//! table of them the law interpolates ([`crate::ltv::GainTable`]).
//!
//! At reference speeds (v_r, ω_r) the error model eq. (15) is
//! ė = A·e + B·u with A = [[0, ω_r, 0], [−ω_r, 0, v_r], [0, 0, 0]] and
//! B = [[1, 0], [0, 0], [0, 1]]. It is discretised over the control period
//! dt by a zero-order hold, [[A_d, B_d], [0, I]] = exp([[A, B], [0, 0]]·dt),
//! weighted by Bryson's rule, Q = diag(1/q_i²) and R = diag(1/r_i²) from
//! the largest wanted errors q (m, m, rad) and efforts r (m/s, rad/s), and
//! its discrete Riccati equation ([`crate::dare`]) gives
//! K = (B_dᵀPB_d + R)⁻¹B_dᵀPA_d, as WPILib's `LTVUnicycleController`
//! computes it. As WPILib does, |v_r| < [`V_FLOOR`] is linearised at
//! +[`V_FLOOR`]: at v_r = 0 the cross-track error is not controllable and
//! the equation has no stabilising solution.
//!
//! Everything here runs in `f64` without allocating, so a firmware can
//! build its own table at start-up (and [`crate::ltv::GainTable::cast`] it
//! to `f32`); the NumPy reference (`python/ddmr/reference/lqr.py`) builds
//! the same table bit for bit.

use crate::dare;
use crate::error::{finite, positive, Error};
use crate::linalg::{expm, mul, solve};
use crate::ltv::{Axis, GainTable, TABLE_CAPACITY};
use crate::math;
use nalgebra::{Matrix2, Matrix2x3, Matrix3, Matrix3x2, SMatrix};

/// The smallest |v_r| the error model is linearised at (m/s); slower
/// references use +`V_FLOOR`, as WPILib's `LTVUnicycleController`.
pub const V_FLOOR: f64 = 1e-4;

/// WPILib's default largest wanted errors: x, y (m), heading (rad).
pub const WPILIB_QELEMS: [f64; 3] = [0.0625, 0.125, 2.0];
/// WPILib's default largest wanted efforts: v (m/s), ω (rad/s).
pub const WPILIB_RELEMS: [f64; 2] = [1.0, 2.0];

/// Bryson's-rule weights: the largest wanted error of each state and
/// effort of each input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weights {
    /// Largest wanted errors e1, e2 (m), e3 (rad); each finite and > 0.
    pub qelems: [f64; 3],
    /// Largest wanted efforts v (m/s), ω (rad/s); each finite and > 0.
    pub relems: [f64; 2],
}

impl Weights {
    /// WPILib's defaults ([`WPILIB_QELEMS`], [`WPILIB_RELEMS`]).
    pub const WPILIB: Weights = Weights {
        qelems: WPILIB_QELEMS,
        relems: WPILIB_RELEMS,
    };

    fn checked(&self) -> Result<(), Error> {
        for q in self.qelems {
            positive("qelems", q)?;
        }
        for r in self.relems {
            positive("relems", r)?;
        }
        Ok(())
    }

    /// Q = diag(1/(q_i·q_i)) and R = diag(1/(r_i·r_i)).
    pub fn q_r(&self) -> (Matrix3<f64>, Matrix2<f64>) {
        let [q0, q1, q2] = self.qelems.map(|q| 1.0 / (q * q));
        let [r0, r1] = self.relems.map(|r| 1.0 / (r * r));
        (
            Matrix3::from_diagonal(&[q0, q1, q2].into()),
            Matrix2::from_diagonal(&[r0, r1].into()),
        )
    }
}

/// The error model eq. (15) at (v_r, ω_r): (A, B), with v_r replaced by
/// +[`V_FLOOR`] where |v_r| < [`V_FLOOR`].
pub fn error_model(v_r: f64, w_r: f64) -> (Matrix3<f64>, Matrix3x2<f64>) {
    let v = if math::abs(v_r) < V_FLOOR {
        V_FLOOR
    } else {
        v_r
    };
    #[rustfmt::skip]
    let a = Matrix3::new(
        0.0, w_r, 0.0,
        -w_r, 0.0, v,
        0.0, 0.0, 0.0,
    );
    #[rustfmt::skip]
    let b = Matrix3x2::new(
        1.0, 0.0,
        0.0, 0.0,
        0.0, 1.0,
    );
    (a, b)
}

/// The zero-order-hold discretisation over `dt`: (A_d, B_d) from
/// exp(M·dt), M = [[A, B], [0, 0]], each entry of M multiplied by dt and
/// the exponential as [`crate::linalg::expm`]; `None` if it is not finite.
pub fn discretise(
    a: &Matrix3<f64>,
    b: &Matrix3x2<f64>,
    dt: f64,
) -> Option<(Matrix3<f64>, Matrix3x2<f64>)> {
    let m = SMatrix::<f64, 5, 5>::from_fn(|i, j| match (i, j) {
        (0..=2, 0..=2) => a[(i, j)] * dt,
        (0..=2, _) => b[(i, j - 3)] * dt,
        _ => 0.0,
    });
    let phi = expm(&m)?;
    if phi.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let ad = Matrix3::from_fn(|i, j| phi[(i, j)]);
    let bd = Matrix3x2::from_fn(|i, j| phi[(i, j + 3)]);
    Some((ad, bd))
}

/// One LQR design: the gain and the Riccati solution behind it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lqr {
    /// K (rows v, ω; columns e1, e2, e3), as the law uses it.
    pub k: Matrix2x3<f64>,
    /// The discrete Riccati equation's stabilising solution.
    pub p: Matrix3<f64>,
    /// The discretised model the gain is for.
    pub ad: Matrix3<f64>,
    /// The discretised input matrix.
    pub bd: Matrix3x2<f64>,
    /// Doubling steps the Riccati solve took.
    pub iterations: u32,
    /// Its last relative change (see [`dare::Solution::change`]).
    pub change: f64,
}

/// The LQR gain of eq. (15) at (v_r, ω_r), discretised over `dt`.
///
/// Operation order: [`error_model`], [`discretise`], [`Weights::q_r`],
/// [`dare::solve`]; then with X = B_dᵀ·P, K = solve(X·B_d + R, X·A_d)
/// (the sum entry by entry; products and solve as [`crate::linalg`]).
///
/// Errors: v_r, ω_r not finite; dt not finite and > 0; a weight not finite
/// and > 0; the discretisation or the Riccati solve overflowing (an
/// extreme dt or weights), named as "qelems, relems, dt".
pub fn gain(v_r: f64, w_r: f64, weights: &Weights, dt: f64) -> Result<Lqr, Error> {
    finite("v_r", v_r)?;
    finite("w_r", w_r)?;
    positive("dt", dt)?;
    weights.checked()?;
    let too_large = |value: f64| {
        Error::invalid(
            "qelems, relems, dt",
            "such that the Riccati equation's solution is finite",
            value,
        )
    };
    let (a, b) = error_model(v_r, w_r);
    let (ad, bd) = discretise(&a, &b, dt).ok_or(too_large(dt))?;
    let (q, r) = weights.q_r();
    let s = dare::solve(&ad, &bd, &q, &r).map_err(|e| match e {
        Error::InvalidParameter { value, .. } => too_large(value),
        e => e,
    })?;
    let x = mul(&bd.transpose(), &s.p);
    let lhs = mul(&x, &bd).zip_map(&r, |a, b| a + b);
    let k = solve(&lhs, &mul(&x, &ad)).ok_or(too_large(dt))?;
    if k.iter().any(|x| !x.is_finite()) {
        return Err(too_large(dt));
    }
    Ok(Lqr {
        k,
        p: s.p,
        ad,
        bd,
        iterations: s.iterations,
        change: s.change,
    })
}

/// Node i of an axis: `start` for i = 0, else start + i·step.
fn node(axis: &Axis<f64>, i: usize) -> f64 {
    if i == 0 {
        axis.start
    } else {
        axis.start + (i as f64) * axis.step
    }
}

/// The LTV law's table: [`gain`] at every node of the grid `v` × `w`
/// (row-major in v_r, at most [`TABLE_CAPACITY`] nodes), for period `dt`,
/// which the table keeps ([`GainTable::dt`]).
///
/// Errors: as [`GainTable::new`] for the grid, as [`gain`] for a node.
pub fn gain_table(
    weights: &Weights,
    dt: f64,
    v: Axis<f64>,
    w: Axis<f64>,
) -> Result<GainTable<f64>, Error> {
    let n = v.n * w.n;
    if n == 0 || n > TABLE_CAPACITY {
        // The table's own checks name the bad axis or count.
        return GainTable::new(v, w, &[]);
    }
    // The grid first (and dt, weights): a bad step fails before any solve.
    positive("dt", dt)?;
    weights.checked()?;
    GainTable::new(v, w, &[Matrix2x3::zeros(); TABLE_CAPACITY][..n])?;
    let mut k = [Matrix2x3::zeros(); TABLE_CAPACITY];
    for iv in 0..v.n {
        for iw in 0..w.n {
            k[iv * w.n + iw] = gain(node(&v, iv), node(&w, iw), weights, dt)?.k;
        }
    }
    GainTable::new(v, w, &k[..n])?.with_dt(dt)
}
