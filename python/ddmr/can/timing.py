"""A fixed-rate loop on absolute deadlines, with its timing statistics.

Deadline k is ``t0 + k·dt`` from a monotonic clock: a product, not a
running sum, so the loop cannot drift however long it runs, and a late tick
does not push the later ones back. A tick whose work ends after the next
deadline is an overrun; the next tick then starts at once, and if the loop
fell a whole period behind, the ticks in between are skipped (and counted)
rather than run in a burst.
"""

from __future__ import annotations

import math
import time
from array import array
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["FixedRateLoop", "Series", "TimingStats"]


class Series:
    """Streaming statistics of one signal in bounded memory.

    The first :attr:`EXACT` values are kept as they are, so a short run's
    quantiles are exact (NumPy's linear interpolation). Past that, they are
    folded into a histogram of log-spaced bins and every later value only
    increments a counter: memory stays at a few tens of KiB however long the
    loop runs (keeping every value cost 133 MiB a day at 100 Hz). A quantile
    from the histogram is within :attr:`RATIO` of the true one, relatively
    (the bin's geometric middle); count, mean, max and the last value stay exact.

    Why not a sketch library (DDSketch, t-digest): two quantiles of a loop's
    timing do not justify a new runtime dependency of the whole package, and
    a fixed-bin histogram is a few lines whose error bound is plain.
    """

    EXACT = 1 << 16  #: values kept verbatim before switching to the histogram
    RATIO = 1.01  #: ratio of consecutive bin edges: relative error < 0.5 %
    SMALLEST = 1e-9  #: |x| below this (1 ns) counts as zero
    LARGEST = 1e4  #: |x| above this lands in the last bin (max stays exact)
    BINS = math.ceil(math.log(LARGEST / SMALLEST) / math.log(RATIO))

    def __init__(self) -> None:
        self.count = 0
        self.total = 0.0
        self.max = -math.inf
        self.min = math.inf
        self.last = math.nan
        self._exact: array[float] | None = array("d")
        self._neg = self._pos = np.zeros(0, dtype=np.int64)
        self._zero = 0

    def add(self, x: float) -> None:
        self.count += 1
        self.total += x
        self.max = max(self.max, x)
        self.min = min(self.min, x)
        self.last = x
        if self._exact is not None:
            self._exact.append(x)
            if len(self._exact) > self.EXACT:
                values, self._exact = self._exact, None
                self._fold(np.frombuffer(values, dtype=np.float64))
            return
        self._bin(x)

    def _fold(self, values: np.ndarray) -> None:
        """Bins the kept values at once, as :meth:`_bin` would one by one.

        Vectorised because this runs inside the control loop: binning 2¹⁶
        values in a Python loop stalled one tick by about 60 ms. NumPy's log
        may put a value within an ulp of a bin edge in the neighbouring bin,
        which keeps it inside the :attr:`RATIO` bound.
        """
        a = np.abs(values)
        small = a < self.SMALLEST
        self._zero += int(np.count_nonzero(small))
        kept = values[~small]
        index = (np.log(np.abs(kept) / self.SMALLEST) / math.log(self.RATIO)).astype(np.int64)
        index = np.minimum(index, self.BINS - 1)
        positive = kept > 0
        self._pos = np.bincount(index[positive], minlength=self.BINS).astype(np.int64)
        self._neg = np.bincount(index[~positive], minlength=self.BINS).astype(np.int64)

    def _bin(self, x: float) -> None:
        a = abs(x)
        if a < self.SMALLEST:
            self._zero += 1
            return
        i = min(int(math.log(a / self.SMALLEST) / math.log(self.RATIO)), self.BINS - 1)
        (self._pos if x > 0 else self._neg)[i] += 1

    @property
    def mean(self) -> float:
        return self.total / self.count if self.count else math.nan

    def quantile(self, p: float) -> float:
        """The ``p``-th percentile (0–100)."""
        if not self.count:
            return math.nan
        if self._exact is not None:
            return float(np.percentile(np.frombuffer(self._exact, dtype=np.float64), p))
        # Bins in ascending order of value: negatives from the largest
        # magnitude down (0 … BINS−1), zero (BINS), positives up from there.
        counts = np.concatenate([self._neg[::-1], [self._zero], self._pos])
        rank = round(p / 100 * (self.count - 1))
        j = int(np.searchsorted(np.cumsum(counts), rank, side="right"))
        if j == self.BINS:
            return 0.0
        i = j - self.BINS - 1 if j > self.BINS else self.BINS - 1 - j
        middle = self.SMALLEST * self.RATIO ** (i + 0.5)
        return float(min(middle, self.max) if j > self.BINS else max(-middle, self.min))


