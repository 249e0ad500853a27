"""The batched scorer computes, run for run, the bits of ``ddmr.simulate`` scored alone.

``run_batch`` steps groups of runs that track the same trajectory in
lockstep, sharing one reference sample a step, and spreads the groups over
the cores; none of that may change a bit. Each run's metrics are compared
with ``ddmr.metrics.metrics`` of its own ``ddmr.simulate`` result (the same
core metrics over recorded arrays), field by field, exactly.
"""

from __future__ import annotations

import numpy as np
import pytest

import ddmr
from ddmr import Gains, Robot, controllers, trajectories
from ddmr.experiments.batch import Encoders, Run, run_batch
from ddmr.metrics import METRIC_NAMES, metrics

BURGER = Robot.turtlebot3_burger()
LIMITED = Robot(0.033, 0.08, 4.0)
FIG8 = trajectories.klancar_figure_eight()
CIRCLE = trajectories.circle(0.5, 0.15, center=(0.2, -0.1))
LINE = trajectories.line(0.2, heading=0.3)
DURATION = 3.0


def _runs() -> list[Run]:
    """Mixed trajectories (runs of one trajectory longer than a group, and
    interleaved ones), laws, robots, plants and start poses."""
    rng = np.random.default_rng(13)
    laws = [Gains.scheduled(0.9, 85.0), Gains.pole_placement(0.6, 2.0), controllers.kanayama()]
    runs = []
    for i in range(40):
        traj = FIG8 if i < 20 else (CIRCLE, LINE, FIG8)[i % 3]
        q0 = tuple(float(x) for x in rng.uniform(-0.2, 0.2, 3) + np.array([1.1, 0.8, 0.0]))
        robot = LIMITED if i % 4 == 0 else BURGER
        plant = BURGER.with_wheel_radius(0.034) if i % 5 == 0 else None
        runs.append(Run(traj, laws[i % 3], robot, q0, plant=plant))
    return runs


def _alone(run: Run, dtype: object) -> dict[str, object]:
    res = ddmr.simulate(
        run.trajectory,
        run.law,
        robot=run.robot,
        q0=run.q0,
        duration=DURATION,
        plant=run.plant,
        dtype=dtype,
    )
    m = metrics(res)
    return {name: getattr(m, name) for name in METRIC_NAMES}


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_batch_metrics_are_the_single_run_metrics_bit_for_bit(dtype):
    runs = _runs()
    table = run_batch(runs, DURATION, dtype=dtype, chunk=37)
    assert table["error"] == [None] * len(runs)
    for i, run in enumerate(runs):
        alone = _alone(run, dtype)
        for name in METRIC_NAMES:
            got = np.asarray(table[name][i], dtype=np.float64)
            want = np.asarray(alone[name], dtype=np.float64)
            assert got.tobytes() == want.tobytes(), f"run {i} {name}: {got} != {want}"


def test_grouping_and_chunking_change_no_bit():
    runs = _runs()
    noisy = Encoders(4096.0, 1.5, seed=7)
    runs += [Run(FIG8, Gains.scheduled(0.7, 40.0), BURGER, (1.1, 0.8, 0.1), encoders=noisy)] * 3
    whole = run_batch(runs, DURATION, chunk=len(runs))
    for chunk in (1, 5):
        part = run_batch(runs, DURATION, chunk=chunk)
        for name in METRIC_NAMES:
            assert np.asarray(part[name]).tobytes() == np.asarray(whole[name]).tobytes(), name
    # One run alone, or in the middle of others, is the same run.
    for i in (0, 21, len(runs) - 1):
        alone = run_batch([runs[i]], DURATION)
        for name in METRIC_NAMES:
            assert np.asarray(alone[name][0]).tobytes() == np.asarray(whole[name][i]).tobytes()


def test_a_failing_run_fails_alone():
    # A NaN wheel radius cannot be built; a non-finite start cannot either,
    # but the Python API refuses those before the binding. A run whose plant
    # diverges to non-finite poses fails at its step; its group goes on.
    bad = Run(FIG8, Gains.explicit(1e308, 1e308, 1e308), BURGER, (0.0, 0.0, 0.0))
    good = _runs()[:3]
    table = run_batch([good[0], bad, good[1], good[2]], DURATION)
    assert table["error"][0] is None and table["error"][2] is None
    assert table["error"][1] is not None and table["error"][1].startswith("step ")
    assert np.isnan(table["final_position"][1])
    ref = run_batch(good, DURATION)
    for name in METRIC_NAMES:
        assert np.asarray(table[name][2]).tobytes() == np.asarray(ref[name][1]).tobytes()
