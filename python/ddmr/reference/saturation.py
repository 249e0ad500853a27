"""Curvature-keeping wheel-speed limits, mirroring ``saturation::saturate``.

Both wheels are scaled by one factor, limit/max(|θ̇_R|, |θ̇_L|), so the
ratio θ̇_R/θ̇_L, hence the curvature of the arc, is kept.
"""

from __future__ import annotations

import numpy as np

from ddmr._typing import BoolArray, Values
from ddmr.reference import math
from ddmr.reference.vectors import WheelSpeeds

__all__ = ["saturate"]


def saturate(wheels: WheelSpeeds, limit: Values | None) -> tuple[WheelSpeeds, BoolArray]:
    """m = max(|θ̇_R|, |θ̇_L|); if m > limit: s = limit/m, (θ̇_R·s, θ̇_L·s).

    Returns the wheel speeds and whether each was scaled. ``limit=None``
    means unlimited. In a batch, rows whose limit is +inf are unlimited too:
    ``m > inf`` is false for every m, NaN and inf included, which is exactly
    the core's ``None`` branch.
    """
    right, left = np.asarray(wheels.right), np.asarray(wheels.left)
    if limit is None:
        return WheelSpeeds(right, left), np.zeros(np.broadcast(right, left).shape, dtype=bool)
    m = math.maximum(math.abs(right), math.abs(left))
    active = m > limit
    s = limit / m
    return WheelSpeeds(np.where(active, right * s, right), np.where(active, left * s, left)), active
