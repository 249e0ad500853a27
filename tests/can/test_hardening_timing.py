"""The fixed-rate loop's statistics stay in bounded memory however long it
runs, and their quantiles stay within the histogram's stated error of the
exact ones (NumPy's percentile over every value, kept here by the test)."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

from ddmr.can.timing import FixedRateLoop, Series

N = Series.EXACT * 2  # well past the switch from exact values to the histogram


def signal(n: int, seed: int = 7) -> np.ndarray:
    """Lateness-like values: mostly tens of µs, a heavy tail, exact zeros
    (a tick on its deadline) and a few negatives (a clock read early)."""
    rng = np.random.default_rng(seed)
    x = rng.lognormal(mean=np.log(50e-6), sigma=1.0, size=n)
    x[rng.random(n) < 0.05] = 0.0
    neg = rng.random(n) < 0.02
    x[neg] = -x[neg]
    return x


@pytest.fixture(scope="module")
def long_series() -> tuple[np.ndarray, Series]:
    x = signal(N)
    s = Series()
    for v in x.tolist():
        s.add(v)
    return x, s


@pytest.mark.parametrize("p", [0, 1, 25, 50, 90, 99, 99.9, 100])
def test_quantiles_of_a_long_series_are_within_the_bin_ratio(p, long_series):
    x, s = long_series
    truth = float(np.percentile(x, p, method="closest_observation"))
    got = s.quantile(p)
    assert got == pytest.approx(truth, rel=Series.RATIO - 1, abs=Series.SMALLEST)
    assert s.max == x.max() and s.min == x.min()
    assert s.mean == pytest.approx(x.mean(), rel=1e-9)
    assert s.count == N and s.last == x[-1]


def test_a_short_series_is_exact():
    x = signal(1000)
    s = Series()
    for v in x:
        s.add(float(v))
    for p in (50, 99):
        assert s.quantile(p) == np.percentile(x, p)


@pytest.mark.slow
def test_loop_statistics_do_not_grow_with_the_ticks():
    period = 0.01
    loop = FixedRateLoop(period, clock=lambda: 0.0)
    loop.start()
    late = np.abs(signal(2 * N, seed=3))  # started on or after the deadline
    half = N // 2

    def run(ticks: np.ndarray) -> None:
        for v in ticks.tolist():
            start = loop.deadline + v
            loop.begin(start)
            loop.end(start)

    run(late[:N])  # past the switch: from here on, only counters move
    tracemalloc.start()
    run(late[N : N + half])
    first, _ = tracemalloc.get_traced_memory()
    run(late[N + half :])
    second, _ = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    # Keeping the values in an array("d") would have grown by 2·8 bytes a
    # tick, 1 MiB over these ticks.
    assert second - first < 4096
    s = loop.stats()
    assert s.ticks == 2 * N
    assert s.lateness_p99 == pytest.approx(np.percentile(late, 99), rel=0.02)
    # (deadline + lateness) − deadline rounds at the deadline's magnitude.
    assert s.lateness_max == pytest.approx(late.max(), abs=1e-9)
    assert s.drift == pytest.approx(late[-1], abs=1e-9)
    # Deadlines are absolute: the mean period is the nominal one up to the
    # first and last ticks' lateness.
    mean = period + (late[-1] - late[0]) / (2 * N - 1)
    assert s.mean_period == pytest.approx(mean, abs=1e-12)


def test_folding_bins_every_kept_value_as_adding_it_later_would(long_series):
    """The switch to the histogram bins the kept values at once; each must
    land in the bin :meth:`Series._bin` gives it, or (NumPy's log against
    the math module's, within an ulp of an edge) in a neighbour."""
    x, _ = long_series
    folded = Series()
    for v in x[: Series.EXACT + 1].tolist():
        folded.add(v)
    one_by_one = Series()
    one_by_one._exact = None
    one_by_one._pos = np.zeros(Series.BINS, dtype=np.int64)
    one_by_one._neg = np.zeros(Series.BINS, dtype=np.int64)
    for v in x[: Series.EXACT + 1].tolist():
        one_by_one._bin(v)
    assert folded._zero == one_by_one._zero
    for got, want in ((folded._pos, one_by_one._pos), (folded._neg, one_by_one._neg)):
        assert got.sum() == want.sum()
        moved = np.abs(np.cumsum(got - want))
        # a value moved by one bin shifts the running count by one at that bin only
        assert moved.max() <= max(1, int(0.001 * want.sum()))
