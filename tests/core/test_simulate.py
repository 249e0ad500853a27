"""Closed-loop runs through the Python API."""

import math
import threading

import numpy as np
import pytest

import ddmr
from ddmr import Gains, Robot, trajectories

BURGER = Robot.turtlebot3_burger()


def paper_run(dtype=np.float64):
    return ddmr.simulate(
        trajectories.constant(0.01, 0.02, start=(0, 0, 0)),
        Gains.pole_placement(0.6, 2.0),
        robot=BURGER,
        q0=(0.0, 0.0, 0.78),
        duration=20.0,
        dtype=dtype,
    )


def test_result_arrays_have_the_documented_shapes():
    res = paper_run()
    n = 2001
    assert res.t.shape == (n,) and res.t[1] == 0.01 and res.t[-1] == pytest.approx(20.0)
    for name, cols in [("q", 3), ("q_ref", 3), ("e", 3), ("u", 2), ("wheel", 2), ("u_cmd", 2)]:
        assert getattr(res, name).shape == (n, cols), name
    assert res.saturated.dtype == bool
    assert res.q[0].tolist() == [0.0, 0.0, 0.78]


def test_paper_scenario_converges():
    res = paper_run()
    assert res.e[0, 2] == pytest.approx(-0.78)
    assert res.position_error[-1] < 1e-9
    assert abs(res.e[-1, 2]) < 1e-9
    assert res.time_saturated == 0.0


def test_paper_scenario_converges_in_float32():
    res = paper_run(np.float32)
    assert res.q.dtype == np.float32
    assert res.position_error[-1] < 1e-5
    assert abs(res.e[-1, 2]) < 1e-4


def test_result_is_consistent_with_the_primitives():
    """Row k of the result re-derives from the exported primitives."""
    res = paper_run()
    np.testing.assert_array_equal(ddmr.tracking_error(res.q_ref, res.q), res.e)
    nxt = ddmr.unicycle_rk4(res.q[:-1], res.u[:-1, 0], res.u[:-1, 1], res.dt)
    np.testing.assert_array_equal(nxt, res.q[1:])
    np.testing.assert_array_equal(ddmr.wheels_to_body(BURGER, res.wheel), res.u)


def test_figure_eight_within_burger_limits_converges():
    res = ddmr.simulate(
        trajectories.figure_eight(period=60.0),
        Gains.scheduled(0.9, 85.0),
        robot=BURGER,
        q0=(1.1, 0.8, 0.0),
        duration=60.0,
    )
    assert res.position_error[-1] < 1e-4
    assert np.abs(res.wheel).max() <= BURGER.max_wheel_speed * (1 + 1e-12)
    assert not res.saturated[1000:].any()


def test_too_fast_reference_saturates_on_the_intended_curvature():
    res = ddmr.simulate(
        trajectories.klancar_figure_eight(),
        Gains.scheduled(0.9, 85.0),
        robot=BURGER,
        q0=(1.1, 0.8, 0.0),
        duration=30.0,
    )
    assert res.time_saturated > 5.0
    assert res.time_saturated == pytest.approx(res.saturated[:-1].sum() * 0.01)
    s = res.saturated
    # Applied speeds are the demand scaled by one factor: same curvature.
    scale = res.u[s, 0] / res.u_cmd[s, 0]
    assert np.all((scale > 0) & (scale < 1))
    np.testing.assert_allclose(res.u[s, 1], scale * res.u_cmd[s, 1], rtol=1e-12, atol=1e-15)
    peak = np.abs(res.wheel[s]).max(axis=1)
    np.testing.assert_allclose(peak, BURGER.max_wheel_speed, rtol=1e-12)
    # Without the limit the same reference is tracked.
    free = ddmr.simulate(
        trajectories.klancar_figure_eight(),
        Gains.scheduled(0.9, 85.0),
        robot=BURGER.unlimited(),
        q0=(1.1, 0.8, 0.0),
        duration=30.0,
    )
    assert free.time_saturated == 0.0 and free.position_error[-1] < 1e-4


