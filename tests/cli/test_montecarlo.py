"""Monte-Carlo sweeps: the draws, their independence from chunking and workers, Dask.

Truth here is numpy's own ``SeedSequence.spawn`` (the streams), the
distributions asked for (tests with bounds from those distributions at a
fixed seed, never from a previous run), ``ddmr.simulate`` of the drawn
configuration (a path that shares no code with the batch), and the same
sweep run in this process (for Dask).
"""

from __future__ import annotations

import math
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

import ddmr
from ddmr import Gains, Robot, trajectories
from ddmr.cli import main
from ddmr.experiments import montecarlo as mc
from ddmr.experiments.batch import Encoders, Run, row, run_batch
from ddmr.metrics import METRIC_NAMES

ROBOT = Robot(0.033, 0.080)
CIRCLE = trajectories.circle(1.0, 0.2)
START = (1.05, -0.1, 1.8)
SPREADS = mc.Spreads(
    radius_error=0.02,
    separation_error=0.03,
    offset_position=0.05,
    offset_heading=0.1,
    encoder_cpr=8192,
    encoder_noise=2.0,
)
GAINS = (Gains.pole_placement(0.7, 2.0), Gains.scheduled(0.9, 85.0))


def _sweep(draws: int, seed: int = 7, spreads: mc.Spreads = SPREADS, **kw) -> mc.Sweep:
    args = {"trajectory": CIRCLE, "gains": GAINS, "robot": ROBOT, "q0": START}
    args.update(kw)
    return mc.Sweep(spreads=spreads, seed=seed, draws=draws, duration=2.0, dt=0.01, **args)


def _assert_same(a: dict, b: dict, rows: slice = slice(None)) -> None:
    """Every column, bit for bit (NaN equal to NaN), over ``rows`` of ``a``."""
    assert a.keys() == b.keys()
    for k in a:
        if k == "error":
            assert a[k][rows] == b[k], k
        else:
            assert np.array_equal(a[k][rows], b[k], equal_nan=True), k
            assert a[k].dtype == b[k].dtype, k


def test_each_draw_is_the_spawned_child_of_the_seed():
    children = np.random.SeedSequence(12345).spawn(40)
    for i in (0, 1, 17, 39):
        want = np.random.Generator(np.random.PCG64(children[i])).standard_normal(8)
        assert np.array_equal(mc.stream(12345, i).standard_normal(8), want)


def test_the_draws_of_a_run_do_not_depend_on_the_block_that_draws_them():
    whole = mc.draw(3, 0, 100, SPREADS)
    for a, b in ((0, 1), (37, 64), (99, 100)):
        part = mc.draw(3, a, b, SPREADS)
        for k in whole:
            assert np.array_equal(part[k], whole[k][a:b]), k


def test_a_spread_switched_on_leaves_the_other_draws_as_they_were():
    one = mc.draw(5, 0, 50, mc.Spreads(radius_error=0.02))
    both = mc.draw(5, 0, 50, mc.Spreads(radius_error=0.02, offset_heading=0.1))
    assert np.array_equal(one["radius_scale"], both["radius_scale"])
    assert np.array_equal(one["encoder_seed"], both["encoder_seed"])
    assert not one["dtheta0"].any() and both["dtheta0"].all()


def test_the_draws_have_the_distributions_asked_for():
    """Fixed seed, 20 000 draws; every bound is a 1e-6 tail of the statistic's own law."""
    n = 20_000
    d = mc.draw(2026, 0, n, SPREADS)
    s = SPREADS
    z = {
        "radius": (d["radius_scale"] - 1) / s.radius_error,
        "separation": (d["separation_scale"] - 1) / s.separation_error,
        "x": d["dx0"] / s.offset_position,
        "y": d["dy0"] / s.offset_position,
        "theta": d["dtheta0"] / s.offset_heading,
    }
    ks_bound = stats.kstwo.ppf(1 - 1e-6, n)
    tail = stats.norm.isf(0.5e-6)  # two-sided 1e-6 for an asymptotically normal statistic
    for name, v in z.items():
        assert stats.kstest(v, "norm").statistic < ks_bound, name
        assert abs(v.mean()) < tail / math.sqrt(n), name
        assert abs(v.var() - 1) < tail * math.sqrt(2 / n), name
    names = list(z)
    for i, a in enumerate(names):  # independent: no correlation between any two
        for b in names[i + 1 :]:
            assert abs(np.corrcoef(z[a], z[b])[0, 1]) < tail / math.sqrt(n), (a, b)
    u = d["encoder_seed"].astype(np.float64) / 2.0**64  # uniform on [0, 1)
    assert stats.kstest(u, "uniform").statistic < ks_bound
    assert len(np.unique(d["encoder_seed"])) == n


