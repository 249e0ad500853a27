"""The core's building blocks one at a time, on single rows or batches.

Each function takes a single row (``q = (x, y, θ)``) or a batch (an
``(n, 3)`` array) and returns the same rank. Arithmetic runs in the Rust
core, in float64 unless ``dtype=np.float32`` is asked for (the firmware's
type).

A single row of plain numbers takes a shorter road: the binding's
``*_one`` functions check it (each value finite in the dtype, with the
messages and fields of the array path) and compute it with the same core
function, without the dozen small NumPy operations the array checks cost.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ddmr import _core
from ddmr._args import dtype_name, finite_array, finite_result
from ddmr._core import Robot
from ddmr._typing import FloatArray
from ddmr.errors import ParameterError

if TYPE_CHECKING:  # typing.TypeGuard is 3.10+; annotations are never evaluated
    from typing import TypeGuard

__all__ = ["body_to_wheels", "tracking_error", "unicycle_rk4", "wheels_to_body", "wrap_angle"]


#: Ints beyond 2**53 are not exact in float64; converting them to float32
#: through float64 would round twice, so they take the array path.
_EXACT_INT = 2**53


def _number(x: object) -> TypeGuard[float]:
    """A plain Python number the fast path converts to float64 exactly."""
    t = type(x)
    return t is float or (t is int and -_EXACT_INT <= x <= _EXACT_INT)  # type: ignore[operator]


def _row(x: object, n: int) -> TypeGuard[Sequence[float]]:
    """A single row of ``n`` values the fast path converts to float64 exactly:
    a tuple or list of plain numbers, or a ``(n,)`` float array."""
    if type(x) is tuple or type(x) is list:
        return len(x) == n and all(_number(v) for v in x)
    # float64 or float32 only: a longdouble would round twice on the way.
    return type(x) is np.ndarray and x.shape == (n,) and x.dtype.char in "fd"


def _rows(name: str, x: ArrayLike, cols: int, dtype: str) -> tuple[FloatArray, bool]:
    a = finite_array(name, x, dtype)
    single = a.ndim == 1
    a = np.ascontiguousarray(np.atleast_2d(a))
    if a.ndim != 2 or a.shape[1] != cols:
        allowed = f"shape ({cols},) or (n, {cols})"
        shape = np.shape(x)
        raise ParameterError(f"{name} must have {allowed}, got {shape}", name, allowed, shape)
    return a, single


def _robot(robot: object) -> Robot:
    if not isinstance(robot, Robot):
        raise TypeError(f"robot must be a ddmr.Robot, got {type(robot).__name__}")
    return robot


def _out(a: FloatArray, single: bool) -> FloatArray:
    return a[0] if single else a


def wrap_angle(a: ArrayLike, dtype: object = np.float64) -> FloatArray:
    """Wraps angles to (−π, π] with exact IEEE operations (no atan2)."""
    d = dtype_name(dtype)
    return _core.wrap_angle(finite_array("a", a, d), d)


def tracking_error(q_ref: ArrayLike, q: ArrayLike, dtype: object = np.float64) -> FloatArray:
    """Eq. (10): ``e = R(θ)·(q_ref − q)`` with ``e3`` wrapped to (−π, π]."""
    d = dtype_name(dtype)
    if _row(q_ref, 3) and _row(q, 3):
        return _core.tracking_error_one(q_ref, q, d)
    r, single = _rows("q_ref", q_ref, 3, d)
    c, _ = _rows("q", q, 3, d)
    if r.shape[0] != c.shape[0]:
        allowed = f"as many rows as q_ref ({r.shape[0]})"
        raise ParameterError(
            f"q_ref has {r.shape[0]} rows but q has {c.shape[0]}", "q", allowed, c.shape[0]
        )
    return _out(finite_result("q_ref, q", _core.tracking_error(r, c, d)), single)


def unicycle_rk4(
    q: ArrayLike, v: ArrayLike, w: ArrayLike, dt: ArrayLike, dtype: object = np.float64
) -> FloatArray:
    """One RK4 step of eq. (9) with ``(v, ω)`` held over ``dt``."""
    d = dtype_name(dtype)
    if _row(q, 3) and _number(v) and _number(w) and _number(dt):
        return _core.unicycle_rk4_one(q, v, w, dt, d)
    qa, single = _rows("q", q, 3, d)
    n = qa.shape[0]

    def column(name: str, x: ArrayLike) -> FloatArray:
        a = finite_array(name, x, d)
        try:
            return np.broadcast_to(a, n)
        except ValueError:
            allowed = f"a scalar or {n} elements"
            raise ParameterError(
                f"{name} must be {allowed}, got {a.shape}", name, allowed, a.shape
            ) from None

    u = np.ascontiguousarray(np.stack([column("v", v), column("w", w)], 1))
    dts = np.ascontiguousarray(column("dt", dt))
    if not np.all(dts > 0):
        raise ParameterError(f"dt must be finite and > 0, got {dt!r}", "dt", "finite and > 0", dt)
    return _out(finite_result("q, v, w, dt", _core.unicycle_rk4(qa, u, dts, d)), single)


def body_to_wheels(robot: Robot, u: ArrayLike, dtype: object = np.float64) -> FloatArray:
    """Eqs. (3), (7): wheel speeds ``(θ̇_R, θ̇_L)`` in rad/s for ``u = (v, ω)``."""
    d = dtype_name(dtype)
    if _row(u, 2) and isinstance(robot, Robot):
        return _core.body_to_wheels_one(robot, u, d)
    ua, single = _rows("u", u, 2, d)
    return _out(finite_result("u", _core.body_to_wheels(_robot(robot), ua, d)), single)


def wheels_to_body(robot: Robot, wheels: ArrayLike, dtype: object = np.float64) -> FloatArray:
    """Eqs. (4), (7): ``(v, ω)`` for wheel speeds ``(θ̇_R, θ̇_L)`` in rad/s."""
    d = dtype_name(dtype)
    if _row(wheels, 2) and isinstance(robot, Robot):
        return _core.wheels_to_body_one(robot, wheels, d)
    wa, single = _rows("wheels", wheels, 2, d)
    return _out(finite_result("wheels", _core.wheels_to_body(_robot(robot), wa, d)), single)
