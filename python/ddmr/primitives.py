"""The core's building blocks one at a time, on single rows or batches.

Each function takes a single row (``q = (x, y, θ)``) or a batch (an
``(n, 3)`` array) and returns the same rank. Arithmetic runs in the Rust
core, in float64 unless ``dtype=np.float32`` is asked for (the firmware's
type).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ddmr import _core
from ddmr._args import DTYPES, dtype_name
from ddmr._core import Robot

__all__ = ["body_to_wheels", "tracking_error", "unicycle_rk4", "wheels_to_body", "wrap_angle"]


def _rows(name: str, x: ArrayLike, cols: int, dtype: str) -> tuple[NDArray, bool]:
    a = np.asarray(x, dtype=DTYPES[dtype])
    single = a.ndim == 1
    a = np.ascontiguousarray(np.atleast_2d(a))
    if a.ndim != 2 or a.shape[1] != cols:
        raise ValueError(f"{name} must have shape ({cols},) or (n, {cols}), got {np.shape(x)}")
    return a, single


def _out(a: NDArray, single: bool) -> NDArray:
    return a[0] if single else a


def wrap_angle(a: ArrayLike, dtype: object = np.float64) -> NDArray:
    """Wraps angles to (−π, π] with exact IEEE operations (no atan2)."""
    d = dtype_name(dtype)
    arr = np.ascontiguousarray(a, dtype=DTYPES[d])
    return _core.wrap_angle(arr, d)


def tracking_error(q_ref: ArrayLike, q: ArrayLike, dtype: object = np.float64) -> NDArray:
    """Eq. (10): ``e = R(θ)·(q_ref − q)`` with ``e3`` wrapped to (−π, π]."""
    d = dtype_name(dtype)
    r, single = _rows("q_ref", q_ref, 3, d)
    c, _ = _rows("q", q, 3, d)
    return _out(_core.tracking_error(r, c, d), single)


def unicycle_rk4(
    q: ArrayLike, v: ArrayLike, w: ArrayLike, dt: ArrayLike, dtype: object = np.float64
) -> NDArray:
    """One RK4 step of eq. (9) with ``(v, ω)`` held over ``dt``."""
    d = dtype_name(dtype)
    qa, single = _rows("q", q, 3, d)
    n = qa.shape[0]
    ft = DTYPES[d]
    u = np.ascontiguousarray(
        np.stack([np.broadcast_to(np.asarray(v, ft), n), np.broadcast_to(np.asarray(w, ft), n)], 1)
    )
    dts = np.ascontiguousarray(np.broadcast_to(np.asarray(dt, ft), n))
    if not np.all(np.isfinite(dts) & (dts > 0)):
        raise ValueError(f"dt must be finite and > 0, got {dt!r}")
    return _out(_core.unicycle_rk4(qa, u, dts, d), single)


def body_to_wheels(robot: Robot, u: ArrayLike, dtype: object = np.float64) -> NDArray:
    """Eqs. (3), (7): wheel speeds ``(θ̇_R, θ̇_L)`` in rad/s for ``u = (v, ω)``."""
    d = dtype_name(dtype)
    ua, single = _rows("u", u, 2, d)
    return _out(_core.body_to_wheels(robot, ua, d), single)


def wheels_to_body(robot: Robot, wheels: ArrayLike, dtype: object = np.float64) -> NDArray:
    """Eqs. (4), (7): ``(v, ω)`` for wheel speeds ``(θ̇_R, θ̇_L)`` in rad/s."""
    d = dtype_name(dtype)
    wa, single = _rows("wheels", wheels, 2, d)
    return _out(_core.wheels_to_body(robot, wa, d), single)
