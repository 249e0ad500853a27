"""A single row of plain numbers takes the binding's checked fast path
(``_core.*_one``); it must give the batch path's bits and refuse exactly
what the batch path refuses, with the same message and fields.

The batch path of the same call is the truth here, and the batch path is
itself checked bit for bit against the NumPy reference
(``tests/parity/test_parity_single_step.py``).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import ddmr
from ddmr import ParameterError

BURGER = ddmr.Robot.turtlebot3_burger()
DTYPES = st.sampled_from([np.float64, np.float32])

#: Anything a caller might pass as one number: ordinary values, values
#: beyond float32, non-finite ones, zero and negatives (for dt), small ints.
number = (
    st.floats(-1e3, 1e3)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.sampled_from([0.0, -0.0, 1e39, -1e39, 1e-50, 3.5e38])
    | st.integers(-(2**53), 2**53)
)


def row(n: int) -> st.SearchStrategy[object]:
    items = st.lists(number, min_size=n, max_size=n)
    return items | items.map(tuple) | items.map(lambda x: np.array(x, dtype=np.float64))


def outcome(f: Callable[..., np.ndarray], *args: object, **kwargs: object) -> tuple[str, object]:
    try:
        out = f(*args, **kwargs)
    except ParameterError as e:
        return ("error", (type(e), str(e), e.name, e.allowed, _nan_safe(e.value), e.row))
    return ("ok", (out.dtype, out.shape, out.tobytes()))


def _nan_safe(v: object) -> object:
    if isinstance(v, float) and math.isnan(v):
        return "nan"
    if isinstance(v, np.ndarray):
        return ("array", v.tobytes())
    return v


@given(row(3), number, number, number, DTYPES)
def test_unicycle_rk4(q, v, w, dt, dtype):
    fast = outcome(ddmr.unicycle_rk4, q, v, w, dt, dtype=dtype)
    # An array-like q and a 0-d v leave the fast path for the array one.
    slow = outcome(ddmr.unicycle_rk4, _slow_row(q), np.asarray(v), w, dt, dtype=dtype)
    assert fast == slow


def _slow_row(x: object) -> object:
    return _ArrayLike(np.asarray(x, dtype=np.float64))


class _ArrayLike:
    """An object NumPy turns into the same array, but not a list or ndarray."""

    def __init__(self, a: np.ndarray) -> None:
        self.a = a

    def __array__(self, dtype: object = None, copy: object = None) -> np.ndarray:
        return self.a if dtype is None else self.a.astype(dtype)


@given(row(3), row(3), DTYPES)
def test_tracking_error(q_ref, q, dtype):
    fast = outcome(ddmr.tracking_error, q_ref, q, dtype=dtype)
    slow = outcome(ddmr.tracking_error, _ArrayLike(np.asarray(q_ref, np.float64)), q, dtype=dtype)
    assert fast == slow


@given(row(2), DTYPES)
def test_body_and_wheel_speeds(x, dtype):
    for f in (ddmr.body_to_wheels, ddmr.wheels_to_body):
        fast = outcome(f, BURGER, x, dtype=dtype)
        slow = outcome(f, BURGER, _ArrayLike(np.asarray(x, np.float64)), dtype=dtype)
        assert fast == slow, f.__name__


def test_the_fast_path_is_taken_and_returns_a_row():
    out = ddmr.unicycle_rk4((0.0, 0.0, 0.0), 1.0, 0.0, 0.5)
    assert out.shape == (3,) and out.dtype == np.float64
    assert out.tolist() == [0.5, 0.0, 0.0]  # straight line: x = v·dt exactly
    w = ddmr.body_to_wheels(BURGER, [0.1, 0.0], dtype=np.float32)
    assert w.dtype == np.float32
    assert w.tolist() == [np.float32(0.1) / np.float32(BURGER.wheel_radius)] * 2


def test_bad_dt_is_refused_with_its_repr():
    for dt in (0, -1, 0.0, -0.5):
        with pytest.raises(ParameterError) as fast:
            ddmr.unicycle_rk4((0.0, 0.0, 0.0), 1.0, 0.0, dt)
        assert str(fast.value) == f"dt must be finite and > 0, got {dt!r}"
        assert (fast.value.name, fast.value.value) == ("dt", dt)
