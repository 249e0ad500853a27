"""The LTV unicycle law: against WPILib's LTVUnicycleController, LQR theory, and the reference."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm
from wpimath.controller import LTVUnicycleController
from wpimath.geometry import Pose2d, Rotation2d

import ddmr
from ddmr import _core, parity
from ddmr.controllers import WPILIB_QELEMS, WPILIB_RELEMS, ltv, ltv_gain
from ddmr.reference.sim import Run


def _pose(q: np.ndarray) -> Pose2d:
    return Pose2d(float(q[0]), float(q[1]), Rotation2d(float(q[2])))


def test_matches_wpilib_on_random_poses() -> None:
    """(v, ω) of WPILib's controller on 5000 random poses and reference speeds.

    Convention mapping: WPILib's feed-forward is v_r (ours v_r·cos e3, the
    paper's), so v_WPILib = v − v_r·cos e3 + v_r; its pose error
    poseRef.relativeTo(pose) is our eq. (10) error; its table runs over
    v_r = −v_max, −v_max + 0.01, … below +v_max, linear in between and held
    beyond, as ours with the same grid. Where the Riccati equation is
    ill-conditioned (the node at v_r ≈ 0, linearised at 1e-4 m/s) SciPy's
    and WPILib's solvers differ by ~5e-10 in K, hence the relative bound.
    """
    dt, v_max = 0.02, 0.3
    theirs = LTVUnicycleController(WPILIB_QELEMS, WPILIB_RELEMS, dt, v_max)
    ours = ltv(dt=dt, v_max=v_max, v_step=0.01)
    rng = np.random.default_rng(2026)
    n = 5000
    q = rng.uniform(-2.0, 2.0, (n, 3))
    q_ref = q + rng.uniform(-0.5, 0.5, (n, 3)) * np.array([1.0, 1.0, 6.0])
    v_r = rng.uniform(-0.4, 0.4, n)  # beyond the grid too: both hold the edge's K
    w_r = rng.uniform(-3.0, 3.0, n)
    e = ddmr.tracking_error(q_ref, q)
    u = _core.law_command(ours, e, v_r, w_r, "float64")
    v_mapped = u[:, 0] - v_r * np.cos(e[:, 2]) + v_r
    want = np.array(
        [
            (s.vx, s.omega)
            for s in (
                theirs.calculate(_pose(q[i]), _pose(q_ref[i]), float(v_r[i]), float(w_r[i]))
                for i in range(n)
            )
        ]
    )
    got = np.stack([v_mapped, u[:, 1]], axis=1)
    assert np.all(np.abs(got - want) <= 1e-9 * (1.0 + np.abs(want)))


def test_table_nodes_are_the_riccati_gains_and_linear_between() -> None:
    law = ltv(dt=0.01, v_max=0.3, v_step=0.05, w_max=1.0, w_nodes=3)
    p = law.params
    assert (p["v_nodes"], p["w_nodes"]) == (12, 3)
    k = np.array(p["K"])
    for iv in range(p["v_nodes"]):
        for iw in range(p["w_nodes"]):
            v, w = -0.3 + iv * 0.05, -1.0 + iw * 1.0
            np.testing.assert_array_equal(k[iv * 3 + iw], ltv_gain(v, w, dt=0.01))

    # Between nodes K is bilinear: probe it through the law with unit errors.
    def gain(v: float, w: float) -> np.ndarray:
        cols = [
            _core.law_command(law, np.eye(3)[j : j + 1], np.array([v]), np.array([w]), "float64")[0]
            - (np.array([v * np.cos(np.eye(3)[j, 2]), w]))
            for j in range(3)
        ]
        return np.stack(cols, axis=1)

    mid = gain(-0.3 + 2.5 * 0.05, -0.5)
    corners = [k[2 * 3 + 0], k[3 * 3 + 0], k[2 * 3 + 1], k[3 * 3 + 1]]
    np.testing.assert_allclose(mid, sum(corners) / 4, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(gain(5.0, 9.0), k[11 * 3 + 2], rtol=0, atol=1e-12)  # held


@pytest.mark.parametrize("v_r, w_r", [(0.2, 0.0), (-0.15, 0.0), (0.1, 1.5), (1e-5, -0.8)])
def test_lqr_gain_stabilises_the_discretised_error_model(v_r: float, w_r: float) -> None:
    # Eq. (15) at (v_r, ω_r), zero-order hold over dt: |eig(Ad − Bd·K)| < 1.
    dt = 0.01
    v = 1e-4 if abs(v_r) < 1e-4 else v_r
    a = np.array([[0.0, w_r, 0.0], [-w_r, 0.0, v], [0.0, 0.0, 0.0]])
    b = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
    m = np.zeros((5, 5))
    m[:3, :3], m[:3, 3:] = a, b
    phi = expm(m * dt)
    k = ltv_gain(v_r, w_r, dt=dt)
    assert np.max(np.abs(np.linalg.eigvals(phi[:3, :3] - phi[:3, 3:] @ k))) < 1.0


@pytest.mark.slow
@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_whole_runs_are_bit_identical_to_the_reference(dtype: str) -> None:
    burger = ddmr.Robot.turtlebot3_burger()
    laws = {"wpilib": ltv(v_max=0.4), "eq15": ltv(v_max=0.4, w_max=1.0, w_nodes=4)}
    runs = [
        (f"{t}/{ln}", Run(traj, law, burger, q0, 120.0))
        for t, (traj, q0) in parity.standard_trajectories().items()
        for ln, law in laws.items()
    ]
    for c in parity.check_runs(runs, dtype):
        assert c.difference is None, f"{c.name}: {c.difference}"


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_random_steps_are_bit_identical_to_the_reference(dtype: str) -> None:
    rng = np.random.default_rng(11)
    for _ in range(30):
        law = ddmr.laws.FAMILIES["ltv"].random(rng)
        t = np.dtype(dtype).type
        e = rng.uniform(-1, 1, (400, 3)).astype(t)
        v_r = rng.uniform(-1.5, 1.5, 400).astype(t)
        w_r = rng.uniform(-3, 3, 400).astype(t)
        c = parity.check_primitive("law_command", dtype, law=law, e=e, v_r=v_r, w_r=w_r)
        assert c.difference is None, c.difference


def test_tracks_a_figure_eight_within_burger_limits() -> None:
    res = ddmr.simulate(
        ddmr.trajectories.figure_eight(period=45.0),
        ltv(v_max=0.3),
        robot=ddmr.Robot.turtlebot3_burger(),
        q0=(1.1, 0.8, 0.0),
        duration=90.0,
    )
    assert res.position_error[-1000:].max() < 0.01


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"qelems": (0.1, 0.0, 1.0)}, "qelems must be 3 finite numbers > 0"),
        ({"relems": (1.0,)}, "relems must be 2 finite numbers > 0"),
        ({"v_max": -1.0}, "v_max must be finite and > 0"),
        ({"v_max": 1.0, "v_step": 0.01}, "v_step must be at least"),
        ({"w_max": 1.0, "w_nodes": 1}, "w_nodes must be an integer in"),
        ({"dt": 0.0}, "dt must be finite and > 0"),
    ],
)
def test_bad_arguments_name_the_argument(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        ltv(**kwargs)


def test_core_refuses_a_malformed_table() -> None:
    k = [[[1.0, 0.0, 0.0], [0.0, 1.0, 1.0]]] * 3
    with pytest.raises(ValueError, match="K must be one 2×3 matrix per grid node"):
        _core.law_ltv(-0.1, 0.1, 2, 0.0, 1.0, 1, k)
    with pytest.raises(ValueError, match="v_step must be finite and > 0"):
        _core.law_ltv(-0.1, 0.0, 3, 0.0, 1.0, 1, k)
    with pytest.raises(ValueError, match="nodes must be at most 64"):
        _core.law_ltv(-0.1, 0.1, 65, 0.0, 1.0, 1, k * 22)
    with pytest.raises(ValueError, match="K must be finite"):
        _core.law_ltv(-0.1, 0.1, 1, 0.0, 1.0, 1, [[[np.nan, 0.0, 0.0], [0.0, 1.0, 1.0]]])