@dataclass(frozen=True)
class TimingStats:
    """How well a loop kept its deadlines. Times in seconds."""

    dt: float  #: the nominal period, the control period (s)
    ticks: int  #: ticks run
    overruns: int  #: ticks whose work ended after the next deadline
    skipped: int  #: deadlines skipped after falling a whole period behind
    jitter_p50: float  #: median of |actual period − nominal|
    jitter_p99: float  #: 99th percentile of |actual period − nominal|
    jitter_max: float  #: largest |actual period − nominal|
    lateness_p50: float  #: median of tick start − its deadline
    lateness_p99: float  #: 99th percentile of tick start − its deadline
    lateness_max: float  #: largest tick start − its deadline
    mean_period: float  #: mean actual period
    drift: float  #: last tick's start − its deadline (no accumulation by design)

    def describe(self) -> str:
        us = 1e6
        return (
            f"{self.ticks} ticks at {1 / self.dt:g} Hz, overruns {self.overruns}, "
            f"skipped {self.skipped}; period jitter p50 {self.jitter_p50 * us:.0f} µs, "
            f"p99 {self.jitter_p99 * us:.0f} µs, max {self.jitter_max * us:.0f} µs; "
            f"lateness p50 {self.lateness_p50 * us:.0f} µs, p99 {self.lateness_p99 * us:.0f} µs, "
            f"max {self.lateness_max * us:.0f} µs"
        )


class FixedRateLoop:
    """Deadlines ``t0 + k·dt``; the caller waits for :attr:`deadline` itself
    (so it can receive frames meanwhile), then calls :meth:`begin` and :meth:`end`
    around each tick's work."""

    def __init__(self, dt: float, clock: Callable[[], float] = time.monotonic):
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be finite and > 0 s, got {dt!r}")
        self.dt = float(dt)
        self.clock = clock
        self.t0 = math.nan
        self.k = 0
        self.overruns = 0
        self.skipped = 0
        self._first_begin = math.nan
        self._last_begin = math.nan
        self._lateness = Series()
        self._jitter = Series()

    def start(self, now: float | None = None) -> None:
        """Sets t0 (now, unless given); the first deadline is t0 itself."""
        self.t0 = self.clock() if now is None else now
        self.k = 0

    @property
    def deadline(self) -> float:
        """The deadline of tick :attr:`k`."""
        return self.t0 + self.k * self.dt

    @property
    def t(self) -> float:
        """Loop time of tick :attr:`k`, ``k·dt`` (the controller's clock)."""
        return self.k * self.dt

    def begin(self, now: float) -> None:
        """Records the start of tick :attr:`k` at ``now``."""
        self._lateness.add(now - self.deadline)
        if math.isnan(self._last_begin):
            self._first_begin = now
        else:
            self._jitter.add(abs(now - self._last_begin - self.dt))
        self._last_begin = now

    @property
    def lateness(self) -> float:
        """Tick :attr:`k`'s start − its deadline (NaN before :meth:`begin`)."""
        return self._lateness.last

    def end(self, now: float) -> None:
        """Records the end of tick :attr:`k`'s work and picks the next tick."""
        self.k = self._account(now)

    def finish(self, now: float) -> None:
        """Records the end of the last tick's work (the one that found a fault):
        an overrun, and the deadlines it missed, count as after any tick,
        but :attr:`k` and :attr:`t` stay that tick's."""
        self._account(now)

    def _account(self, now: float) -> int:
        """Counts an overrun (and skipped deadlines) for the tick ending at
        ``now``; the next tick to run."""
        nxt = self.k + 1
        if now > self.t0 + nxt * self.dt:
            self.overruns += 1
            behind = math.floor((now - self.t0) / self.dt)
            if behind > nxt:
                self.skipped += behind - nxt
                nxt = behind
        return nxt

    def stats(self) -> TimingStats:
        """Statistics over the ticks run so far (see :class:`Series` for
        the accuracy of the quantiles of a long run)."""
        lat, jit = self._lateness, self._jitter

        def top(series: Series) -> float:
            return series.max if series.count else math.nan

        return TimingStats(
            dt=self.dt,
            ticks=lat.count,
            overruns=self.overruns,
            skipped=self.skipped,
            jitter_p50=jit.quantile(50),
            jitter_p99=jit.quantile(99),
            jitter_max=top(jit),
            lateness_p50=lat.quantile(50),
            lateness_p99=lat.quantile(99),
            lateness_max=top(lat),
            # Span over count, not a running sum of periods: nothing accumulates.
            mean_period=(self._last_begin - self._first_begin) / jit.count
            if jit.count
            else math.nan,
            drift=lat.last,
        )
