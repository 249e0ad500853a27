"""ddmr.Controller: the step a user's own loop calls, against ddmr.simulate and the paper."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import ddmr
from ddmr.parity import compare_arrays, standard_laws, standard_trajectories

ROOT = Path(__file__).resolve().parents[2]
FIELDS = ("q_ref", "u_ref", "e", "u_cmd", "wheel", "u", "saturated")


def _replay(res: ddmr.SimResult, ctl: ddmr.Controller) -> dict[str, np.ndarray]:
    """Every sample of a run through Controller.step, as arrays of the run's dtype."""
    dtype = res.q.dtype
    rows: dict[str, list] = {f: [] for f in FIELDS}
    for k in range(len(res)):
        s = ctl.step(tuple(float(x) for x in res.q[k]), float(res.t[k]))
        assert s.t == float(res.t[k])
        for f in FIELDS:
            rows[f].append(tuple(getattr(s, f)) if f != "saturated" else s.saturated)
    return {f: np.array(v, dtype=bool if f == "saturated" else dtype) for f, v in rows.items()}


@pytest.mark.parametrize("dtype", ["float64", "float32"])
@pytest.mark.parametrize("law_name", list(standard_laws()))
def test_step_replays_simulate_bit_for_bit(dtype: str, law_name: str) -> None:
    robot = ddmr.Robot.turtlebot3_burger()
    law = standard_laws()[law_name]
    for name, (traj, q0) in standard_trajectories().items():
        res = ddmr.simulate(traj, law, robot=robot, q0=q0, duration=15.0, dtype=dtype)
        got = _replay(res, ddmr.Controller(robot, law, traj, dtype=dtype))
        want = {f: getattr(res, f) for f in FIELDS}
        diff, _, _ = compare_arrays(got, want, list(FIELDS))
        assert diff is None, f"{name}/{law_name}: {diff}"


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_step_many_and_own_clock_equal_simulate(dtype: type) -> None:
    robot = ddmr.Robot.turtlebot3_burger()
    law = ddmr.Gains.scheduled(0.9, 85.0)
    traj = ddmr.trajectories.figure_eight(period=30.0)
    res = ddmr.simulate(traj, law, robot=robot, q0=(1.1, 0.8, 0.0), duration=20.0, dtype=dtype)
    ctl = ddmr.Controller(robot, law, traj, dt=0.01, dtype=dtype)
    out = ctl.step_many(res.q, res.t)
    for f in ("t", *FIELDS):
        assert out[f].dtype == getattr(res, f).dtype
        np.testing.assert_array_equal(out[f], getattr(res, f), err_msg=f)
    assert ctl.k == len(res)
    ctl.reset()
    assert ctl.k == 0 and ctl.last is None
    # Without t the controller runs its own clock t_k = k·dt, as the simulation's.
    for k in range(len(res)):
        s = ctl.step(tuple(res.q[k]))
        assert s.t == float(res.t[k])
        assert tuple(s.wheel) == tuple(float(x) for x in res.wheel[k])
    assert ctl.last is not None and ctl.last.t == float(res.t[-1])


def test_wheel_pair_is_right_then_left() -> None:
    # Eq. (3): θ̇_R = (v + b·ω)/r, θ̇_L = (v − b·ω)/r; on the spot, turning left.
    robot = ddmr.Robot(0.05, 0.2)
    traj = ddmr.trajectories.constant(0.0, 1.0)  # ω_r = 1 rad/s, v_r = 0
    ctl = ddmr.Controller(robot, ddmr.Gains.explicit(1.0, 1.0, 1.0), traj)
    s = ctl.step((0.0, 0.0, 0.0), 0.0)
    assert s.e == (0.0, 0.0, 0.0)
    assert s.wheel.right == pytest.approx(0.2 / 0.05) and s.wheel.left == pytest.approx(-0.2 / 0.05)
    right, left = s.wheel
    assert (right, left) == (s.wheel[0], s.wheel[1]) == (s.wheel[-2], s.wheel[-1])
    assert s.wheel == ddmr.WheelPair(right, left) == (right, left)
    with pytest.raises(IndexError):
        s.wheel[2]


