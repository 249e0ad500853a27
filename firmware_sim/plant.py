"""The robot the two emulated axes move: its ground-truth pose.

The pose is integrated by the core's RK4 (:func:`ddmr.unicycle_rk4`) from
the wheels' actual speeds, converted by the core's kinematics. A
wheel-radius mismatch (the real wheels differ from what the controller
assumes) scales each wheel's speed at the ground.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

import ddmr
from ddmr.checks import finite_tuple

__all__ = ["GroundTruth"]


class GroundTruth:
    """The true pose of a differential-drive robot driven by wheel speeds."""

    def __init__(
        self,
        robot: ddmr.Robot,
        start: Sequence[float] = (0.0, 0.0, 0.0),
        radius_scale: Sequence[float] = (1.0, 1.0),
    ):
        self.robot = robot
        self.q = np.array(finite_tuple("start", start, 3), dtype=np.float64)
        sr, sl = finite_tuple("radius_scale", radius_scale, 2)
        if not (sr > 0 and sl > 0):
            raise ValueError(f"radius_scale must be two numbers > 0, got {radius_scale!r}")
        self.radius_scale = (sr, sl)
        self.distance = 0.0  #: path length driven (m)

    def advance(self, w_right: float, w_left: float, dt: float) -> None:
        """Drives ``dt`` seconds with the wheels at (θ̇_R, θ̇_L) rad/s, held."""
        if dt <= 0 or (w_right == 0.0 and w_left == 0.0):
            return
        sr, sl = self.radius_scale
        v, w = ddmr.wheels_to_body(self.robot, (w_right * sr, w_left * sl))
        self.q = ddmr.unicycle_rk4(self.q, v, w, dt)
        self.distance += abs(float(v)) * dt

    @property
    def pose(self) -> tuple[float, float, float]:
        x, y, th = (float(c) for c in self.q)
        return x, y, th

    def heading_wrapped(self) -> float:
        return math.remainder(float(self.q[2]), math.tau)
