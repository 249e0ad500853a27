"""Small matrix arithmetic in a stated order, mirroring ``ddmr_core::linalg``.

NumPy's ``@`` and ``np.linalg`` hand their sums to BLAS and LAPACK, whose
order (and use of FMA) depends on the build and the CPU. These loops run
element by element in the core's order, every product rounded before it
is added, so the LQR design below them gives the core's bits. float64 only,
as the core's design.
"""

from __future__ import annotations

import numpy as np

from ddmr._typing import FloatArray

__all__ = ["EXPM_TERMS", "expm", "mul", "solve"]

#: Taylor terms of :func:`expm` after scaling (the core's ``EXPM_TERMS``).
EXPM_TERMS = 18


def mul(a: FloatArray, b: FloatArray) -> FloatArray:
    """``linalg::mul``: c_ij = ((a_i0·b_0j + a_i1·b_1j) + a_i2·b_2j) + …"""
    rows, inner = a.shape
    cols = b.shape[1]
    c = np.zeros((rows, cols))
    if inner == 0:
        return c
    for i in range(rows):
        for j in range(cols):
            s = a[i, 0] * b[0, j]
            for k in range(1, inner):
                s = s + a[i, k] * b[k, j]
            c[i, j] = s
    return c


def solve(a: FloatArray, b: FloatArray) -> FloatArray | None:
    """``linalg::solve``: Gaussian elimination with partial pivoting, or None.

    The pivot is the first row of largest |a_ik| at or below k; then
    a_ij −= l·a_kj, b_ij −= l·b_kj with l = a_ik/a_kk; back substitution
    from the last row, subtracting a_ic·x_cj for c = i+1, … in turn.
    """
    a, b = a.astype(np.float64), b.astype(np.float64)
    n, m = b.shape
    for k in range(n):
        p = k
        for i in range(k + 1, n):
            if abs(a[i, k]) > abs(a[p, k]):
                p = i
        pivot = a[p, k]
        if not (np.isfinite(pivot) and pivot != 0.0):
            return None
        if p != k:
            a[[k, p]] = a[[p, k]]
            b[[k, p]] = b[[p, k]]
        for i in range(k + 1, n):
            l = a[i, k] / a[k, k]  # noqa: E741 (the multiplier's usual name)
            for j in range(k + 1, n):
                a[i, j] = a[i, j] - l * a[k, j]
            for j in range(m):
                b[i, j] = b[i, j] - l * b[k, j]
    x = np.zeros((n, m))
    for i in range(n - 1, -1, -1):
        for j in range(m):
            s = b[i, j]
            for c in range(i + 1, n):
                s = s - a[i, c] * x[c, j]
            x[i, j] = s / a[i, i]
    return x


def expm(x: FloatArray) -> FloatArray | None:
    """``linalg::expm``: scaling (halve until the ∞-norm is ≤ 1/2), Horner's
    Taylor polynomial S = (y·S)/k + I for k = 18 … 1, then s squarings; None
    if an entry is not finite."""
    n = x.shape[0]
    norm = np.float64(0.0)
    for i in range(n):
        row = np.float64(0.0)
        for j in range(n):
            e = x[i, j]
            if not np.isfinite(e):
                return None
            row = row + abs(e)
        if row > norm:
            norm = row
    squarings, f = 0, np.float64(1.0)
    while norm > 0.5:
        norm = norm * 0.5
        f = f * 0.5
        squarings += 1
    y = x * f
    eye = np.eye(n)
    s: FloatArray = eye
    for k in range(EXPM_TERMS, 0, -1):
        s = mul(y, s) / np.float64(k) + eye
    for _ in range(squarings):
        s = mul(s, s)
    return s
