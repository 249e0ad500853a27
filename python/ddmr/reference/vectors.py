"""The core's small vectors as named tuples of arrays.

Each component is a NumPy array (or scalar) of one dtype, so one call works
on a single state or on a batch: every IEEE operation is elementwise and
exact per element, whatever the batch shape. Components are kept apart
(rather than in an ``(n, 3)`` array) so that formulas read like the paper
and no reduction over a row can creep in.
"""

from __future__ import annotations

from typing import Any, NamedTuple, TypeVar

import numpy as np

from ddmr._typing import FloatArray, Values

__all__ = [
    "BodySpeed",
    "GainSet",
    "KMatrix",
    "Pose",
    "RefPoint",
    "TrackingError",
    "WheelSpeeds",
    "columns",
    "rows",
]


class Pose(NamedTuple):
    """q = (x, y, θ) in m, m, rad: the state of eq. (1)."""

    x: Values
    y: Values
    theta: Values


class BodySpeed(NamedTuple):
    """u = (v, ω) in m/s, rad/s: the input of eq. (9)."""

    v: FloatArray
    w: FloatArray


class WheelSpeeds(NamedTuple):
    """(θ̇_R, θ̇_L) in rad/s, right wheel first as in eq. (1)."""

    right: FloatArray
    left: FloatArray


class TrackingError(NamedTuple):
    """(e1, e2, e3): the reference in the robot frame, eq. (10)."""

    e1: FloatArray
    e2: FloatArray
    e3: FloatArray


class GainSet(NamedTuple):
    """k1, k2, k3 of eq. (16) at one instant."""

    k1: FloatArray
    k2: FloatArray
    k3: FloatArray


class RefPoint(NamedTuple):
    """The reference at one instant: pose, v_r and ω_r."""

    pose: Pose
    v: FloatArray
    w: FloatArray


#: A 2×3 gain matrix as rows of entries, ((K00, K01, K02), (K10, K11, K12)),
#: each entry an array (or a scalar) of the run's dtype.
KMatrix = tuple[
    tuple[Values, Values, Values],
    tuple[Values, Values, Values],
]

V = TypeVar("V", bound="tuple[Values, ...]")


def columns(a: FloatArray, kind: type[V]) -> V:
    """An ``(..., n)`` array as the named tuple ``kind`` of its last-axis columns."""
    return kind(*(a[..., i] for i in range(a.shape[-1])))


def rows(v: tuple[FloatArray | np.floating[Any], ...]) -> FloatArray:
    """A named tuple of equal-shape arrays as one ``(..., n)`` array (a copy, no arithmetic)."""
    return np.stack(np.broadcast_arrays(*v), axis=-1)
