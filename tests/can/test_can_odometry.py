"""Wheel odometry (the core's exact arcs) against a NumPy reference.

The reference repeats the core's operation order in NumPy arithmetic and
calls only the core's libm sin/cos (``docs/parity.md``'s route), so the two
must agree bit for bit, in float64 and float32.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ddmr import Robot, _core
from ddmr.can.odometry import Odometry, odometry_track

ROBOT = Robot.turtlebot3_burger()


def reference(robot: Robot, positions: np.ndarray, q0, dtype) -> np.ndarray:
    """NumPy odometry in the core's order (see ddmr_core::odometry::arc_step)."""
    t = np.dtype(dtype).type
    name = np.dtype(dtype).name
    r, b = t(robot.wheel_radius), t(robot.half_track)
    tau, half, two, one = t(2 * np.pi), t(0.5), t(2.0), t(1.0)
    q = np.array(q0, dtype=dtype)
    out = [q.copy()]
    p = positions.astype(dtype)
    for k in range(1, len(p)):
        d_r = (p[k, 0] - p[k - 1, 0]) * tau
        d_l = (p[k, 1] - p[k - 1, 1]) * tau
        ds_r, ds_l = r * d_r, r * d_l
        ds = (ds_r + ds_l) * half
        dth = (ds_r - ds_l) / (b * two)
        h = dth * half
        sinc = one if h == 0 else _core.libm_sin(np.array([h]), name)[0] / h
        chord = ds * sinc
        mid = q[2] + h
        c = _core.libm_cos(np.array([mid]), name)[0]
        s = _core.libm_sin(np.array([mid]), name)[0]
        q = np.array([q[0] + chord * c, q[1] + chord * s, q[2] + dth], dtype=dtype)
        out.append(q)
    return np.array(out)


positions = st.lists(
    st.tuples(
        st.floats(-50, 50, width=32), st.floats(-50, 50, width=32)
    ),  # f32, as the bus carries them
    min_size=1,
    max_size=40,
).map(lambda rows: np.cumsum(np.array(rows, dtype=np.float64) * 0.01, axis=0))


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
@given(p=positions, th=st.floats(-4, 4))
def test_odometry_is_bit_exact_with_the_numpy_reference(dtype, p, th) -> None:
    q0 = (0.5, -0.25, th)
    got = odometry_track(ROBOT, p, q0, dtype=dtype)
    want = reference(ROBOT, p, np.array(q0, dtype=dtype), dtype)
    assert got.dtype == dtype
    np.testing.assert_array_equal(got, want)


def test_the_streaming_class_matches_the_batch() -> None:
    rng = np.random.default_rng(1)
    p = np.cumsum(rng.normal(0, 0.02, size=(200, 2)), axis=0)
    odo = Odometry(ROBOT, (1.0, 2.0, 0.3))
    stream = [odo.update(right, left) for right, left in p]
    np.testing.assert_array_equal(np.array(stream), odometry_track(ROBOT, p, (1.0, 2.0, 0.3)))
    assert odo.last_positions == tuple(p[-1])


def test_a_full_circle_on_one_wheel_returns_home() -> None:
    """Left wheel still, right wheel turning: a circle of radius 2b about the left wheel."""
    b, r = ROBOT.half_track, ROBOT.wheel_radius
    turns = 2 * (2 * b) * 2 * math.pi / (2 * math.pi * r) / 2  # right wheel travel 2π·2b
    n = 1000
    p = np.column_stack([np.linspace(0, turns, n), np.zeros(n)])
    q = odometry_track(ROBOT, p, (0.0, 0.0, 0.0))
    assert abs(q[-1, 2] - 2 * math.pi) < 1e-12
    assert np.hypot(q[-1, 0], q[-1, 1]) < 1e-12
    assert np.abs(np.hypot(q[:, 0], q[:, 1] - b) - b).max() < 1e-12  # on the circle


def test_bad_input_is_refused_and_changes_nothing() -> None:
    odo = Odometry(ROBOT, (0.0, 0.0, 0.0))
    odo.update(0.0, 0.0)
    odo.update(0.1, 0.1)
    before = odo.pose
    with pytest.raises(ValueError, match="right_rev must be finite"):
        odo.update(math.nan, 0.2)
    assert odo.pose == before
    with pytest.raises(ValueError, match="positions must have shape"):
        odometry_track(ROBOT, np.zeros((3, 3)))
    with pytest.raises(ValueError, match="q0 must be a sequence of 3 finite numbers"):
        odometry_track(ROBOT, np.zeros((3, 2)), q0=(0, 0))


def test_odometry_names_its_bad_arguments():
    odo = Odometry(Robot.turtlebot3_burger())
    for call, message in [
        (lambda: odo.update(None, 0.0), r"^right_rev must be a real number"),
        (lambda: odo.update(0.0, math.nan), r"^left_rev must be finite"),
        (lambda: odo.reset((0.0, "x", 0.0)), r"^q must be a sequence of 3 finite numbers"),
        (lambda: Odometry("burger"), r"^robot must be a ddmr.Robot, got str"),
        (lambda: Odometry(Robot.turtlebot3_burger(), (0.0, 0.0)), r"^q0 must be a sequence of 3"),
    ]:
        with pytest.raises((TypeError, ValueError), match=message):
            call()
    assert odo.pose == (0.0, 0.0, 0.0)  # nothing was changed by the refusals
