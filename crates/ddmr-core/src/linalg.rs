//! Small fixed-size matrix arithmetic with a stated operation order.
//!
//! nalgebra's `*` and `lu()` are free to reorder sums (and do, by size and
//! target), which would leave the last bits of a product to the library
//! version and the CPU. The LQR design ([`crate::lqr`]) must give the same
//! gain table on a host and on a Cortex-M4F, and the NumPy reference
//! (`python/ddmr/reference/linalg.py`) must reproduce it bit for bit, so the
//! few operations it needs are written out here, each in one order: the
//! product, a linear solve by Gaussian elimination with partial pivoting
//! and the matrix exponential by scaling and squaring.
//!
//! They work in `f64` only: the design is solved once, not every tick, and
//! near v_r = 0 its Riccati equation is too ill-conditioned for `f32` (a
//! firmware in `f32` solves in `f64`, in software if need be, and casts the
//! table). No `mul_add`: every product is rounded before it is added.

use crate::math;
use nalgebra::SMatrix;

/// The product a·b, each entry summed from left to right:
/// c_ij = ((a_i0·b_0j + a_i1·b_1j) + a_i2·b_2j) + … (K ≥ 1).
pub fn mul<const R: usize, const K: usize, const C: usize>(
    a: &SMatrix<f64, R, K>,
    b: &SMatrix<f64, K, C>,
) -> SMatrix<f64, R, C> {
    let mut c = SMatrix::<f64, R, C>::zeros();
    if K == 0 {
        return c;
    }
    for i in 0..R {
        for j in 0..C {
            let mut s = a[(i, 0)] * b[(0, j)];
            for k in 1..K {
                s += a[(i, k)] * b[(k, j)];
            }
            c[(i, j)] = s;
        }
    }
    c
}

/// x with a·x = b, by Gaussian elimination with partial pivoting (as
/// LAPACK's `gesv`), or `None` if a pivot is zero or not finite.
///
/// Operation order: for each column k, the pivot row is the first row
/// i ≥ k of largest |a_ik| (a strictly larger one replaces it); rows k and
/// the pivot's swap in a and b; then for each row i > k, l = a_ik/a_kk and
/// a_ij = a_ij − l·a_kj (j > k), b_ij = b_ij − l·b_kj (every j). Back
/// substitution, from the last row up: s = b_ij, s = s − a_ic·x_cj for
/// c = i+1, i+2, … in turn, x_ij = s/a_ii.
pub fn solve<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
) -> Option<SMatrix<f64, N, M>> {
    let (mut a, mut b) = (*a, *b);
    for k in 0..N {
        let mut p = k;
        for i in k + 1..N {
            if math::abs(a[(i, k)]) > math::abs(a[(p, k)]) {
                p = i;
            }
        }
        let pivot = a[(p, k)];
        if !(pivot.is_finite() && pivot != 0.0) {
            return None;
        }
        if p != k {
            a.swap_rows(k, p);
            b.swap_rows(k, p);
        }
        for i in k + 1..N {
            let l = a[(i, k)] / a[(k, k)];
            for j in k + 1..N {
                a[(i, j)] -= l * a[(k, j)];
            }
            for j in 0..M {
                b[(i, j)] -= l * b[(k, j)];
            }
        }
    }
    let mut x = SMatrix::<f64, N, M>::zeros();
    for i in (0..N).rev() {
        for j in 0..M {
            let mut s = b[(i, j)];
            for c in i + 1..N {
                s -= a[(i, c)] * x[(c, j)];
            }
            x[(i, j)] = s / a[(i, i)];
        }
    }
    Some(x)
}

/// Taylor terms of [`expm`] after scaling: with ‖X‖∞ ≤ 1/2 the first
/// neglected term is below 0.5¹⁹/19! ≈ 2e-23 of the sum, far under an ulp.
pub const EXPM_TERMS: u32 = 18;

/// The matrix exponential e^x by scaling and squaring, or `None` if an
/// entry of x is not finite.
///
/// Operation order: n = max over rows of the row sums of |x_ij| (each
/// summed left to right); s = the number of halvings n = n·0.5 until
/// n ≤ 1/2; y = x·f with f = 0.5 multiplied by itself s times (exact; 1
/// when s = 0); the Taylor polynomial by Horner's rule, S = I, then for
/// k = [`EXPM_TERMS`] down to 1, S_ij = (y·S)_ij / k + I_ij; then S = S·S,
/// s times. Products as [`mul`].
pub fn expm<const N: usize>(x: &SMatrix<f64, N, N>) -> Option<SMatrix<f64, N, N>> {
    let mut norm = 0.0;
    for i in 0..N {
        let mut row = 0.0;
        for j in 0..N {
            let e = x[(i, j)];
            if !e.is_finite() {
                return None;
            }
            row += math::abs(e);
        }
        if row > norm {
            norm = row;
        }
    }
    let (mut squarings, mut f) = (0u32, 1.0);
    while norm > 0.5 {
        norm *= 0.5;
        f *= 0.5;
        squarings += 1;
    }
    let y = x.map(|e| e * f);
    let eye = SMatrix::<f64, N, N>::identity();
    let mut s = eye;
    for k in (1..=EXPM_TERMS).rev() {
        let k = f64::from(k);
        s = mul(&y, &s).zip_map(&eye, |t, i| t / k + i);
    }
    for _ in 0..squarings {
        s = mul(&s, &s);
    }
    Some(s)
}
