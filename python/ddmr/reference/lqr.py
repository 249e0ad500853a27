"""The LTV law's LQR design, mirroring ``ddmr_core::lqr``.

Eq. (15) at (v_r, ω_r) (|v_r| < 1e-4 m/s linearised at +1e-4), discretised
over dt by a zero-order hold (``expm`` of [[A, B], [0, 0]]·dt), Bryson's
weights Q = diag(1/(q·q)), R = diag(1/(r·r)), the Riccati solution P by
doubling, and K = solve(X·B_d + R, X·A_d) with X = B_dᵀ·P; then the table
of K over the grid, node i at start + i·step (``start`` itself for i = 0).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from ddmr._typing import FloatArray
from ddmr.reference import dare
from ddmr.reference.linalg import expm, mul, solve
from ddmr.reference.params import finite, positive, refuse

__all__ = ["TABLE_CAPACITY", "V_FLOOR", "Lqr", "discretise", "error_model", "gain", "gain_table"]

V_FLOOR = 1e-4
TABLE_CAPACITY = 64


class Lqr(NamedTuple):
    """``lqr::Lqr``: the gain, the Riccati solution, the model, the solve's figures."""

    k: FloatArray
    p: FloatArray
    ad: FloatArray
    bd: FloatArray
    iterations: int
    change: float


def _weights(qelems: Sequence[float], relems: Sequence[float]) -> tuple[FloatArray, FloatArray]:
    """``Weights::checked`` then ``Weights::q_r``."""
    q = [positive("qelems", np.float64(x)) for x in qelems]
    r = [positive("relems", np.float64(x)) for x in relems]
    qm, rm = np.zeros((3, 3)), np.zeros((2, 2))
    for i in range(3):
        qm[i, i] = 1.0 / (q[i] * q[i])
    for i in range(2):
        rm[i, i] = 1.0 / (r[i] * r[i])
    return qm, rm


def error_model(v_r: float, w_r: float) -> tuple[FloatArray, FloatArray]:
    """``lqr::error_model``: (A, B) of eq. (15)."""
    v = V_FLOOR if abs(v_r) < V_FLOOR else v_r
    a = np.array([[0.0, w_r, 0.0], [-w_r, 0.0, v], [0.0, 0.0, 0.0]])
    b = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
    return a, b


def discretise(a: FloatArray, b: FloatArray, dt: float) -> tuple[FloatArray, FloatArray] | None:
    """``lqr::discretise``: (A_d, B_d) from expm of M·dt, entry by entry."""
    m = np.zeros((5, 5))
    m[:3, :3] = a * dt
    m[:3, 3:] = b * dt
    phi = expm(m)
    if phi is None or not np.all(np.isfinite(phi)):
        return None
    return phi[:3, :3].copy(), phi[:3, 3:].copy()


def _too_large(value: float) -> Exception:
    allowed = "such that the Riccati equation's solution is finite"
    return refuse("qelems, relems, dt", allowed, value)


def gain(
    v_r: float, w_r: float, qelems: Sequence[float], relems: Sequence[float], dt: float
) -> Lqr:
    """``lqr::gain``: the LQR design at (v_r, ω_r) for period dt.

    Overflow on extreme weights or dt is the refusal below (as in the core),
    not a NumPy warning.
    """
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        return _gain(v_r, w_r, qelems, relems, dt)


def _gain(
    v_r: float, w_r: float, qelems: Sequence[float], relems: Sequence[float], dt: float
) -> Lqr:
    v_r = float(finite("v_r", np.float64(v_r)))
    w_r = float(finite("w_r", np.float64(w_r)))
    dt = float(positive("dt", np.float64(dt)))
    q, r = _weights(qelems, relems)
    a, b = error_model(v_r, w_r)
    ab = discretise(a, b, dt)
    if ab is None:
        raise _too_large(dt)
    ad, bd = ab
    try:
        s = dare.solve(ad, bd, q, r)
    except ValueError as e:
        raise _too_large(getattr(e, "value", float("nan"))) from None
    x = mul(bd.T, s.p)
    k = solve(mul(x, bd) + r, mul(x, ad))
    if k is None or not np.all(np.isfinite(k)):
        raise _too_large(dt)
    return Lqr(k, s.p, ad, bd, s.iterations, s.change)


def _node(start: float, step: float, i: int) -> float:
    return start if i == 0 else start + float(i) * step


def gain_table(
    qelems: Sequence[float],
    relems: Sequence[float],
    dt: float,
    v: tuple[float, float, int],
    w: tuple[float, float, int],
) -> FloatArray:
    """``lqr::gain_table``'s gains: (v nodes · w nodes, 2, 3), row-major in v_r.

    The grid's own checks are the table's (``ddmr.reference.params``); this
    assumes a valid grid, as the parity test gives it.
    """
    (v0, dv, nv), (w0, dw, nw) = v, w
    if not 1 <= nv * nw <= TABLE_CAPACITY:
        raise refuse("nodes", f"at most {TABLE_CAPACITY} (v nodes × ω nodes)", nv * nw)
    k = np.zeros((nv * nw, 2, 3))
    for iv in range(nv):
        for iw in range(nw):
            k[iv * nw + iw] = gain(_node(v0, dv, iv), _node(w0, dw, iw), qelems, relems, dt).k
    return k
