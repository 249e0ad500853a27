"""The fixed-rate control step, mirroring ``Controller::step``.

Reference at t, tracking error, law, body-to-wheel conversion, saturation;
non-finite input or output is refused, in the core's order of checks.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ddmr._typing import BoolArray, FloatArray
from ddmr.errors import ParameterError
from ddmr.reference import kinematics, law, saturation, tracking, trajectory
from ddmr.reference.params import LawParams, RobotParams, TrajectoryParams, non_finite
from ddmr.reference.vectors import (
    BodySpeed,
    GainSet,
    KMatrix,
    Pose,
    RefPoint,
    TrackingError,
    WheelSpeeds,
)

__all__ = ["FAULTS", "Command", "decide", "fault_codes", "fault_error", "fault_message", "step"]

#: What ``Error::NonFinite`` names, in the order ``Controller::step`` checks;
#: fault code i + 1 stands for ``FAULTS[i]``.
FAULTS = ("measured pose", "time", "wheel-speed command")


class Command(NamedTuple):
    """What one control step decides, as ``controller::Command`` (the same
    names: the paper's symbols, as ``ddmr.SimResult``'s columns)."""

    q_ref: Pose
    u_ref: BodySpeed
    e: TrackingError
    u_cmd: BodySpeed
    wheel: WheelSpeeds
    saturated: BoolArray


def decide(
    robot: RobotParams,
    reference: RefPoint,
    law_: LawParams,
    q: Pose,
    k: GainSet | KMatrix | None = None,
) -> Command:
    """The arithmetic of one step, given the reference at t (and, for the
    linear and LTV laws, optionally their gains at t)."""
    e = tracking.tracking_error(reference.pose, q)
    u_cmd = law.command(law_, e, reference.v, reference.w, k)
    wheel, saturated = saturation.saturate(
        kinematics.body_to_wheels(robot, u_cmd), robot.max_wheel_speed
    )
    return Command(reference.pose, BodySpeed(reference.v, reference.w), e, u_cmd, wheel, saturated)


def fault_codes(q: Pose, t: FloatArray, wheels: WheelSpeeds) -> FloatArray:
    """0 where a step is accepted, else 1 + the index in :data:`FAULTS` of its first fault."""
    pose_ok = np.isfinite(q.x) & np.isfinite(q.y) & np.isfinite(q.theta)
    time_ok = np.isfinite(t)
    wheels_ok = np.isfinite(wheels.right) & np.isfinite(wheels.left)
    return np.where(~pose_ok, 1, np.where(~time_ok, 2, np.where(~wheels_ok, 3, 0)))


def fault_message(code: int) -> str:
    """The core's ``Display`` of ``Error::NonFinite`` for a fault code."""
    return f"{FAULTS[code - 1]} is not finite (NaN or infinite)"


def fault_error(code: int, row: int | None = None) -> ParameterError:
    """The ``ParameterError`` the binding raises for a fault code (at ``row`` of a batch)."""
    return non_finite(FAULTS[code - 1], row)


def step(
    robot: RobotParams, law_: LawParams, traj: TrajectoryParams, q: Pose, t: FloatArray
) -> tuple[Command, FloatArray]:
    """One control step per element of (q, t); returns the command and fault codes."""
    reference = trajectory.sample(traj, t)
    cmd = decide(robot, reference, law_, q)
    return cmd, fault_codes(q, t, cmd.wheel)
