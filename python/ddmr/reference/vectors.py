"""The core's small vectors as named tuples of arrays.

Each component is a NumPy array (or scalar) of one dtype, so one call works
on a single state or on a batch: every IEEE operation is elementwise and
exact per element, whatever the batch shape. Components are kept apart
(rather than in an ``(n, 3)`` array) so that formulas read like the paper
and no reduction over a row can creep in.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "BodySpeed",
    "GainSet",
    "Pose",
    "RefPoint",
    "TrackingError",
    "WheelSpeeds",
    "columns",
    "rows",
]


class Pose(NamedTuple):
    """q = (x, y, θ) in m, m, rad: the state of eq. (1)."""

    x: NDArray
    y: NDArray
    theta: NDArray


class BodySpeed(NamedTuple):
    """u = (v, ω) in m/s, rad/s: the input of eq. (9)."""

    v: NDArray
    w: NDArray


class WheelSpeeds(NamedTuple):
    """(θ̇_R, θ̇_L) in rad/s, right wheel first as in eq. (1)."""

    right: NDArray
    left: NDArray


class TrackingError(NamedTuple):
    """(e1, e2, e3): the reference in the robot frame, eq. (10)."""

    e1: NDArray
    e2: NDArray
    e3: NDArray


class GainSet(NamedTuple):
    """k1, k2, k3 of eq. (16) at one instant."""

    k1: NDArray
    k2: NDArray
    k3: NDArray


class RefPoint(NamedTuple):
    """The reference at one instant: pose, v_r and ω_r."""

    pose: Pose
    v: NDArray
    w: NDArray


def columns(a: NDArray, kind: type) -> tuple:
    """An ``(..., n)`` array as the named tuple ``kind`` of its last-axis columns."""
    return kind(*(a[..., i] for i in range(a.shape[-1])))


def rows(v: tuple) -> NDArray:
    """A named tuple of equal-shape arrays as one ``(..., n)`` array (a copy, no arithmetic)."""
    return np.stack(np.broadcast_arrays(*v), axis=-1)
