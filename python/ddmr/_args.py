"""Argument checks shared by the Python API.

The core validates every physical parameter itself; these helpers cover what
only the Python side sees (shapes, dtypes, tuples) and word their errors the
same way: the argument's name and its allowed range.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence

import numpy as np

DTYPES = {"float64": np.float64, "float32": np.float32}


def dtype_name(dtype: object) -> str:
    """Normalises ``dtype`` (``np.float32``, ``"float32"``, ...) to its name."""
    try:
        name = np.dtype(dtype).name  # type: ignore[call-overload]
    except TypeError:
        name = str(dtype)
    if name not in DTYPES:
        raise ValueError(f"dtype must be float64 or float32, got {dtype!r}")
    return name


def finite_tuple(name: str, value: Sequence[float], n: int) -> tuple[float, ...]:
    """A tuple of ``n`` finite floats."""
    message = f"{name} must be a sequence of {n} finite numbers, got {value!r}"
    try:
        items = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(message) from None
    if len(items) != n or not all(math.isfinite(v) for v in items):
        raise ValueError(message)
    return items


def positive(name: str, value: float) -> float:
    """A finite float > 0."""
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return v


def step_count(
    duration: float, dt: float, max_steps: int | None = None
) -> tuple[float, float, int]:
    """Validated ``(duration, dt, round(duration/dt))`` for a run of at least one step."""
    duration, dt = positive("duration", duration), positive("dt", dt)
    steps = round(duration / dt)
    if steps < 1 or (max_steps is not None and steps > max_steps):
        allowed = "at least 1" if max_steps is None else f"between 1 and {max_steps}"
        raise ValueError(
            f"duration/dt must give {allowed} steps, got {duration}/{dt} = {duration / dt:.6g}"
        )
    return duration, dt, steps


def radians(name: str, value: float, stacklevel: int = 3) -> float:
    """``value`` unchanged, with a UserWarning when it looks like degrees.

    Every angle of the API is in radians; one beyond ±2π as a start heading
    or a phase is legal (it is the same direction) but far more often 45
    meant as degrees. Warn, don't fail: a wound-up heading is valid input.
    """
    v = float(value)
    if math.isfinite(v) and abs(v) > 2 * math.pi:
        warnings.warn(
            f"{name} = {value!r} rad is beyond ±2π: angles are in radians "
            f"(for degrees use math.radians({value!r}) = {math.radians(v):.6g})",
            UserWarning,
            stacklevel=stacklevel,
        )
    return v
