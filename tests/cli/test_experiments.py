"""Controllers, metrics, batched sweeps and the experiment commands."""

import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import ddmr
from ddmr import Gains, Robot, controllers, trajectories
from ddmr.cli import main
from ddmr.experiments import compare, paper
from ddmr.experiments.batch import Run, row, run_batch

UNLIMITED = Robot(0.033, 0.080)
REFERENCES = {
    "circle": (trajectories.circle(1.0, 0.2), (1.05, -0.1, 1.8)),
    "figure-eight": (trajectories.klancar_figure_eight(), (1.1, 0.8, 0.0)),
    "lemniscate": (trajectories.lemniscate(a=1.0, period=40.0), (1.05, 0.1, 1.3)),
}
LAWS = {
    "eq17": Gains.pole_placement(0.7, 2.0),
    "scheduled": Gains.scheduled(0.9, 85.0),
    "kanayama": controllers.kanayama(),
    "ramsete": controllers.ramsete(),
}


@pytest.mark.slow
@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("ref", REFERENCES)
def test_each_law_converges_on_each_reference_without_limits(law, ref):
    traj, q0 = REFERENCES[ref]
    res = ddmr.simulate(traj, LAWS[law], robot=UNLIMITED, q0=q0, duration=120.0)
    assert res.position_error[0] > 0.05
    # Down to the zero-order-hold residual (below 2 % of the initial 0.1 m
    # offset) and staying there over the last 30 s.
    assert res.position_error[-3000:].max() < 2e-3
    assert np.abs(res.e[-3000:, 2]).max() < 1e-2
    assert res.time_saturated == 0.0


def _error_model(v_r, w_r):
    """Eq. (15): the error model linearised at constant (v_r, ω_r), ė = A·e − B·u."""
    a = np.array([[0.0, w_r, 0.0], [-w_r, 0.0, v_r], [0.0, 0.0, 0.0]])
    b = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
    return a, b


def test_placed_gain_places_the_eq_17_poles_and_converges():
    """Whatever K the pole placer picks, the sampled loop is its linearisation.

    B has rank 2, so infinitely many K place these poles, and which one a
    library returns (and so how long its transient is) is the library's
    choice. What holds for any of them: the poles of A − B·K are eq. (17)'s,
    and near the reference the simulated error follows the exact
    zero-order-hold discretisation of the linear model with that K,
    e_{k+1} = Φ·e_k, Φ = e^{A·dt} − ∫₀^dt e^{A·s} ds·B·K, up to terms of
    second order in the error. The horizon for "converged" comes from Φ's
    own spectral radius and eigenvector condition number, not a constant.
    """
    from scipy.linalg import expm

    v_r, w_r, dt = 0.01, 0.02, 0.01
    law = controllers.placed(0.6, 2.0, v_r, w_r)
    k = np.array(law.params["K"])
    a, b = _error_model(v_r, w_r)
    poles = np.sort_complex(np.linalg.eigvals(a - b @ k))
    np.testing.assert_allclose(poles, ddmr.desired_poles(0.6, 2.0), atol=1e-9)

    # Exact ZOH of ė = A·e + u_fb with u_fb = −B·K·e held over each step.
    aug = np.zeros((5, 5))
    aug[:3, :3], aug[:3, 3:] = a, -b
    m = expm(aug * dt)
    phi = m[:3, :3] + m[:3, 3:] @ k
    lam, vec = np.linalg.eig(phi)
    rho, kappa = np.abs(lam).max(), np.linalg.cond(vec)
    assert rho < 1.0, f"the sampled loop with this K is unstable (ρ = {rho})"

    # The horizon: where the linear bound κ·ρ^k·|e0| falls below 1e-6·|e0|.
    steps = math.ceil(math.log(1e-6 / kappa) / math.log(rho))
    ref = trajectories.constant(v_r, w_r)

    def deviation(delta):
        """Largest |e_sim − Φ^k·e0| relative to max |Φ^k·e0|, and |e_sim(T)|/δ."""
        res = ddmr.simulate(ref, law, robot=UNLIMITED, q0=(0.0, 0.0, delta), duration=steps * dt)
        e_lin = np.empty_like(res.e)
        e_lin[0] = res.e[0]
        for i in range(1, len(e_lin)):
            e_lin[i] = phi @ e_lin[i - 1]
        scale = np.abs(e_lin).max()
        return np.abs(res.e - e_lin).max() / scale, np.abs(res.e[-1]).max() / delta

    # Small heading offsets: the simulated loop is the linear one up to
    # second-order terms, so the relative deviation grows with the offset
    # in proportion (10× offset → about 10× deviation)...
    small, final_small = deviation(1e-5)
    large, final_large = deviation(1e-4)
    assert small < 1e-3
    assert 5.0 < large / small < 20.0
    # ...and it has converged by the horizon that Φ predicts.
    assert final_small < 2e-6 and final_large < 2e-6


