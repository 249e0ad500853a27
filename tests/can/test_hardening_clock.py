"""A float32 controller's reference neither repeats nor drifts over 30 days.

The controller's clock is the step count with the period exact in float64
(``Controller::clock``); a periodic trajectory's time is reduced modulo its
cycle in float64 before it is rounded to float32
(``Trajectory::sample_clock``). Truth is the float64 evaluation of the same
parameters (the float32 ones, widened) at the exact time, so that only the
clock is under test. The NumPy reference does the same, bit for bit.
"""

from __future__ import annotations

import kind_strategies
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ddmr import _core, parity, trajectories
from ddmr.reference import trajectory as r_trajectory
from ddmr.reference.params import TrajectoryParams

TS = 0.01
K30 = 30 * 86_400 * 100  #: 30 days at 100 Hz
#: The stated bound: position within 1 µm, heading within 1 µrad of the
#: float64 truth after 30 days (measured: 1.1e-7 m, 2.9e-7 rad; a float32
#: time k·Ts was 8–10 mm off there and stopped advancing after 36.4 h).
BOUND_M, BOUND_RAD = 1e-6, 1e-6


def f32(x: float) -> float:
    return float(np.float32(x))


#: Each periodic kind, and the same trajectory with its float32 parameters.
PERIODIC = {
    "figure_eight": (trajectories.figure_eight(period=45.0),) * 2,
    "lemniscate": (
        trajectories.lemniscate(1.0, 40.0, center=(0.3, 0.1)),
        trajectories.lemniscate(1.0, 40.0, center=(f32(0.3), f32(0.1))),
    ),
    "circle": (
        trajectories.circle(1.0, 0.2, phase=0.3, clockwise=True),
        trajectories.circle(1.0, f32(0.2), phase=f32(0.3), clockwise=True),
    ),
    "arc": (
        trajectories.constant(0.1, 0.2, start=(1.0, 2.0, 0.5)),
        trajectories.constant(f32(0.1), f32(0.2), start=(1.0, 2.0, 0.5)),
    ),
}


def clock(k: np.ndarray) -> np.ndarray:
    return np.asarray(k, dtype=np.float64) * TS  # Controller::clock


