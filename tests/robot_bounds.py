"""Bounds on a converged run's error that follow from the robot alone (its
wheel limit, loop rate and encoder resolution), shared by the CAN tests and
the firmware-in-the-loop tests."""

from __future__ import annotations

import math

from ddmr.can.presets import preset
from ddmr.robotfile import RobotFile


def encoder_share(rf: RobotFile, duration: float) -> float:
    """How far the odometry can drift from the truth on the figure-eight (m).

    The encoders see each wheel to within one count, 2π·r/(cpr·gear) of
    ground, so the heading to within two counts over 2b, which along the
    path's length L displaces the position by at most L times that, plus the
    two counts themselves.
    """
    r, b = rf.robot.wheel_radius, rf.robot.half_track
    count = math.tau * r / (rf.encoder_cpr * rf.gear_ratio)
    traj = preset("figure-eight")
    dt = 1.0 / rf.rate
    length = sum(traj.sample(k * dt)[3] * dt for k in range(round(duration * rf.rate)))
    return length * (2 * count) / (2 * b) + 2 * count


def final_error_bound(rf: RobotFile, duration: float) -> float:
    """How close a converged run can end to the reference, from the robot alone:
    a loop at ``rate`` places the robot to within one period's travel at the
    wheel limit (the last command is held for a period), plus the encoders'
    share (:func:`encoder_share`)."""
    w_max = rf.robot.max_wheel_speed
    assert w_max is not None
    return w_max * rf.robot.wheel_radius / rf.rate + encoder_share(rf, duration)
