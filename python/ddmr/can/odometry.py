"""Wheel odometry: the pose from the wheels' encoder positions.

The arithmetic is the core's (``ddmr_core::odometry``): each update takes
absolute wheel positions, so a lost or late encoder frame costs one arc's
shape, never accumulated travel; between updates the robot drives an exact
arc (chord ``Δs·sinc(Δθ/2)`` along ``θ + Δθ/2``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ddmr import _core
from ddmr._args import dtype_name, finite_array, finite_tuple
from ddmr._core import Odometry, Robot

__all__ = ["Odometry", "odometry_track"]


def odometry_track(
    robot: Robot,
    positions: ArrayLike,
    q0: Sequence[float] = (0.0, 0.0, 0.0),
    dtype: object = np.float64,
) -> NDArray[np.floating[Any]]:
    """Poses after each row of absolute wheel positions ``(right, left)`` in rev.

    Row 0 only sets the wheel origin, so ``out[0] == q0``.
    """
    d = dtype_name(dtype)
    p = np.ascontiguousarray(np.atleast_2d(finite_array("positions", positions, d)))
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"positions must have shape (n, 2), got {np.shape(positions)}")
    return _core.odometry_track(robot, finite_tuple("q0", q0, 3), p, d)