def test_zero_spreads_are_the_nominal_run():
    sw = _sweep(3, spreads=mc.Spreads())
    table = mc.sweep(sw)
    for j, law in enumerate(GAINS):
        single = ddmr.simulate(CIRCLE, law, robot=ROBOT, q0=START, duration=2.0, dt=0.01)
        for draw in range(3):
            assert row(table, draw * len(GAINS) + j) == single.metrics()


def test_each_row_is_the_run_its_draws_describe():
    """Rebuilt from its own columns and run by ddmr.simulate, a row scores the same."""
    table = mc.sweep(_sweep(4, spreads=mc.Spreads(0.05, 0.1, 0.1, 0.2)))
    assert np.all(table["radius_scale"] != 1.0)
    for j in (0, 3, 6):
        plant = Robot(
            ROBOT.wheel_radius * table["radius_scale"][j],
            ROBOT.half_track * table["separation_scale"][j],
        )
        q0 = tuple(s + table[k][j] for s, k in zip(START, ("dx0", "dy0", "dtheta0")))
        single = ddmr.simulate(
            CIRCLE, GAINS[table["gain"][j]], robot=ROBOT, q0=q0, plant=plant, duration=2.0
        )
        assert row(table, j) == single.metrics()


def test_encoder_draws_reach_the_encoders():
    """The same draws with and without encoder noise: only the feedback changes."""
    quiet = mc.sweep(_sweep(5, spreads=mc.Spreads(encoder_cpr=8192)))
    noisy = mc.sweep(_sweep(5, spreads=mc.Spreads(encoder_cpr=8192, encoder_noise=5.0)))
    truth = mc.sweep(_sweep(5, spreads=mc.Spreads()))
    assert not np.array_equal(quiet["rms_position"], truth["rms_position"])
    assert not np.array_equal(noisy["rms_position"], quiet["rms_position"])
    # A row's encoder seed is the one its run used: rebuilt alone, it scores the same.
    j = 7
    plant = Robot(ROBOT.wheel_radius, ROBOT.half_track)
    enc = Encoders(8192, 5.0, int(noisy["encoder_seed"][j]))
    alone = run_batch([Run(CIRCLE, GAINS[j % 2], ROBOT, START, plant, enc)], 2.0, 0.01)
    assert row(alone, 0) == row(noisy, j)


@pytest.mark.parametrize("chunk", [1, 7, 50, 10_000])
def test_chunking_changes_nothing(chunk):
    sw = _sweep(25)
    _assert_same(mc.sweep(sw, chunk=chunk), mc.sweep(sw, chunk=64))


def test_the_first_k_runs_of_n_are_a_sweep_of_k():
    big = mc.sweep(_sweep(60), chunk=17)
    small = mc.sweep(_sweep(13), chunk=5)
    _assert_same(big, small, slice(0, 13 * len(GAINS)))
    assert big["run"].tolist() == list(range(60 * len(GAINS)))


def test_same_seed_same_sweep_other_seed_other_draws():
    a, b = mc.sweep(_sweep(20, seed=1)), mc.sweep(_sweep(20, seed=1))
    _assert_same(a, b)
    c = mc.sweep(_sweep(20, seed=2))
    for k in mc.DRAW_NAMES:
        assert not np.intersect1d(a[k], c[k]).size, k
    assert not np.array_equal(a["final_position"], c["final_position"])


def test_a_sweep_pickles_small_and_comes_back_the_same():
    path = trajectories.sampled([0, 2, 4, 6], [0, 0.4, 0.8, 1.0], [0, 0.1, 0.0, -0.2])
    for ref in (CIRCLE, path):
        sw = _sweep(6, trajectory=ref, q0=(0.0, 0.05, 0.0))
        data = pickle.dumps(sw)
        assert len(data) < 2_000
        _assert_same(mc.sweep(pickle.loads(data)), mc.sweep(sw))


