//! The discrete algebraic Riccati equation, by the structure-preserving
//! doubling algorithm.
//!
//! P = AᵀPA − AᵀPB(R + BᵀPB)⁻¹BᵀPA + Q, for the stabilising P ≥ 0, with
//! A (N×N), B (N×M), Q symmetric positive definite and R symmetric positive
//! definite. Q > 0 makes every mode observable in the cost, so a solution
//! exists exactly when (A, B) is stabilisable.
//!
//! Why doubling: the plain Riccati recursion P ← Q + AᵀPA − … converges
//! linearly, at the square of the closed loop's slowest pole, and the LTV
//! law's error model near v_r = 0 has a cross-track pole within 2e-5 of
//! the unit circle (at dt = 0.01 s): about a million steps. The doubling
//! algorithm (Chu, Fan, Lin and Wang, 2004; the solver of WPILib's
//! `frc::DARE`, which the LTV law is checked against) squares that rate
//! every step, so it converges in a few tens of steps for any stabilisable
//! pair, using only products and linear solves of N×N matrices (no
//! eigenvectors), which keeps it allocation-free and its bits reproducible
//! by the NumPy reference (`python/ddmr/reference/dare.py`). Once Aₖ has
//! decayed, Hₖ stops changing, so the stopping test is reached rather than
//! hovering at rounding level.

use crate::error::Error;
use crate::linalg::{mul, solve as lin_solve};
use crate::math;
use nalgebra::SMatrix;

/// The doubling steps allowed before the pair is declared not
/// stabilisable. A closed-loop pole at 1 − δ needs about log2(40/δ) steps,
/// so 64 covers δ down to 1e-17, below what f64 resolves.
pub const MAX_ITERATIONS: u32 = 64;

/// The stopping test's relative change, ‖Hₖ₊₁ − Hₖ‖_F ≤ tol·‖Hₖ₊₁‖_F
/// (WPILib's). The doubling converges quadratically, so the step that
/// passes it leaves an error near tol², below rounding.
pub const TOLERANCE: f64 = 1e-10;

/// A solved Riccati equation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solution<const N: usize> {
    /// The stabilising solution P (symmetric).
    pub p: SMatrix<f64, N, N>,
    /// The doubling steps taken (≥ 1).
    pub iterations: u32,
    /// The last step's relative change ‖Hₖ₊₁ − Hₖ‖_F / ‖Hₖ₊₁‖_F.
    pub change: f64,
}

/// Whether m is symmetric (exactly) and positive definite: every pivot of
/// Gaussian elimination without pivoting is finite and > 0.
///
/// Operation order: d = a_kk; l = a_ik/d; a_ij = a_ij − l·a_kj (i, j > k).
fn positive_definite<const N: usize>(m: &SMatrix<f64, N, N>) -> bool {
    for i in 0..N {
        for j in 0..N {
            if m[(i, j)] != m[(j, i)] {
                return false;
            }
        }
    }
    let mut a = *m;
    for k in 0..N {
        let d = a[(k, k)];
        if !(d.is_finite() && d > 0.0) {
            return false;
        }
        for i in k + 1..N {
            let l = a[(i, k)] / d;
            for j in k + 1..N {
                a[(i, j)] -= l * a[(k, j)];
            }
        }
    }
    true
}

/// Σ x_ij², row by row, left to right.
fn frobenius2<const N: usize>(x: &SMatrix<f64, N, N>) -> f64 {
    let mut s = 0.0;
    for i in 0..N {
        for j in 0..N {
            s += x[(i, j)] * x[(i, j)];
        }
    }
    s
}

/// Solves P = AᵀPA − AᵀPB(R + BᵀPB)⁻¹BᵀPA + Q.
///
/// Operation order (products and solves as [`crate::linalg`]):
/// A₀ = A, G₀ = B·(R⁻¹Bᵀ) with R⁻¹Bᵀ = solve(R, Bᵀ), H₀ = Q; each step
/// W = G·H + I (entry by entry), V₁ = solve(W, A), V₂ = solve(W, G),
/// G' = G + (A·V₂)·Aᵀ, H' = H + (Aᵀ·H)·V₁, A' = A·V₁; stop when
/// d ≤ tol²·h with d = Σ(H' − H)²_ij and h = Σ H'²_ij (row by row), and
/// then change = sqrt(d/h) and P_ij = (H'_ij + H'_ji)·0.5.
///
/// Errors: an entry of A or B not finite; Q or R not symmetric positive
/// definite; no convergence within [`MAX_ITERATIONS`] steps or a singular
/// step (the pair (A, B) is not stabilisable, or the numbers overflow).
pub fn solve<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    q: &SMatrix<f64, N, N>,
    r: &SMatrix<f64, M, M>,
) -> Result<Solution<N>, Error> {
    if let Some(x) = a.iter().find(|x| !x.is_finite()) {
        return Err(Error::invalid("A", "finite", *x));
    }
    if let Some(x) = b.iter().find(|x| !x.is_finite()) {
        return Err(Error::invalid("B", "finite", *x));
    }
    if !positive_definite(q) {
        return Err(Error::invalid(
            "Q",
            "symmetric positive definite",
            q[(0, 0)],
        ));
    }
    if !positive_definite(r) {
        return Err(Error::invalid(
            "R",
            "symmetric positive definite",
            r[(0, 0)],
        ));
    }
    let unstabilisable = |change: f64| {
        Error::invalid(
            "A, B",
            "a stabilisable pair (the Riccati doubling did not converge)",
            change,
        )
    };
    let rinv_bt = lin_solve(r, &b.transpose()).ok_or(unstabilisable(f64::NAN))?;
    let eye = SMatrix::<f64, N, N>::identity();
    let (mut ak, mut g, mut h) = (*a, mul(b, &rinv_bt), *q);
    let tol2 = TOLERANCE * TOLERANCE;
    let mut change = f64::NAN;
    for iteration in 1..=MAX_ITERATIONS {
        let w = mul(&g, &h).zip_map(&eye, |x, i| x + i);
        let v1 = lin_solve(&w, &ak).ok_or(unstabilisable(change))?;
        let v2 = lin_solve(&w, &g).ok_or(unstabilisable(change))?;
        let g1 = g.zip_map(&mul(&mul(&ak, &v2), &ak.transpose()), |x, y| x + y);
        let h1 = h.zip_map(&mul(&mul(&ak.transpose(), &h), &v1), |x, y| x + y);
        ak = mul(&ak, &v1);
        let d = frobenius2(&h1.zip_map(&h, |x, y| x - y));
        let n = frobenius2(&h1);
        (g, h) = (g1, h1);
        if !(d.is_finite() && n.is_finite()) {
            return Err(unstabilisable(f64::NAN));
        }
        change = math::sqrt(d / n);
        if d <= tol2 * n {
            let p = SMatrix::<f64, N, N>::from_fn(|i, j| (h[(i, j)] + h[(j, i)]) * 0.5);
            return Ok(Solution {
                p,
                iterations: iteration,
                change,
            });
        }
    }
    Err(unstabilisable(change))
}
