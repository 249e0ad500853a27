"""The robot the two emulated axes move: its ground-truth pose.

The pose is integrated by the core's RK4 from the wheels' actual speeds,
converted by the core's kinematics (:class:`ddmr.emulation.GroundTruth`: the
same steps as :func:`ddmr.wheels_to_body` then :func:`ddmr.unicycle_rk4`, to
the bit). A wheel-radius mismatch (the real wheels differ from what the
controller assumes) scales each wheel's speed at the ground.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

import ddmr
from ddmr import emulation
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
        q = finite_tuple("start", start, 3)
        sr, sl = finite_tuple("radius_scale", radius_scale, 2)
        if not (sr > 0 and sl > 0):
            raise ValueError(f"radius_scale must be two numbers > 0, got {radius_scale!r}")
        self.radius_scale = (sr, sl)
        #: The core's plant holding the pose (advanced in place by
        #: :class:`ddmr.emulation.DriveTrain`).
        self.core = emulation.GroundTruth(robot, q, (sr, sl))

    def advance(self, w_right: float, w_left: float, dt: float) -> None:
        """Drives ``dt`` seconds with the wheels at (θ̇_R, θ̇_L) rad/s, held
        (nothing for ``dt <= 0`` or both wheels at rest)."""
        self.core.advance(w_right, w_left, dt)

    @property
    def distance(self) -> float:
        """Path length driven (m)."""
        return self.core.distance

    @property
    def q(self) -> np.ndarray:
        """The pose as a float64 array (a copy)."""
        return np.array(self.core.pose, dtype=np.float64)

    @property
    def pose(self) -> tuple[float, float, float]:
        return self.core.pose

    def heading_wrapped(self) -> float:
        return math.remainder(self.core.pose[2], math.tau)
