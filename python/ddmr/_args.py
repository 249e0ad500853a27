"""Argument checks shared by the Python API.

Every public function checks its arguments here before anything reaches the
core, so that a bad value fails the same way wherever it is passed: a
``TypeError`` (wrong kind of object) or a :class:`~ddmr.errors.ParameterError`
(a ``ValueError``: right kind, out of range) whose message starts with the
argument's name and says what is allowed, and whose fields carry the name,
the range and the value. ``None`` never becomes NaN, strings are never
parsed as numbers, and a number too large for a float is a ``ValueError``,
not an ``OverflowError``.
"""

from __future__ import annotations

import math
import numbers
import warnings
from collections.abc import Sequence
from typing import Any, Literal, TypeVar, overload

import numpy as np

from ddmr import _core
from ddmr._typing import DTypeName, FloatArray
from ddmr.errors import ParameterError

DTYPES: dict[str, type[np.floating[Any]]] = {"float64": np.float64, "float32": np.float32}

#: The most control steps one run may take (``simulate``, ``run_batch`` and
#: the ``ddmr sweep`` / ``ddmr compare`` commands built on them). A run's
#: arrays are sized by ``duration/dt`` before it starts; this bound refuses
#: an absurd size (``duration=1e12``, ``dt=1e-15``) with a ``ValueError``
#: before anything is allocated. 50 million steps is 139 h at 100 Hz, and
#: about 7 GB of float64 samples for one ``simulate``; a size under the
#: bound that still does not fit in memory is a ``MemoryError``.
MAX_STEPS = 50_000_000


#: The spellings callers use most, looked up before asking the binding (which
#: asks NumPy, whose ``np.dtype(...).name`` costs microseconds, much of a
#: single-row call).
_DTYPE_NAMES: dict[object, DTypeName] = {
    np.float64: "float64",
    np.float32: "float32",
    "float64": "float64",
    "float32": "float32",
}


def dtype_name(dtype: object) -> DTypeName:
    """Normalises ``dtype`` (``np.float32``, ``"float32"``, ...) to its name.

    The binding's ``dtype_name`` decides (the one place a dtype is
    normalised, also behind every binding function's ``dtype``); the common
    spellings are looked up here first, without a call.
    """
    try:
        return _DTYPE_NAMES[dtype]
    except (KeyError, TypeError):  # another spelling, or unhashable
        pass
    name: DTypeName = _core.dtype_name(dtype)
    return name


def real(name: str, value: object) -> float:
    """``value`` as a float: an int or float (Python or NumPy), not a bool,
    string or None; may be NaN or infinite (see :func:`finite`)."""
    if type(value) is float:
        # The common case, without the ABC check below (a microsecond a
        # call: every entry point's duration, dt and gains come through here).
        return value
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__}")
    try:
        return float(value)
    except OverflowError:
        raise ParameterError(
            f"{name} must be finite (fit in a float), got {value!r}",
            name,
            "finite (fit in a float)",
            value,
        ) from None


def finite(name: str, value: object) -> float:
    """A finite float."""
    v = real(name, value)
    if not math.isfinite(v):
        raise ParameterError(f"{name} must be finite, got {value!r}", name, "finite", value)
    return v


def positive(name: str, value: object) -> float:
    """A finite float > 0."""
    v = real(name, value)
    if not (math.isfinite(v) and v > 0):
        raise ParameterError(
            f"{name} must be finite and > 0, got {value!r}", name, "finite and > 0", value
        )
    return v


