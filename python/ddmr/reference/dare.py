"""The discrete algebraic Riccati equation, mirroring ``ddmr_core::dare::solve``.

The structure-preserving doubling algorithm in the core's order: A₀ = A,
G₀ = B·solve(R, Bᵀ), H₀ = Q; each step W = G·H + I, V₁ = solve(W, A),
V₂ = solve(W, G), G' = G + (A·V₂)·Aᵀ, H' = H + (Aᵀ·H)·V₁, A' = A·V₁, until
Σ(H' − H)² ≤ tol²·Σ H'²; then P = (H' + H'ᵀ)·0.5.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ddmr._typing import FloatArray
from ddmr.reference import linalg
from ddmr.reference.linalg import mul
from ddmr.reference.params import refuse

__all__ = ["MAX_ITERATIONS", "TOLERANCE", "Solution", "solve"]

MAX_ITERATIONS = 64
TOLERANCE = 1e-10


class Solution(NamedTuple):
    """``dare::Solution``: P, the doubling steps taken, the last relative change."""

    p: FloatArray
    iterations: int
    change: float


def _positive_definite(m: FloatArray) -> bool:
    """Exactly symmetric, and every pivot of elimination without pivoting > 0."""
    n = m.shape[0]
    for i in range(n):
        for j in range(n):
            if m[i, j] != m[j, i]:
                return False
    a = m.astype(np.float64)
    for k in range(n):
        d = a[k, k]
        if not (np.isfinite(d) and d > 0.0):
            return False
        for i in range(k + 1, n):
            l = a[i, k] / d  # noqa: E741
            for j in range(k + 1, n):
                a[i, j] = a[i, j] - l * a[k, j]
    return True


def _frobenius2(x: FloatArray) -> np.float64:
    s = np.float64(0.0)
    for i in range(x.shape[0]):
        for j in range(x.shape[1]):
            s = s + x[i, j] * x[i, j]
    return s


def _unstabilisable(change: float) -> Exception:
    return refuse("A, B", "a stabilisable pair (the Riccati doubling did not converge)", change)


def solve(a: FloatArray, b: FloatArray, q: FloatArray, r: FloatArray) -> Solution:
    """``dare::solve``: the stabilising P of P = AᵀPA − AᵀPB(R + BᵀPB)⁻¹BᵀPA + Q."""
    a, b, q, r = (np.asarray(m, dtype=np.float64) for m in (a, b, q, r))
    for name, m in (("A", a), ("B", b)):
        bad = m[~np.isfinite(m)]
        if bad.size:
            raise refuse(name, "finite", bad[0])
    if not _positive_definite(q):
        raise refuse("Q", "symmetric positive definite", q[0, 0])
    if not _positive_definite(r):
        raise refuse("R", "symmetric positive definite", r[0, 0])
    rinv_bt = linalg.solve(r, b.T)
    if rinv_bt is None:
        raise _unstabilisable(float("nan"))
    n = a.shape[0]
    eye = np.eye(n)
    ak: FloatArray = a
    g: FloatArray = mul(b, rinv_bt)
    h: FloatArray = q
    tol2 = TOLERANCE * TOLERANCE
    change = float("nan")
    for iteration in range(1, MAX_ITERATIONS + 1):
        w = mul(g, h) + eye
        v1 = linalg.solve(w, ak)
        v2 = linalg.solve(w, g)
        if v1 is None or v2 is None:
            raise _unstabilisable(change)
        g1 = g + mul(mul(ak, v2), ak.T)
        h1 = h + mul(mul(ak.T, h), v1)
        ak = mul(ak, v1)
        d = _frobenius2(h1 - h)
        nrm = _frobenius2(h1)
        g, h = g1, h1
        if not (np.isfinite(d) and np.isfinite(nrm)):
            raise _unstabilisable(float("nan"))
        change = float(np.sqrt(d / nrm))
        if d <= tol2 * nrm:
            return Solution((h + h.T) * 0.5, iteration, change)
    raise _unstabilisable(change)