def test_saturation_keeps_curvature_and_reports_applied_speeds() -> None:
    burger = ddmr.Robot.turtlebot3_burger()
    traj = ddmr.trajectories.constant(0.5, 1.0)  # asks for more than 0.22 m/s
    s = ddmr.Controller(burger, ddmr.Gains.pole_placement(0.6, 2.0), traj).step((0, 0, 0), 0.0)
    assert s.saturated
    assert max(abs(s.wheel.right), abs(s.wheel.left)) == burger.max_wheel_speed
    v, w = s.u
    assert w / v == pytest.approx(s.u_cmd[1] / s.u_cmd[0], rel=1e-12)
    assert v == pytest.approx(burger.wheel_radius * (s.wheel.right + s.wheel.left) / 2, rel=1e-15)


def test_refused_step_changes_nothing() -> None:
    ctl = ddmr.Controller(
        ddmr.Robot.turtlebot3_burger(),
        ddmr.Gains.pole_placement(0.6, 2.0),
        ddmr.trajectories.line(0.1),
    )
    good = ctl.step((0.0, 0.1, 0.0))
    for pose, t in [((math.nan, 0.0, 0.0), 0.01), ((0.0, 0.0, 0.0), math.inf)]:
        with pytest.raises(ValueError, match=r"(pose|t) must be .*finite"):
            ctl.step(pose, t)
    assert ctl.k == 1 and ctl.last == good
    with pytest.raises(ValueError, match="row 1"):
        ctl.step_many(np.array([[0.0, 0.0, 0.0], [np.nan, 0.0, 0.0]]), np.array([0.0, 0.01]))
    assert ctl.k == 1 and ctl.last == good
    with pytest.raises(ValueError, match=r"shape \(n, 3\)"):
        ctl.step_many(np.zeros((2, 2)), np.zeros(2))
    with pytest.raises(ValueError, match="rows"):
        ctl.step_many(np.zeros((2, 3)), np.zeros(3))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"dt": 0.0}, "dt must be finite and > 0"),
        ({"dt": math.nan}, "dt must be finite and > 0"),
        ({"dtype": np.int32}, "dtype must be float64 or float32"),
        ({"dtype": "float16"}, "dtype must be float64 or float32"),
    ],
)
def test_bad_arguments_name_the_argument(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        ddmr.Controller(
            ddmr.Robot.turtlebot3_burger(),
            ddmr.Gains.pole_placement(0.6, 2.0),
            ddmr.trajectories.line(0.1),
            **kwargs,
        )


def test_float32_parameters_are_validated_again() -> None:
    # 1e-50 m/s is a valid float64 v_min but 0 in float32: refused by the cast.
    with pytest.raises(ValueError, match="v_min"):
        ddmr.Controller(
            ddmr.Robot.turtlebot3_burger(),
            ddmr.Gains.pole_placement(0.6, 2.0, v_min=1e-50),
            ddmr.trajectories.line(0.1),
            dtype=np.float32,
        )


def test_user_script_reproduces_simulate() -> None:
    out = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "own_loop.py")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert out.returncode == 0, out.stdout + out.stderr
    assert "bit-identical to ddmr.simulate" in out.stdout


def test_a_float32_controller_on_the_callers_f64_clock_does_not_repeat_after_30_days():
    """The CAN loop passes its own f64 time k·Ts: the reference is sampled as
    the firmware's exact clock samples it (step_at), bit for bit, even where a
    float32 time would have stopped advancing."""
    from ddmr import _core

    robot, law = ddmr.Robot.turtlebot3_burger(), ddmr.Gains.scheduled(0.9, 85.0)
    traj = ddmr.trajectories.figure_eight(period=60.0)
    ctl = ddmr.Controller(robot, law, traj, dtype=np.float32)
    k = 30 * 86_400 * 100
    pose = (1.1, 0.8, 0.3)
    a, b = ctl.step(pose, k * 0.01), ctl.step(pose, (k + 1) * 0.01)
    exact = _core.controller_step_at(
        robot,
        law,
        traj,
        0.01,
        np.array([pose, pose], np.float32),
        np.array([k, k + 1], np.uint64),
        "float32",
    )
    np.testing.assert_array_equal(np.float32([a.q_ref, b.q_ref]), exact["q_ref"])
    assert a.q_ref != b.q_ref  # one period later, the reference has moved
