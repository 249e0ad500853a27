"""The reference's scalar functions and constants, mirroring ``ddmr_core::math``.

Transcendentals (sin, cos, atan2) come from one of two backends:

- ``"libm"`` (the default): the extension's ``_core.libm_sin``,
  ``_core.libm_cos`` and ``_core.libm_atan2``, which are the pinned Rust
  ``libm`` crate the core calls. These three functions are the only part of
  the core the reference uses; everything else below is NumPy arithmetic.
  Porting musl's argument reduction and polynomials to NumPy would be a large
  second copy of code nobody reviews against the paper, and any slip in it
  would look like a parity failure of the controller. Calling the very same
  compiled functions makes the reference bit-exact while keeping it small.
- ``"platform"``: ``np.sin``, ``np.cos``, ``np.arctan2`` (glibc and NumPy's
  SIMD kernels). Their last bits differ from libm in a few percent of calls,
  so results agree only to a few ulps a step; the platform mode shows that the
  reference's arithmetic is right independently of which libm runs.

Select the backend with :func:`backend` (a context manager) or the ``math=``
argument of :func:`ddmr.reference.simulate`.

``sqrt``, ``floor``, ``ceil`` and ``abs`` are exact (or correctly rounded) in
IEEE 754, so NumPy's are bit-identical to libm's. ``sign`` and ``maximum``
are written out because NumPy's differ from the core's at 0 and NaN.

Constants are typed per dtype (:func:`consts`): with float32 arrays a Python
float would be converted anyway under NumPy 2's NEP 50, but an explicit
``np.float32`` cannot silently widen a computation to float64.
"""

from __future__ import annotations

import contextlib
import contextvars
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ddmr import _core
from ddmr._typing import DTypeName, FloatArray, Values

__all__ = [
    "BACKENDS",
    "Consts",
    "abs",
    "atan2",
    "backend",
    "ceil",
    "consts",
    "cos",
    "current_backend",
    "floor",
    "log",
    "maximum",
    "sign",
    "sin",
    "sinc",
    "sqrt",
]

_NAMES: dict[np.dtype[Any], DTypeName] = {
    np.dtype(np.float64): "float64",
    np.dtype(np.float32): "float32",
}


def dtype_name(dtype: object) -> DTypeName:
    """``'float64'`` or ``'float32'`` for an array's dtype; anything else is refused."""
    try:
        return _NAMES[np.dtype(dtype)]  # type: ignore[call-overload]
    except (KeyError, TypeError):
        raise TypeError(f"the reference computes in float64 or float32, got {dtype!r}") from None


@dataclass(frozen=True)
class Backend:
    """One implementation of the three transcendentals."""

    name: str
    sin: Callable[[ArrayLike], FloatArray]
    cos: Callable[[ArrayLike], FloatArray]
    atan2: Callable[[ArrayLike, ArrayLike], FloatArray]
    #: float64 only: the encoder noise's Box–Muller (``ddmr_core::encoder``);
    #: a backend built without one takes libm's.
    log: Callable[[ArrayLike], FloatArray] | None = None


def _libm_unary(fname: str) -> Callable[[ArrayLike], FloatArray]:
    def f(x: ArrayLike) -> FloatArray:
        a = np.asarray(x)
        try:
            name = _NAMES[a.dtype]
        except KeyError:
            name = dtype_name(a.dtype)  # raises the TypeError
        core: Callable[[FloatArray, DTypeName], FloatArray] = getattr(_core, fname)
        return core(a, name)

    f.__name__ = fname
    return f


def _libm_atan2(y_: ArrayLike, x_: ArrayLike) -> FloatArray:
    y, x = np.broadcast_arrays(np.asarray(y_), np.asarray(x_))
    if y.dtype != x.dtype:
        raise TypeError(f"atan2 arguments differ in dtype: {y.dtype} and {x.dtype}")
    d = dtype_name(y.dtype)
    return _core.libm_atan2(np.ascontiguousarray(y), np.ascontiguousarray(x), d)


def _libm_log(x: ArrayLike) -> FloatArray:
    a = np.asarray(x)
    if a.dtype != np.float64:
        raise TypeError(f"log is float64 only (the encoder noise), got {a.dtype}")
    return _core.libm_log(np.ascontiguousarray(a).reshape(-1)).reshape(a.shape)