@pytest.mark.parametrize("name", PERIODIC)
def test_float32_reference_after_30_days_is_within_the_bound(name):
    traj, same_in_f32 = PERIODIC[name]
    if name == "figure_eight":  # centre 1.1, 0.9, amplitude 0.7: round them
        p = traj.params
        same_in_f32 = trajectories.figure_eight(
            period=45.0,
            center=tuple(f32(c) for c in p["center"]),
            amplitude=tuple(f32(a) for a in p["amplitude"]),
        )
    k = np.array([K30, K30 + 1, K30 + 4321], dtype=np.uint64)
    got = _core.trajectory_sample_clock(traj, clock(k), "float32").astype(np.float64)
    truth = _core.trajectory_sample(same_in_f32, clock(k), "float64")
    dpos = np.hypot(got[:, 0] - truth[:, 0], got[:, 1] - truth[:, 1])
    dth = np.abs(np.angle(np.exp(1j * (got[:, 2] - truth[:, 2]))))
    assert dpos.max() < BOUND_M
    assert dth.max() < BOUND_RAD
    np.testing.assert_allclose(got[:, 3:], truth[:, 3:], rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("name", PERIODIC)
def test_float32_reference_still_moves_one_period_a_step(name):
    traj, _ = PERIODIC[name]
    k = np.arange(K30, K30 + 200, dtype=np.uint64)
    r = _core.trajectory_sample_clock(traj, clock(k), "float32").astype(np.float64)
    step = np.hypot(np.diff(r[:, 0]), np.diff(r[:, 1]))
    # Every step moves the reference by v_r·Ts (to float32's resolution of
    # a metre-sized path), none repeats a position.
    np.testing.assert_allclose(step, r[:-1, 3] * TS, rtol=2e-3, atol=2e-6)
    assert (step > 0).all()


def test_a_line_is_limited_only_by_float32_resolution_of_its_position():
    # A line has no cycle: after 30 days at 0.2 m/s it is 518 km out, and
    # float32 resolves that position to 2^-24 of it, whatever the clock.
    k = np.array([K30], dtype=np.uint64)
    got = _core.trajectory_sample_clock(trajectories.line(0.25), clock(k), "float32")
    truth = 0.25 * K30 * TS
    assert abs(float(got[0, 0]) - truth) <= truth * 2.0**-24


#: Every analytic kind the core has, from its description.
ANALYTIC = st.one_of(
    *(s for k, s in kind_strategies.TRAJECTORIES.items() if k in parity.ANALYTIC_KINDS)
)


@st.composite
def clock_case(draw):
    traj = draw(ANALYTIC)
    k = draw(st.lists(st.integers(0, 2 * K30), min_size=1, max_size=20))
    return traj, clock(np.array(k, dtype=np.uint64))


@pytest.mark.parametrize("dtype", ["float64", "float32"])
@given(case=clock_case())
def test_core_and_reference_sample_the_clock_bit_for_bit(dtype, case):
    traj, t = case
    core = _core.trajectory_sample_clock(traj, t, dtype)
    with np.errstate(all="ignore"):  # sinc(0) = 0/0, replaced by 1 as in the core
        ref = r_trajectory.sample_clock(TrajectoryParams.of(traj, np.dtype(dtype).type), t)
    cols = (ref.pose.x, ref.pose.y, ref.pose.theta, ref.v, ref.w)
    for j, col in enumerate(cols):
        assert (parity.bits(core[:, j]) == parity.bits(np.asarray(col))).all(), (j, traj)


def test_short_float64_runs_are_unchanged_by_the_reduction():
    # Before one cycle, fmod(t, cycle) is t itself: a float64 run's reference
    # is the plain sample at k·Ts, bit for bit.
    traj = trajectories.figure_eight(period=45.0)
    t = clock(np.arange(4500))
    assert (
        parity.bits(_core.trajectory_sample_clock(traj, t, "float64"))
        == parity.bits(_core.trajectory_sample(traj, t, "float64"))
    ).all()


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_controller_step_at_is_the_reference_twins_step_on_the_clock(dtype):
    # The firmware's call, controller_step_at(k): its reference is the
    # clock's sample, and the rest of the step is the NumPy twin's decide()
    # on that reference, bit for bit, days into a run.
    from ddmr import Gains, Robot
    from ddmr.reference import controller as r_controller
    from ddmr.reference.params import LawParams, RobotParams
    from ddmr.reference.vectors import Pose, RefPoint

    t = np.dtype(dtype).type
    traj, gains, robot = (
        trajectories.circle(1.0, 0.2),
        Gains.pole_placement(0.6, 2.0),
        Robot.turtlebot3_burger(),
    )
    k = np.array([0, 1, 4500, K30, K30 + 1, 2 * K30], dtype=np.uint64)
    q = np.tile(np.array([1.0, 0.1, 1.6], dtype=t), (len(k), 1))
    out = _core.controller_step_at(robot, gains, traj, TS, q, k, dtype)
    rows = _core.trajectory_sample_clock(traj, clock(k), dtype)
    assert (parity.bits(np.hstack([out["q_ref"], out["u_ref"]])) == parity.bits(rows)).all()
    ref = RefPoint(Pose(rows[:, 0], rows[:, 1], rows[:, 2]), rows[:, 3], rows[:, 4])
    with np.errstate(all="ignore"):
        cmd = r_controller.decide(
            RobotParams.of(robot, t), ref, LawParams.of(gains, t), Pose(q[:, 0], q[:, 1], q[:, 2])
        )
    for got, want in [
        (out["e"], np.stack(cmd.e, 1)),
        (out["u_cmd"], np.stack(cmd.u_cmd, 1)),
        (out["wheel"], np.stack(cmd.wheel, 1)),
    ]:
        assert (parity.bits(got) == parity.bits(want)).all()


#: A path from data two days long (a 1 m circle once an hour, a sample a
#: minute), its columns as a float32 run holds them.
_TS_PATH = np.arange(0.0, 2 * 86_400.0 + 1, 60.0)
PATH = trajectories.sampled(
    _TS_PATH, np.cos(_TS_PATH * (2 * np.pi / 3600)), np.sin(_TS_PATH * (2 * np.pi / 3600))
)
K36H, K1D = 36 * 3600 * 100, 86_400 * 100  #: ticks in 36 h and in a day at 10 ms


@pytest.mark.parametrize("k0", [K36H, K1D], ids=["36h", "1day"])
def test_a_float32_path_from_data_moves_every_tick_at_the_exact_clock(k0):
    """The sampled path's own clock: segment and fraction from k·Ts in
    float64. Truth: linear interpolation of the same float32 columns
    (widened) at the exact time k·Ts; before, the time was rounded to
    float32 first, and past 2^16 s the reference stood still on some ticks."""
    k = np.arange(k0, k0 + 300, dtype=np.uint64)
    got = _core.trajectory_sample_clock(PATH, clock(k), "float32").astype(np.float64)
    cols = TrajectoryParams.of(PATH, np.float32).values
    t64, x64, y64 = (cols[c].astype(np.float64) for c in ("t", "x", "y"))
    truth_x, truth_y = np.interp(clock(k), t64, x64), np.interp(clock(k), t64, y64)
    assert np.hypot(got[:, 0] - truth_x, got[:, 1] - truth_y).max() < BOUND_M
    step = np.hypot(np.diff(got[:, 0]), np.diff(got[:, 1]))
    assert (step > 0).all()
    # and the NumPy reference samples the same clock bit for bit
    ref = r_trajectory.sample_clock(TrajectoryParams.of(PATH, np.float32), clock(k))
    cols_ref = (ref.pose.x, ref.pose.y, ref.pose.theta, ref.v, ref.w)
    core32 = _core.trajectory_sample_clock(PATH, clock(k), "float32")
    for j, col in enumerate(cols_ref):
        assert (parity.bits(core32[:, j]) == parity.bits(np.asarray(col))).all(), j
