"""The LTV law's LQR design in the core: against SciPy and WPILib, bit for bit
against the NumPy reference, and the warning when a law runs at another dt.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.linalg import expm, solve_discrete_are
from wpimath.controller import LTVUnicycleController
from wpimath.geometry import Pose2d, Rotation2d

import ddmr
from ddmr import _core
from ddmr.controllers import WPILIB_QELEMS, WPILIB_RELEMS, ltv, ltv_gain
from ddmr.errors import ParameterError
from ddmr.reference import lqr as reference

SPEEDS = [(-0.4, 0.0), (-1e-5, 0.0), (0.0, 0.0), (1e-4, 0.0), (0.05, -0.8), (0.3, 1.5), (2.0, 3.0)]
PERIODS = [0.005, 0.01, 0.02, 0.05]


def _scipy(v_r: float, w_r: float, q: tuple, r: tuple, dt: float) -> tuple:
    """WPILib's recipe with SciPy: expm for the zero-order hold, solve_discrete_are."""
    v = 1e-4 if abs(v_r) < 1e-4 else v_r
    m = np.zeros((5, 5))
    m[:3, :3] = [[0.0, w_r, 0.0], [-w_r, 0.0, v], [0.0, 0.0, 0.0]]
    m[:3, 3:] = [[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]]
    phi = expm(m * dt)
    ad, bd = phi[:3, :3], phi[:3, 3:]
    qm, rm = np.diag(1.0 / np.square(q)), np.diag(1.0 / np.square(r))
    p = solve_discrete_are(ad, bd, qm, rm)
    k = np.linalg.solve(bd.T @ p @ bd + rm, bd.T @ p @ ad)
    return ad, bd, p, k


@pytest.mark.parametrize("dt", PERIODS)
@pytest.mark.parametrize("v_r, w_r", SPEEDS)
def test_matches_scipys_riccati_solution(v_r: float, w_r: float, dt: float) -> None:
    d = _core.ltv_lqr(v_r, w_r, WPILIB_QELEMS, WPILIB_RELEMS, dt)
    ad, bd, p, k = _scipy(v_r, w_r, WPILIB_QELEMS, WPILIB_RELEMS, dt)
    np.testing.assert_allclose(d["Ad"], ad, rtol=0, atol=1e-14)
    np.testing.assert_allclose(d["Bd"], bd, rtol=0, atol=1e-14)
    # Relative to the largest entry: P spans 1e2 … 1e9 near v_r = 0.
    p_ours, k_ours = np.array(d["P"]), np.array(d["K"])
    assert np.abs(p_ours - p).max() <= 1e-9 * np.abs(p).max()
    assert np.abs(k_ours - k).max() <= 1e-9 * np.abs(k).max()
    # And it solves its own equation: the residual of the DARE.
    qm, rm = np.diag(1.0 / np.square(WPILIB_QELEMS)), np.diag(1.0 / np.square(WPILIB_RELEMS))
    a, b = np.array(d["Ad"]), np.array(d["Bd"])
    gain = np.linalg.solve(rm + b.T @ p_ours @ b, b.T @ p_ours @ a)
    residual = a.T @ p_ours @ a - a.T @ p_ours @ b @ gain + qm - p_ours
    assert np.abs(residual).max() <= 1e-10 * np.abs(p_ours).max()
    assert 1 <= d["iterations"] <= 40 and d["change"] <= 1e-10


def test_matches_scipy_for_other_weights() -> None:
    rng = np.random.default_rng(7)
    for _ in range(40):
        q = tuple(rng.uniform(0.01, 3.0, 3))
        r = tuple(rng.uniform(0.05, 5.0, 2))
        v, w, dt = rng.uniform(-2, 2), rng.uniform(-4, 4), rng.uniform(0.002, 0.1)
        d = _core.ltv_lqr(v, w, q, r, dt)
        _, _, p, k = _scipy(v, w, q, r, dt)
        assert np.abs(np.array(d["P"]) - p).max() <= 1e-9 * np.abs(p).max(), (q, r, v, w, dt)
        assert np.abs(np.array(d["K"]) - k).max() <= 1e-9 * np.abs(k).max(), (q, r, v, w, dt)


def _wpilib_k(c: LTVUnicycleController, v_r: float) -> np.ndarray:
    """WPILib's K at v_r, column by column: unit errors from the origin (its
    error poseRef.relativeTo(pose) is then the reference pose itself)."""
    origin = Pose2d(0.0, 0.0, Rotation2d(0.0))
    cols = []
    for e in np.eye(3):
        s = c.calculate(origin, Pose2d(e[0], e[1], Rotation2d(e[2])), v_r, 0.0)
        cols.append([s.vx - v_r, s.omega])
    return np.array(cols).T


@pytest.mark.parametrize("dt", PERIODS)
def test_matches_wpilibs_ltv_unicycle_controller_at_its_nodes(dt: float) -> None:
    v_max = 0.3
    theirs = LTVUnicycleController(WPILIB_QELEMS, WPILIB_RELEMS, dt, v_max)
    law = ltv(dt=dt, v_max=v_max, v_step=0.01)
    for i in (0, 7, 15, 29, 30, 31, 45, 59):  # 30: the node at v_r ≈ 0
        v = -v_max + i * 0.01
        ours = np.array(law.params["K"][i])
        want = _wpilib_k(theirs, v)
        # WPILib's own Riccati solver differs from SciPy's by ~5e-10 at the
        # ill-conditioned node v_r ≈ 0; elsewhere by rounding.
        assert np.abs(ours - want).max() <= 1e-9 * (1.0 + np.abs(want).max()), (v, ours, want)
        np.testing.assert_array_equal(ours, ltv_gain(v, dt=dt))