BACKENDS = {
    "libm": Backend(
        "libm", _libm_unary("libm_sin"), _libm_unary("libm_cos"), _libm_atan2, _libm_log
    ),
    "platform": Backend("platform", np.sin, np.cos, np.arctan2, np.log),
}

_current: contextvars.ContextVar[Backend] = contextvars.ContextVar(
    "ddmr_reference_backend", default=BACKENDS["libm"]
)


def current_backend() -> str:
    """The name of the backend in force: ``'libm'`` or ``'platform'``."""
    return _current.get().name


@contextlib.contextmanager
def backend(name: str) -> Iterator[None]:
    """Evaluates sin/cos/atan2 with backend ``name`` inside the ``with`` block."""
    if name not in BACKENDS:
        raise ValueError(f"math backend must be one of {sorted(BACKENDS)}, got {name!r}")
    token = _current.set(BACKENDS[name])
    try:
        yield
    finally:
        _current.reset(token)


def sin(x: ArrayLike) -> FloatArray:
    """Sine from the backend in force (``math::sin``)."""
    return _current.get().sin(x)


def cos(x: ArrayLike) -> FloatArray:
    """Cosine from the backend in force (``math::cos``)."""
    return _current.get().cos(x)


def atan2(y: ArrayLike, x: ArrayLike) -> FloatArray:
    """Four-quadrant arctangent of y/x from the backend in force (``math::atan2``)."""
    return _current.get().atan2(y, x)


def log(x: ArrayLike) -> FloatArray:
    """Natural logarithm from the backend in force (libm's ``log``, float64)."""
    f = _current.get().log
    return (_libm_log if f is None else f)(x)


def sinc(a: FloatArray) -> FloatArray:
    """``math::sinc``: sin(a)/a with sinc(0) = 1 (the arc's chord factor, RAMSETE's e2 weight)."""
    c = consts(a)
    a = np.asarray(a)
    return np.where(a == c.ZERO, c.ONE, sin(a) / a)


def sqrt(x: ArrayLike) -> FloatArray:
    """Square root: correctly rounded in IEEE 754, so NumPy's equals libm's."""
    return np.sqrt(x)


def floor(x: ArrayLike) -> FloatArray:
    """Largest integer not above x (exact)."""
    return np.floor(x)


def ceil(x: ArrayLike) -> FloatArray:
    """Smallest integer not below x (exact)."""
    return np.ceil(x)


def abs(x: ArrayLike) -> FloatArray:
    """|x| by clearing the sign bit, like libm ``fabs`` (``abs(-0) = +0``)."""
    return np.abs(x)


def sign(x: FloatArray) -> FloatArray:
    """``math::sign``: 1, −1, or 0 for ±0 *and NaN* (``np.sign`` returns NaN for NaN)."""
    c = consts(x)
    return np.where(x > c.ZERO, c.ONE, np.where(x < c.ZERO, -c.ONE, c.ZERO))


def maximum(a: Values, b: Values) -> FloatArray:
    """``math::max``: ``b`` if ``b > a``, else ``a`` (so NaN in ``b`` is ignored)."""
    return np.where(b > a, b, a)


@dataclass(frozen=True)
class Consts:
    """The core's ``Real`` constants, rounded to one dtype.

    ``PI`` and ``TAU`` equal Rust's ``core::f64::consts`` / ``core::f32::consts``
    bit for bit (π rounded once to the type; 2π is exactly twice that).
    """

    ZERO: np.floating
    ONE: np.floating
    TWO: np.floating
    FOUR: np.floating
    SIX: np.floating
    HALF: np.floating
    PI: np.floating
    TAU: np.floating


def _make(t: type) -> Consts:
    return Consts(t(0.0), t(1.0), t(2.0), t(4.0), t(6.0), t(0.5), t(np.pi), t(2.0 * np.pi))


_CONSTS = {np.dtype(np.float64): _make(np.float64), np.dtype(np.float32): _make(np.float32)}


def consts(like: object) -> Consts:
    """The constants of the dtype of ``like`` (an array, a scalar or a dtype)."""
    d = like if isinstance(like, (type, str, np.dtype)) else getattr(like, "dtype", like)
    try:
        return _CONSTS[np.dtype(d)]  # type: ignore[call-overload]
    except (KeyError, TypeError):
        raise TypeError(f"the reference computes in float64 or float32, got {d}") from None
