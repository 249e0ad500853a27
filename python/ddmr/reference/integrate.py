"""Fixed-step classic RK4, mirroring ``integrate::rk4_step``.

The input is held over the step (zero-order hold), as a digital controller
applies it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

import numpy as np

from ddmr._typing import FloatArray, Values
from ddmr.reference import math

__all__ = ["rk4_step"]


#: A state: a named tuple of arrays (``Pose`` for the unicycle).
S = TypeVar("S", bound="tuple[Values, ...]")
#: The input held over the step (``BodySpeed``).
U = TypeVar("U")


def _plus_scaled(x: S, k: S, h: FloatArray) -> S:
    """x + k·h, elementwise (nalgebra's ``x + k * h`` for a vector k and scalar h)."""
    return type(x)(*(xi + ki * h for xi, ki in zip(x, k)))


def rk4_step(f: Callable[[S, U], S], x: S, u: U, h: FloatArray) -> S:
    """One RK4 step of ẋ = f(x, u) of length h with u held.

    k1 = f(x), k2 = f(x + k1·(h·½)), k3 = f(x + k2·(h·½)), k4 = f(x + k3·h),
    then x + (((k1 + k2·2) + k3·2) + k4)·(h/6), all elementwise.
    """
    c = math.consts(np.asarray(h))
    half = h * c.HALF
    sixth = h / c.SIX
    k1 = f(x, u)
    k2 = f(_plus_scaled(x, k1, half), u)
    k3 = f(_plus_scaled(x, k2, half), u)
    k4 = f(_plus_scaled(x, k3, h), u)
    return type(x)(
        *(xi + (a + b * c.TWO + d * c.TWO + e) * sixth for xi, a, b, d, e in zip(x, k1, k2, k3, k4))
    )
