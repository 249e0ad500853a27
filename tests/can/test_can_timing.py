"""The fixed-rate loop's deadline arithmetic and statistics, on a fake clock
(no assertion here depends on how fast this machine is)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ddmr.can.timing import FixedRateLoop


def drive(loop: FixedRateLoop, lateness: list[float], work: list[float]) -> list[int]:
    """Runs ticks that start ``lateness`` after their deadline and work ``work`` s."""
    ks = []
    for late, w in zip(lateness, work):
        start = loop.deadline + late
        ks.append(loop.k)
        loop.begin(start)
        loop.end(start + w)
    return ks


@given(
    st.lists(st.tuples(st.floats(0, 0.004), st.floats(0, 0.004)), min_size=2, max_size=300),
    st.floats(0, 1e6),
)
def test_deadlines_are_absolute_so_lateness_never_accumulates(ticks, t0) -> None:
    loop = FixedRateLoop(0.01, clock=lambda: t0)
    loop.start()
    ks = drive(loop, [a for a, _ in ticks], [b for _, b in ticks])
    # Work always fits the period: every tick runs, none overruns.
    assert ks == list(range(len(ticks)))
    assert loop.overruns == 0 and loop.skipped == 0
    assert loop.deadline == t0 + len(ticks) * 0.01
    s = loop.stats()
    assert s.ticks == len(ticks)
    assert math.isclose(s.drift, ticks[-1][0], abs_tol=1e-6)  # only the last tick's lateness


def test_overruns_run_the_next_tick_late_and_skip_only_whole_periods() -> None:
    loop = FixedRateLoop(0.01, clock=lambda: 0.0)
    loop.start()
    # Tick 0 works 15 ms: tick 1 starts at once (late), nothing skipped.
    loop.begin(0.0)
    loop.end(0.015)
    assert (loop.k, loop.overruns, loop.skipped) == (1, 1, 0)
    loop.begin(0.015)
    # Tick 1 works until 43 ms: deadlines 20 and 30 ms passed, tick 4 (40 ms) runs next.
    loop.end(0.043)
    assert (loop.k, loop.overruns, loop.skipped) == (4, 2, 2)
    loop.begin(0.043)
    loop.end(0.044)
    assert loop.k == 5 and loop.t == pytest.approx(0.05)


def test_jitter_and_lateness_statistics() -> None:
    loop = FixedRateLoop(0.01, clock=lambda: 100.0)
    loop.start()
    late = [0.0, 0.001, 0.0, 0.003, 0.0]
    drive(loop, late, [0.0] * 5)
    s = loop.stats()
    periods = np.diff(np.array(late) + np.arange(5) * 0.01)
    jitter = np.abs(periods - 0.01)
    assert s.jitter_max == pytest.approx(jitter.max())
    assert s.jitter_p50 == pytest.approx(np.median(jitter))
    assert s.lateness_max == pytest.approx(0.003)
    assert s.lateness_p50 == pytest.approx(0.0)
    assert s.mean_period == pytest.approx(0.01)
    assert "5 ticks at 100 Hz" in s.describe()


@pytest.mark.parametrize("dt", [0.0, -0.01, math.inf, math.nan])
def test_bad_dt(dt: float) -> None:
    with pytest.raises(ValueError, match="dt must be finite and > 0"):
        FixedRateLoop(dt)