def test_summary_against_numpy():
    table = mc.sweep(_sweep(40))
    table["error"][2] = "step 3: refused"  # as the scorer reports a refused run
    table["final_position"][2] = math.nan
    s = mc.summary(table, len(GAINS), fail_above=0.03)
    assert [x["runs"] for x in s] == [40, 40]
    final = table["final_position"][0::2]
    assert s[0]["failures"] == 1 + int(np.sum(final[1:] > 0.03))
    finished = np.delete(final, 1)
    assert s[0]["final_position"]["p95"] == np.percentile(finished, 95)
    assert s[0]["final_position"]["mean"] == finished.mean()
    assert s[1]["rms_position"]["max"] == table["rms_position"][1::2].max()


def test_output_files_hold_every_row_in_order(tmp_path):
    table = mc.sweep(_sweep(9))
    mc.write(tmp_path / "mc.npz", table)
    mc.write(tmp_path / "mc.csv", table)
    z = np.load(tmp_path / "mc.npz")
    csv = np.genfromtxt(tmp_path / "mc.csv", delimiter=",", names=True, dtype=None)
    assert z["run"].tolist() == csv["run"].tolist() == list(range(18))
    for k in ("final_position", "rms_heading", "radius_scale"):
        assert np.array_equal(z[k], table[k])
        assert np.array_equal(csv[k], table[k])  # repr: every digit
    assert np.array_equal(z["mean_e_3"], table["mean_e"][:, 2])
    assert z["encoder_seed"].tolist() == table["encoder_seed"].tolist()


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"radius_error": -0.1}, r"^radius_error must be in \[0, 0.1\], got -0.1"),
        ({"radius_error": 0.11}, r"^radius_error must be in \[0, 0.1\], got 0.11"),
        ({"separation_error": math.nan}, r"^separation_error must be in \[0, 0.1\]"),
        ({"offset_position": math.inf}, r"^offset_position must be finite and >= 0 m"),
        ({"offset_heading": -1}, r"^offset_heading must be finite and >= 0 rad"),
        ({"encoder_noise": 1.0}, r"^encoder_noise needs encoder_cpr"),
        ({"encoder_cpr": 0.5}, r"^encoder_cpr must be finite and >= 1, got 0.5"),
    ],
)
def test_bad_spreads(kw, message):
    with pytest.raises(ValueError, match=message):
        mc.Spreads(**kw)


def test_bad_sweeps():
    with pytest.raises(ValueError, match=r"^seed must be an int >= 0"):
        _sweep(3, seed=-1)
    with pytest.raises(ValueError, match=r"^draws must be an int >= 1"):
        _sweep(0)
    with pytest.raises(ValueError, match=rf"at most {mc.MAX_RUNS} runs"):
        _sweep(mc.MAX_RUNS)
    with pytest.raises(ValueError, match=r"^chunk must be an int >= 1"):
        mc.sweep(_sweep(3), chunk=0)
    with pytest.raises(ValueError, match=r"^fail_above must be finite and > 0 m"):
        mc.summary(mc.sweep(_sweep(1)), 2, 0.0)


# --- Dask ------------------------------------------------------------------------------


def test_a_sweep_on_a_local_dask_cluster_is_the_sweep_run_here():
    """Two worker processes, blocks of another size: the same table, bit for bit."""
    pytest.importorskip("distributed")
    from ddmr.experiments import cluster

    sw = _sweep(150)
    here = mc.sweep(sw, chunk=1000)
    with cluster.client(workers=2) as c:
        assert len(c.scheduler_info()["workers"]) == 2
        there = mc.sweep(sw, chunk=23, mapper=cluster.dask_mapper(c))
    _assert_same(here, there)


# --- the command ---------------------------------------------------------------------

MC_ARGS = [
    "sweep",
    "--monte-carlo",
    "30",
    "--zeta",
    "0.6,0.8",
    "--trajectory",
    "circle",
    "--duration",
    "1",
    "--radius-error",
    "0.03",
    "--offset-heading",
    "0.2",
    "--no-progress",
]