def test_wheel_radius_mismatch_is_a_disturbance_the_loop_rejects():
    plant = BURGER.with_wheel_radius(0.033 * 1.05)
    res = ddmr.simulate(
        trajectories.figure_eight(period=60.0),
        Gains.scheduled(0.9, 85.0),
        robot=BURGER,
        plant=plant,
        q0=(1.1, 0.8, 0.0),
        duration=60.0,
    )
    # Feedback keeps it close, but not exact: the mismatch shows.
    assert 1e-6 < res.position_error[-1] < 5e-3


def test_simulate_releases_the_gil():
    """While one thread is inside a long simulate, another runs Python.

    Decided by the GIL's hand-over rules, not the clock: with the switch
    interval set far beyond the call, the waiting main thread can take the
    GIL only when the worker gives it up of its own accord. A simulate that
    releases it hands it over at once, and the main thread sees the call
    still running; one that held it would hand it over only when the worker
    thread ends, after ``done`` is set.
    """
    import sys

    inside, done = threading.Event(), threading.Event()

    def worker():
        traj, gains = trajectories.klancar_figure_eight(), Gains.scheduled(0.9, 85.0)
        inside.set()
        ddmr.simulate(traj, gains, robot=BURGER, q0=(1.1, 0.8, 0), duration=600.0)
        done.set()

    old = sys.getswitchinterval()
    sys.setswitchinterval(1000.0)
    try:
        th = threading.Thread(target=worker)
        th.start()
        inside.wait()
        ran_during_the_call = not done.is_set()
        th.join()
    finally:
        sys.setswitchinterval(old)
    assert ran_during_the_call, "the main thread ran only after simulate returned"


def test_unicycle_rk4_primitive_matches_the_exact_arc():
    q = np.array([0.0, 0.0, 0.0])
    for _ in range(1000):
        q = ddmr.unicycle_rk4(q, 0.3, 0.7, 0.01)
    th = 7.0
    exact = (0.3 / 0.7 * math.sin(th), -0.3 / 0.7 * (math.cos(th) - 1.0))
    assert math.hypot(q[0] - exact[0], q[1] - exact[1]) < 1e-12
    with pytest.raises(ValueError, match=r"^dt must be finite and > 0"):
        ddmr.unicycle_rk4(q, 0.3, 0.7, 0.0)
    with pytest.raises(ValueError, match=r"^q must have shape \(3,\) or \(n, 3\)"):
        ddmr.unicycle_rk4([0.0, 1.0], 0.3, 0.7, 0.01)


def test_tracking_error_primitive():
    e = ddmr.tracking_error((-0.5, 1.0, math.pi), (0.0, 0.0, math.pi / 2))
    np.testing.assert_allclose(e, [1.0, 0.5, math.pi / 2], atol=1e-15)
    batch = ddmr.tracking_error(np.zeros((4, 3)), np.zeros((4, 3)), dtype=np.float32)
    assert batch.shape == (4, 3) and batch.dtype == np.float32
    assert ddmr.wrap_angle(np.array([3 * math.pi]))[0] == pytest.approx(math.pi)


def test_a_run_saturated_throughout_is_saturated_for_its_duration():
    # A reference 10× faster than the wheels allow: every command is scaled.
    # 1.0 s at dt = 0.01 is 101 samples but 100 hold intervals; the last
    # sample's command is never applied within the run.
    slow = Robot(0.033, 0.08, max_wheel_speed=0.5)
    res = ddmr.simulate(
        trajectories.constant(0.2, 0.0), Gains.scheduled(0.9, 85.0), robot=slow, duration=1.0
    )
    assert res.saturated.all() and len(res) == 101
    assert res.time_saturated == pytest.approx(1.0, abs=1e-12)
    assert res.metrics().time_saturated == pytest.approx(1.0, abs=1e-12)
