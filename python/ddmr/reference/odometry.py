"""Wheel odometry, mirroring ``ddmr_core::odometry``: the pose from the two
wheels' absolute encoder positions (rev), one exact arc per update.

Between two updates the robot is taken to have driven an arc of constant v
and ω: the chord Δs·sinc(Δθ/2) along the mean heading θ + Δθ/2, the form of
the constant-speed reference trajectory.
"""

from __future__ import annotations

import numpy as np

from ddmr._typing import FloatArray
from ddmr.reference import kinematics, math
from ddmr.reference.params import RobotParams
from ddmr.reference.vectors import Pose

__all__ = ["arc_step", "track"]


def arc_step(robot: RobotParams, q: Pose, d_right: FloatArray, d_left: FloatArray) -> Pose:
    """The pose after the wheels turned by (Δφ_R, Δφ_L) rad from q.

    Δs_R = r·Δφ_R, Δs_L = r·Δφ_L, Δs = (Δs_R + Δs_L)·½, Δθ = (Δs_R − Δs_L)/(b·2),
    then x + (Δs·sinc(Δθ·½))·cos(θ + Δθ·½), likewise y with sin, θ + Δθ.
    """
    c = math.consts(q.theta)
    r = robot.wheel_radius
    b = robot.half_track
    ds_r = r * d_right
    ds_l = r * d_left
    ds = (ds_r + ds_l) * c.HALF
    dtheta = (ds_r - ds_l) / (b * c.TWO)
    half = dtheta * c.HALF
    chord = ds * math.sinc(half)
    mid = q.theta + half
    return Pose(q.x + chord * math.cos(mid), q.y + chord * math.sin(mid), q.theta + dtheta)


def track(
    robot: RobotParams, q0: Pose, positions: FloatArray
) -> tuple[list[Pose], tuple[int, str] | None]:
    """``Odometry::update`` for each row of absolute positions (rev; right, left).

    The first row only sets the origin; each later one advances by the arc
    from the previous row, with the difference taken in rev first (close
    positions subtract exactly), then converted to rad. Returns the pose
    after every accepted row and, if a row is refused, ``(row, what)``.
    """
    q = q0
    last = None
    out: list[Pose] = []
    for i, (right, left) in enumerate(positions):
        if not (np.isfinite(right) and np.isfinite(left)):
            return out, (i, "wheel position")
        if last is not None:
            r0, l0 = last
            nxt = arc_step(
                robot, q, kinematics.rev_to_rad(right - r0), kinematics.rev_to_rad(left - l0)
            )
            if not (np.isfinite(nxt.x) and np.isfinite(nxt.y) and np.isfinite(nxt.theta)):
                return out, (i, "odometry pose")
            q = nxt
        last = (right, left)
        out.append(q)
    return out, None
