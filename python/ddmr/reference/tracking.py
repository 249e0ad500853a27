"""The error model, eq. (10): the reference seen from the robot's frame.

Mirrors ``ddmr_core::tracking``.
"""

from __future__ import annotations

import numpy as np

from ddmr._typing import FloatArray, Values
from ddmr.reference import math
from ddmr.reference.vectors import Pose, TrackingError

__all__ = ["tracking_error", "wrap_angle"]


def wrap_angle(a: Values) -> FloatArray:
    """Wraps angles to (−π, π] with exact IEEE operations only (no atan2).

    An angle already in (−π, π] comes back bit for bit (the core's fast
    path); otherwise n = ceil((a − π)/2π), w = a − 2π·n, and the two last
    branches catch the rounding of 2π·n for large inputs. Non-finite → NaN.
    The branches are evaluated for every element and selected with
    ``np.where``, which changes no bits.
    """
    c = math.consts(a)
    a = np.asarray(a)
    in_range = (a > -c.PI) & (a <= c.PI)
    if in_range.all():  # the core's fast path, for the whole batch at once
        return a
    n = math.ceil((a - c.PI) / c.TAU)
    w = a - c.TAU * n
    w = np.where(w > c.PI, w - c.TAU, np.where(w <= -c.PI, w + c.TAU, w))
    return np.where(in_range, a, w)


def tracking_error(q_ref: Pose, q: Pose) -> TrackingError:
    """Eq. (10): e = R(θ)·(q_r − q), e3 wrapped to (−π, π].

    e1 = cos θ·Δx + sin θ·Δy (along the robot), e2 = cos θ·Δy − sin θ·Δx
    (to its left), e3 = wrap(θ_r − θ).
    """
    dx = q_ref.x - q.x
    dy = q_ref.y - q.y
    dth = q_ref.theta - q.theta
    c = math.cos(q.theta)
    s = math.sin(q.theta)
    return TrackingError(c * dx + s * dy, c * dy - s * dx, wrap_angle(dth))