def test_paper_law_with_its_own_matrix_is_bit_identical():
    gains = Gains.pole_placement(0.6, 2.0)
    v_r, w_r = 0.01, 0.02
    k1, k2, k3 = gains.at(v_r, w_r)
    as_matrix = controllers.matrix_gain([[k1, 0.0, 0.0], [0.0, k2, k3]])
    ref = trajectories.constant(v_r, w_r)
    a = ddmr.simulate(ref, gains, robot=UNLIMITED, q0=paper.START, duration=5.0)
    b = ddmr.simulate(ref, as_matrix, robot=UNLIMITED, q0=paper.START, duration=5.0)
    # Same arithmetic up to the zero terms of K·e, which add exact zeros.
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-15)


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: controllers.kanayama(kx=0.0), r"^kx must be finite and > 0"),
        (lambda: controllers.ramsete(b=-1.0), r"^b must be finite and > 0"),
        (lambda: controllers.ramsete(zeta=2.0), r"^zeta must be in \(0, 1\]"),
        (lambda: controllers.matrix_gain(np.ones((3, 2))), r"^K must have shape \(2, 3\)"),
        (lambda: controllers.matrix_gain([[1, 2, math.nan], [0, 0, 0]]), r"^K must be finite"),
    ],
)
def test_bad_law_parameters(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_metrics_agree_with_numpy_on_a_recorded_run():
    traj = trajectories.figure_eight(period=60.0)
    res = ddmr.simulate(
        traj, LAWS["eq17"], robot=Robot.turtlebot3_burger(), q0=(1.1, 0.8, 0), duration=60
    )
    m = res.metrics()
    pos = res.position_error
    head = np.abs(res.e[:, 2])
    t = res.t
    assert m.iae_position == pytest.approx(np.trapezoid(pos, t), rel=1e-12)
    assert m.ise_position == pytest.approx(np.trapezoid(pos**2, t), rel=1e-12)
    assert m.itae_position == pytest.approx(np.trapezoid(t * pos, t), rel=1e-12)
    assert m.rms_position == pytest.approx(np.sqrt(np.mean(pos**2)), rel=1e-12)
    assert m.max_position == pos.max()
    assert m.iae_heading == pytest.approx(np.trapezoid(head, t), rel=1e-12)
    assert m.rms_heading == pytest.approx(np.sqrt(np.mean(head**2)), rel=1e-12)
    np.testing.assert_allclose(m.mean_e, res.e.mean(axis=0), rtol=1e-12, atol=1e-18)
    world = res.q_ref - res.q
    world[:, 2] = ddmr.wrap_angle(world[:, 2])
    np.testing.assert_allclose(m.mean_world, world.mean(axis=0), rtol=1e-12, atol=1e-18)
    assert m.time_saturated == pytest.approx(res.time_saturated)
    assert m.peak_wheel_speed == np.abs(res.wheel).max()
    band = max(0.02 * pos.max(), 1e-9)
    last_out = np.nonzero(pos > band)[0][-1]
    assert last_out < len(pos) - 1, "this run settles"
    assert m.settling_position == pytest.approx((last_out + 1) * res.dt)
    assert 0 < m.time_saturated < 5


def test_batch_scores_equal_single_runs():
    runs = [
        Run(*REFERENCES["circle"][:1], law, Robot.turtlebot3_burger(), REFERENCES["circle"][1])
        for law in LAWS.values()
    ]
    table = run_batch(runs, duration=10.0)
    for i, r in enumerate(runs):
        single = ddmr.simulate(r.trajectory, r.law, robot=r.robot, q0=r.q0, duration=10.0)
        assert row(table, i) == single.metrics()
    # Chunking changes nothing.
    assert (
        run_batch(runs, duration=10.0, chunk=1)["rms_position"].tolist()
        == table["rms_position"].tolist()
    )


def test_batch_reports_a_refused_run_and_scores_the_others():
    good = Run(trajectories.line(0.1), Gains.scheduled(0.7, 1.0), UNLIMITED, (0.0, 0.1, 0.0))
    bad = Run(trajectories.line(0.1), Gains.explicit(3e38, 1, 1), UNLIMITED, (-0.01, 0, 0))
    table = run_batch([good, bad, good], duration=1.0, dtype=np.float32)
    assert table["error"][0] is None and table["error"][2] is None
    assert table["error"][1].startswith("step 1:")
    assert math.isnan(table["final_position"][1])
    assert table["final_position"][0] == table["final_position"][2] < 0.1


def test_batch_rejects_bad_arguments():
    good = Run(trajectories.line(0.1), Gains.scheduled(0.7, 1.0), UNLIMITED, (0.0, 0.1, 0.0))
    with pytest.raises(ValueError, match=r"^runs must hold at least one Run"):
        run_batch([], duration=1.0)
    with pytest.raises(ValueError, match=r"^duration must be finite and > 0"):
        run_batch([good], duration=-1.0)
    with pytest.raises(ValueError, match=r"^runs\[0\].q0 must be a sequence of 3 finite"):
        run_batch([Run(good.trajectory, good.law, good.robot, (0, 0, math.inf))], duration=1.0)


def test_paper_reproduction_runs_every_row_and_variant():
    records = paper.reproduce(duration=20.0)
    assert len(records) == (len(paper.TABLE1) + len(paper.TABLE2)) * len(paper.VARIANTS)
    eq17 = [r for r in records if r["variant"] == "eq. (17)"]
    # The design's gains: k1 = k3 = 2ζω_n, k2 = (ω_n² − ω_r²)/|v_r|.
    for r in eq17:
        assert r["k1"] == pytest.approx(2 * r["zeta"] * r["omega_n"]) == r["k3"]
        assert r["k2"] == pytest.approx((r["omega_n"] ** 2 - 0.02**2) / 0.01)
        assert r["final_position"] < 1e-6
    stated = [r for r in records if r["variant"] == "paper gains"]
    assert all((r["k1"], r["k2"], r["k3"]) == r["paper_k"] for r in stated)


def test_sweep_paper_command_writes_tables_plots_and_markdown(tmp_path, capsys):
    md = tmp_path / "docs" / "paper.md"
    assert (
        main(
            [
                "sweep",
                "--paper",
                "--csv",
                str(tmp_path / "p.csv"),
                "--json",
                str(tmp_path / "p.json"),
                "--plots",
                str(tmp_path / "img"),
                "--markdown",
                str(md),
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "paper Δx, Δy, Δθ" in out and "average Δt" in out
    assert "0.0004, 0.0001, -0.0004" in out  # the paper's ζ = 0.6 row
    data = json.loads((tmp_path / "p.json").read_text())
    assert len(data["records"]) == 30 and "interpretation" in data["meta"]
    assert (tmp_path / "p.csv").read_text().count("\n") == 31
    text = md.read_text()
    for png in ("paper-paths", "paper-errors", "paper-wheels", "paper-poles"):
        assert (tmp_path / "img" / f"{png}.png").stat().st_size > 10_000
        assert f"](../img/{png}.png)" in text


@pytest.mark.slow
def test_sweep_grid_of_10000_runs(capsys):
    assert main(["sweep", "--zeta", "0.1:1:100", "--omega-n", "0.5:5:100", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("10000 runs × 2001 samples")
    assert "best 5 by rms_position" in out


@pytest.mark.slow
def test_compare_ranks_every_law_on_every_metric():
    records = compare.run(duration=20.0)
    laws = {r["law"] for r in records}
    assert laws == {
        "paper, eq. (17)",
        "paper, scheduled",
        "Kanayama",
        "RAMSETE",
        "placed K",
        "LTV (LQR)",
    }
    scenarios = {(r["reference"], r["condition"], r["offset"]) for r in records}
    assert len(scenarios) == 3 * len(compare.CONDITIONS) * len(compare.OFFSETS)
    limited = [r for r in records if r["condition"] != "unlimited"]
    assert all(r["peak_wheel_speed"] <= 0.22 / 0.033 * (1 + 1e-12) for r in limited)
    assert any(r["time_saturated"] > 0 for r in limited)
    unlimited = [r for r in records if r["condition"] == "unlimited"]
    assert all(r["time_saturated"] == 0 for r in unlimited)
    for metric in compare.RANKED:
        ranked = compare.ranking(records, metric)
        assert {law for law, _, _ in ranked} == laws
        ranks = [rank for _, rank, _ in ranked]
        assert ranks == sorted(ranks)
        # Mean ranks over n laws average to (n + 1) / 2.
        assert np.mean(ranks) == pytest.approx((len(laws) + 1) / 2)


def test_encoder_feedback_sees_odometry_not_the_truth():
    from ddmr.experiments.batch import Encoders

    line = trajectories.line(0.1)
    gains = Gains.scheduled(0.9, 85.0)
    base = Run(line, gains, UNLIMITED, (0.0, 0.0, 0.0))
    fine = Encoders(cpr=1e9, noise_counts=0.0)
    # Wheels 3 % larger than the model: odometry under-reads the distance by
    # 3 %, the controller keeps its belief on the reference, and the true
    # robot ends 3 % of the 2 m driven (6 cm) ahead.
    plant = UNLIMITED.with_wheel_radius(0.033 * 1.03)
    drift = Run(line, gains, UNLIMITED, (0.0, 0.0, 0.0), plant=plant, encoders=fine)
    noisy = Run(line, gains, UNLIMITED, (0.0, 0.0, 0.0), encoders=Encoders(8192, 2.0, seed=1))
    other = Run(line, gains, UNLIMITED, (0.0, 0.0, 0.0), encoders=Encoders(8192, 2.0, seed=2))
    t = run_batch(
        [base, Run(line, gains, UNLIMITED, (0, 0, 0), encoders=fine), drift, noisy, noisy, other],
        20.0,
    )
    assert t["final_position"][0] < 1e-12
    assert t["final_position"][1] < 1e-6  # ideal encoders: odometry is the truth
    assert t["final_position"][2] == pytest.approx(0.03 * 2.0, rel=0.05)
    assert 1e-6 < t["final_position"][3] < 1e-2  # noise: a small random walk
    assert t["final_position"][3] == t["final_position"][4], "seeded: a run repeats exactly"
    assert t["final_position"][3] != t["final_position"][5]
    with pytest.raises(
        ValueError, match=r"runs\[0\]\.encoders\.noise_counts must be finite and >= 0"
    ):
        run_batch([Run(line, gains, UNLIMITED, (0, 0, 0), encoders=Encoders(8192, -1.0))], 1.0)


@given(
    n_cols=st.integers(1, 14),
    n_rows=st.integers(0, 6),
    keys=st.integers(0, 3),
    cell=st.text(alphabet="abc0123456789.-", min_size=1, max_size=18),
)
def test_a_wide_table_wraps_into_blocks_that_fit_and_keep_every_cell(n_cols, n_rows, keys, cell):
    from ddmr.experiments import report

    headers = [f"col{i}" for i in range(n_cols)]
    rows = [[f"{cell}{r}{i}" for i in range(n_cols)] for r in range(n_rows)]
    text = report.text_table(headers, rows, keys=keys)
    blocks = text.split("\n\n")
    lead = headers[: min(keys, n_cols)]
    seen: list[str] = []
    for b in blocks:
        lines = b.split("\n")
        assert len(lines) == n_rows + 2
        names = lines[0].split()
        assert names[: len(lead)] == lead  # each block led by the key columns
        seen += [h for h in names if h not in lead]
        width = max(len(line) for line in lines)
        if len(names) > len(lead) + 1:  # a block of one column may be wider than any limit
            assert width <= report.TABLE_WIDTH
    assert lead + seen == headers  # every column once, in order
    assert report.text_table(headers, rows, keys=keys, width=0).count("\n\n") == 0