def test_the_command_prints_a_row_per_gain_point_and_writes_every_run(tmp_path, capsys):
    out = tmp_path / "runs.npz"
    assert main([*MC_ARGS, "--seed", "4", "--output", str(out)]) == 0
    text = capsys.readouterr().out
    assert text.startswith("30 draws × 2 gain points = 60 runs × 101 samples (seed 4,")
    table = np.load(out)
    lines = text.splitlines()
    head = next(i for i, line in enumerate(lines) if line.startswith("zeta"))
    rows = [line.split() for line in lines[head + 2 : head + 4]]
    assert [r[:2] for r in rows] == [["0.6", "2"], ["0.8", "2"]]
    for g, r in enumerate(rows):
        final = table["final_position"][table["gain"] == g]
        assert float(r[2]) == pytest.approx(np.mean(~(final <= 0.01)), abs=5e-4)
        assert float(r[3]) == pytest.approx(final.mean(), rel=5e-3)  # printed to 3 digits
    want = mc.sweep(
        mc.Sweep(
            trajectories.circle(1.0, 0.2),
            (Gains.pole_placement(0.6, 2.0), Gains.pole_placement(0.8, 2.0)),
            ROBOT,
            (1.1, -0.1, 1.7),
            mc.Spreads(radius_error=0.03, offset_heading=0.2),
            4,
            30,
            1.0,
        )
    )
    for k in ("final_position", "radius_scale", "dtheta0"):
        assert np.array_equal(table[k], want[k]), k


def test_the_command_takes_a_path_file(tmp_path, capsys):
    path = tmp_path / "path.csv"
    t = np.linspace(0, 4, 41)
    np.savetxt(path, np.c_[t, 0.1 * t, 0.02 * t**2], delimiter=",", header="t,x,y", comments="")
    argv = ["sweep", "--monte-carlo", "5", "--zeta", "0.7", "--duration", "2", "--no-progress"]
    assert main([*argv, "--trajectory", str(path), "--offset-position", "0.02"]) == 0
    assert "5 draws × 1 gain points = 5 runs × 201 samples" in capsys.readouterr().out


def test_the_command_on_a_local_cluster_writes_the_local_table(tmp_path, capsys):
    pytest.importorskip("distributed")
    here, there = tmp_path / "here.csv", tmp_path / "there.csv"
    assert main([*MC_ARGS, "--output", str(here), "--chunk", "60"]) == 0
    assert "on this process" in capsys.readouterr().out
    argv = [*MC_ARGS, "--output", str(there), "--chunk", "7", "--cluster", "local"]
    assert main([*argv, "--workers", "2"]) == 0
    assert "(2 workers)" in capsys.readouterr().out
    assert here.read_bytes() == there.read_bytes()


@pytest.mark.slow
def test_the_benchmark_still_runs_and_finds_dask_and_local_identical(tmp_path):
    """benches/montecarlo_dask.py, briefly: it exits non-zero if the tables differ."""
    pytest.importorskip("distributed")
    bench = Path(__file__).resolve().parents[2] / "benches" / "montecarlo_dask.py"
    small = ["--runs", "300", "--chunk", "70", "--rounds", "1", "--round-runs", "140"]
    r = subprocess.run(
        [sys.executable, str(bench), *small, "--prefix", "90"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "first 90 runs of the Dask sweep vs a local sweep of 90: 27/27 columns equal" in r.stdout
    assert "all 300 runs, Dask vs this process: 27/27 columns equal" in r.stdout


@pytest.mark.parametrize(
    "spreads",
    [
        mc.Spreads(),
        mc.Spreads(offset_position=0.1, offset_heading=0.3),
        mc.Spreads(radius_error=0.02, separation_error=0.03),
        mc.Spreads(encoder_cpr=4096.0, encoder_noise=1.0),
        mc.Spreads(0.02, 0.03, 0.1, 0.3, encoder_cpr=2048.0, encoder_noise=0.5),
    ],
    ids=["nominal", "start offsets", "plant", "encoders", "all"],
)
def test_sweeps_through_simulate_batch_are_run_batch_bit_for_bit(spreads):
    """``score`` goes through ``simulate_batch``'s path, one call a gain
    point, the draws' plants and encoder seeds as arrays; its table is
    ``run_batch``'s over ``build_runs`` (a ``Run`` a draw), column for
    column, bit for bit (rows not starting at a draw's first gain point
    included)."""
    sw = _sweep(7, spreads=spreads)
    start, stop = 2, 7 * len(GAINS) - 1
    got = mc.score(sw, start, stop)
    g = len(GAINS)
    first, last = start // g, (stop - 1) // g + 1
    d = mc.draw(sw.seed, first, last, sw.spreads)
    want = run_batch(mc.build_runs(sw, d, first, start, stop), sw.duration, sw.dt)
    for name in (*METRIC_NAMES, "error"):
        a, b = got[name], want[name]
        if name == "error":
            assert list(a) == list(b)
        else:
            assert a.dtype == b.dtype and a.shape == b.shape, name
            assert a.tobytes() == b.tobytes(), name
