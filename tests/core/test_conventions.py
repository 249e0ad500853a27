"""Conventions: the full wheel separation beside the half-track, wheels by name, radians."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import ddmr
from ddmr.can.runner import RunConfig

SCHEDULED = ddmr.Gains.scheduled(0.9, 85.0)


def test_wheel_separation_is_twice_the_half_track() -> None:
    assert ddmr.Robot(0.033, wheel_separation=0.16) == ddmr.Robot(0.033, 0.08)
    assert ddmr.Robot(0.033, half_track=0.08, max_wheel_speed=5.0).wheel_separation == 0.16
    assert ddmr.Robot.turtlebot3_burger().wheel_separation == 0.16  # ROBOTIS: 160 mm track


def test_separation_gives_ros_diff_drive_kinematics() -> None:
    # ROS diff_drive_controller: ω = r·(θ̇_R − θ̇_L)/wheel_separation, v = r·(θ̇_R + θ̇_L)/2.
    r, sep = 0.05, 0.3
    robot = ddmr.Robot(r, wheel_separation=sep)
    right, left = ddmr.body_to_wheels(robot, (0.2, 0.7))
    assert r * (right - left) / sep == pytest.approx(0.7, rel=1e-14)
    assert r * (right + left) / 2 == pytest.approx(0.2, rel=1e-14)


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        ({"half_track": 0.08, "wheel_separation": 0.16}, TypeError, "not both"),
        ({}, TypeError, "needs half_track"),
        ({"wheel_separation": -0.16}, ValueError, "wheel_separation must be finite and > 0"),
        ({"wheel_separation": math.nan}, ValueError, "wheel_separation must be finite and > 0"),
    ],
)
def test_exactly_one_track_argument(kwargs: dict, exc: type, match: str) -> None:
    with pytest.raises(exc, match=match):
        ddmr.Robot(0.033, **kwargs)


def test_wheels_by_name_right_is_faster_turning_left() -> None:
    # Counter-clockwise circle: the right (outer) wheel drives faster.
    res = ddmr.simulate(
        ddmr.trajectories.circle(1.0, 0.1), ddmr.Gains.pole_placement(0.6, 2.0), q0=(1, 0, 1.5708)
    )
    np.testing.assert_array_equal(res.wheels.right, res.wheel[:, 0])
    np.testing.assert_array_equal(res.wheels.left, res.wheel[:, 1])
    right, left = res.wheels
    b, r = 0.08, 0.033
    assert right[-1] == pytest.approx((0.1 + b * 0.1) / r, rel=1e-3)
    assert left[-1] == pytest.approx((0.1 - b * 0.1) / r, rel=1e-3)


@pytest.mark.parametrize(
    "call",
    [
        lambda: ddmr.simulate(
            ddmr.trajectories.line(0.1), ddmr.Gains.pole_placement(0.6, 2.0), q0=(0, 0, 45)
        ),
        lambda: ddmr.trajectories.constant(0.1, 0.0, start=(0, 0, -90)),
        lambda: ddmr.trajectories.line(0.1, heading=180),
        lambda: ddmr.trajectories.circle(1.0, 0.1, phase=90),
        lambda: RunConfig(
            ddmr.trajectories.line(0.1), ddmr.Gains.scheduled(0.9, 85.0), start=(0, 0, 45)
        ),
    ],
)
def test_degrees_by_mistake_warn(call) -> None:
    with pytest.warns(UserWarning, match=r"beyond ±2π: angles are in radians"):
        call()


def test_radians_do_not_warn() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ddmr.simulate(
            ddmr.trajectories.circle(1.0, 0.1, phase=-math.pi),
            ddmr.Gains.pole_placement(0.6, 2.0),
            q0=(0, 0, 2 * math.pi),
            duration=0.1,
        )