def flag(name: str, value: object) -> bool:
    """A bool (Python or NumPy), not any object that happens to be truthy."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be a bool, got {type(value).__name__}")
    return bool(value)


@overload
def finite_tuple(name: str, value: object, n: Literal[2]) -> tuple[float, float]: ...
@overload
def finite_tuple(name: str, value: object, n: Literal[3]) -> tuple[float, float, float]: ...
@overload
def finite_tuple(name: str, value: object, n: int) -> tuple[float, ...]: ...
def finite_tuple(name: str, value: object, n: int) -> tuple[float, ...]:
    """A tuple of ``n`` finite floats (each a real number, as :func:`real`).

    Typed by ``n`` (a pair, a triple) so that the core's fixed-size
    parameters see the length the check guarantees.
    """

    def refused() -> ParameterError:
        allowed = f"a sequence of {n} finite numbers"
        return ParameterError(f"{name} must be {allowed}, got {value!r}", name, allowed, value)

    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        raise refused()
    items = list(value)
    try:
        floats = tuple(real(name, v) for v in items)
    except (TypeError, ValueError):
        raise refused() from None
    if len(floats) != n or not all(math.isfinite(v) for v in floats):
        raise refused()
    return floats


def finite_array(name: str, value: object, dtype: str) -> FloatArray:
    """``value`` as a contiguous array of ``dtype`` whose elements are all
    finite in that dtype (a float64 value beyond float32's range is refused
    in a float32 call rather than becoming inf)."""
    if value is None or isinstance(value, (str, bytes)):
        raise TypeError(f"{name} must be an array of real numbers, got {type(value).__name__}")
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as e:
        raise ParameterError(
            f"{name} must be an array of real numbers: {e}", name, "an array of real numbers", value
        ) from None
    if raw.dtype.kind not in "iuf":
        raise TypeError(f"{name} must be an array of real numbers, got dtype {raw.dtype}")
    with np.errstate(over="ignore", invalid="ignore"):
        a = np.ascontiguousarray(raw, dtype=DTYPES[dtype])
    finite = np.isfinite(a)
    if not finite.all():
        bad = float(a[~finite].flat[0])
        raise ParameterError(
            f"{name} must be finite (in {dtype}), got a NaN or infinite element",
            name,
            f"finite (in {dtype})",
            bad,
        )
    return a


#: An array of any numeric element type, returned as it came in.
_A = TypeVar("_A", bound="np.ndarray[Any, Any]")


def finite_result(names: str, a: _A) -> _A:
    """``a`` if every element is finite; else the inputs were finite but too
    large for the arithmetic, and the error names them."""
    if not np.all(np.isfinite(a)):
        raise ParameterError(
            f"{names} are too large: the result overflows to a non-finite value",
            names,
            "small enough for a finite result",
        )
    return a


def step_count(
    duration: object, dt: object, max_steps: int = MAX_STEPS
) -> tuple[float, float, int]:
    """Validated ``(duration, dt, round(duration/dt))``, 1 to ``max_steps`` steps."""
    duration, dt = positive("duration", duration), positive("dt", dt)
    ratio = duration / dt
    if not (math.isfinite(ratio) and 1 <= round(ratio) <= max_steps):
        allowed = f"between 1 and {max_steps} steps (MAX_STEPS)"
        raise ParameterError(
            f"duration/dt must give {allowed}, got {duration:g}/{dt:g} = {ratio:.6g}",
            "duration/dt",
            allowed,
            ratio,
        )
    return duration, dt, round(ratio)


def radians(name: str, value: object, stacklevel: int = 3) -> None:
    """A UserWarning when ``value``, an angle, looks like degrees.

    Every angle of the API is in radians; one beyond ±2π as a start heading
    or a phase is legal (it is the same direction) but far more often 45
    meant as degrees. Warn, don't fail: a wound-up heading is valid input.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        return  # the entry point's own check names it
    try:
        v = float(value)
    except OverflowError:  # an int beyond float: the entry point's check names it
        return
    if math.isfinite(v) and abs(v) > 2 * math.pi:
        warnings.warn(
            f"{name} = {value!r} rad is beyond ±2π: angles are in radians "
            f"(for degrees use math.radians({value!r}) = {math.radians(v):.6g})",
            UserWarning,
            stacklevel=stacklevel,
        )
