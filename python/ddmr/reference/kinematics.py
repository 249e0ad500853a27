"""The DDMR kinematics, eq. (9), and the wheel/body conversions, eqs. (2)–(7).

Mirrors ``ddmr_core::kinematics``; each formula is written in the core's
operation order (see the Rust doc comments).
"""

from __future__ import annotations

from ddmr._typing import FloatArray, Values
from ddmr.reference import math
from ddmr.reference.params import RobotParams
from ddmr.reference.vectors import BodySpeed, Pose, WheelSpeeds

__all__ = ["body_to_wheels", "rad_to_rev", "rev_to_rad", "unicycle", "wheels_to_body"]


def body_to_wheels(robot: RobotParams, u: BodySpeed) -> WheelSpeeds:
    """Eqs. (3), (7): θ̇_R = (v + b·ω)/r, θ̇_L = (v − b·ω)/r, with b·ω computed once."""
    v, w = u
    b = robot.half_track
    r = robot.wheel_radius
    bw = b * w
    return WheelSpeeds((v + bw) / r, (v - bw) / r)


def wheels_to_body(robot: RobotParams, wheels: WheelSpeeds) -> BodySpeed:
    """Eqs. (7), (4): v = (v_R + v_L)·½, ω = (v_R − v_L)/(b·2), with v_R = r·θ̇_R."""
    c = math.consts(wheels.right)
    r = robot.wheel_radius
    b = robot.half_track
    v_r = r * wheels.right
    v_l = r * wheels.left
    return BodySpeed((v_r + v_l) * c.HALF, (v_r - v_l) / (b * c.TWO))


def rad_to_rev(x: Values) -> Values:
    """Radians (or rad/s) to revolutions (or rev/s): eq. (2)'s 1/(2π), as x/2π."""
    return x / math.consts(x).TAU


def rev_to_rad(x: FloatArray) -> FloatArray:
    """Revolutions to radians: x·2π."""
    return x * math.consts(x).TAU


def unicycle(q: Pose, u: BodySpeed) -> Pose:
    """Eq. (9), the unicycle: ẋ = v·cos θ, ẏ = v·sin θ, θ̇ = ω."""
    v, w = u
    theta = q.theta
    return Pose(v * math.cos(theta), v * math.sin(theta), w)