@given(
    q=st.tuples(*[st.floats(0.01, 5.0)] * 3),
    r=st.tuples(*[st.floats(0.05, 5.0)] * 2),
    dt=st.floats(0.001, 0.1),
    v_max=st.floats(0.05, 2.0),
    nv=st.integers(1, 8),
    w=st.one_of(st.none(), st.tuples(st.floats(0.1, 4.0), st.integers(2, 4))),
)
def test_the_table_is_bit_identical_to_the_reference(q, r, dt, v_max, nv, w) -> None:
    v_step = 2 * v_max / nv
    w_axis = (0.0, 1.0, 1) if w is None else (-w[0], 2 * w[0] / (w[1] - 1), w[1])
    law = _core.law_ltv_lqr(list(q), list(r), dt, -v_max, v_step, nv, *w_axis)
    want = reference.gain_table(q, r, dt, (-v_max, v_step, nv), w_axis)
    got = np.array(law.params["K"])
    assert got.shape == want.shape
    assert got.view(np.uint64).tolist() == want.view(np.uint64).tolist()
    assert law.params["dt"] == dt


@given(
    v=st.floats(-3.0, 3.0),
    w=st.floats(-5.0, 5.0),
    dt=st.floats(0.001, 0.2),
    q=st.tuples(*[st.floats(0.005, 10.0)] * 3),
    r=st.tuples(*[st.floats(0.02, 10.0)] * 2),
)
def test_each_design_is_bit_identical_to_the_reference(v, w, dt, q, r) -> None:
    """P, the discretised model and the solve's step count too, not only K."""
    d = _core.ltv_lqr(v, w, q, r, dt)
    ref = reference.gain(v, w, q, r, dt)
    for key, mine in (("K", ref.k), ("P", ref.p), ("Ad", ref.ad), ("Bd", ref.bd)):
        assert np.array(d[key]).view(np.uint64).tolist() == mine.view(np.uint64).tolist(), key
    assert (d["iterations"], d["change"]) == (ref.iterations, ref.change)


@pytest.mark.parametrize(
    "args, name",
    [
        ((np.nan, 0.0, WPILIB_QELEMS, WPILIB_RELEMS, 0.01), "v_r"),
        ((0.1, np.inf, WPILIB_QELEMS, WPILIB_RELEMS, 0.01), "w_r"),
        ((0.1, 0.0, WPILIB_QELEMS, WPILIB_RELEMS, 0.0), "dt"),
        ((0.1, 0.0, (0.1, -1.0, 1.0), WPILIB_RELEMS, 0.01), "qelems"),
        ((0.1, 0.0, WPILIB_QELEMS, (1.0, np.nan), 0.01), "relems"),
        ((0.1, 0.0, WPILIB_QELEMS, WPILIB_RELEMS, 1e300), "qelems, relems, dt"),
        ((0.1, 0.0, (1e-200, 1.0, 1.0), WPILIB_RELEMS, 0.01), "qelems, relems, dt"),
    ],
)
def test_core_and_reference_refuse_alike(args: tuple, name: str) -> None:
    with pytest.raises(ParameterError) as core:
        _core.ltv_lqr(*args)
    with pytest.raises(ParameterError) as ref:
        reference.gain(*args)
    assert core.value.name == ref.value.name == name
    assert core.value.allowed == ref.value.allowed


def test_a_law_run_at_another_period_warns_naming_both() -> None:
    figure_eight = ddmr.trajectories.figure_eight(period=45.0)
    law = ltv(dt=0.01)
    with pytest.warns(UserWarning, match=r"designed for dt = 0\.01 s .* dt = 0\.02 s"):
        ddmr.simulate(figure_eight, law, duration=0.1, dt=0.02)
    robot = ddmr.Robot.turtlebot3_burger()
    with pytest.warns(UserWarning, match=r"dt = 0\.01 s .* dt = 0\.005 s"):
        ddmr.Controller(robot, law, figure_eight, 0.005)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ddmr.simulate(figure_eight, law, duration=0.1, dt=0.01)
        ddmr.Controller(robot, ltv(dt=1 / 50), figure_eight, 1.0 / 50.0)
        # A table given as numbers does not say its period: nothing to check.
        hand = _core.law_ltv(-0.1, 0.1, 2, 0.0, 1.0, 1, [[[1.0, 0, 0], [0, 1.0, 1.0]]] * 2)
        assert hand.params["dt"] is None
        ddmr.simulate(figure_eight, hand, duration=0.1, dt=0.02)


def test_the_warning_points_at_the_callers_line() -> None:
    figure_eight = ddmr.trajectories.figure_eight(period=45.0)
    with pytest.warns(UserWarning) as record:
        ddmr.simulate(figure_eight, ltv(dt=0.01), duration=0.1, dt=0.02)
    assert record[0].filename == __file__


def test_a_batch_at_another_period_warns() -> None:
    run = _core.RunSpec(
        ddmr.trajectories.figure_eight(period=45.0),
        ltv(dt=0.01),
        ddmr.Robot.turtlebot3_burger(),
        (1.1, 0.8, 0.0),
    )
    with pytest.warns(UserWarning, match=r"dt = 0\.01 s .* dt = 0\.02 s"):
        _core.simulate_batch([run], 11, 0.02, "float64", 0.02, 1e-3)
    with pytest.warns(UserWarning, match=r"dt = 0\.01 s .* dt = 0\.02 s"):
        _core.simulate_starts(run, np.zeros((1, 3)), 11, 0.02, "float64", 0.02, 1e-3)
