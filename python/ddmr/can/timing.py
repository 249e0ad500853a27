"""A fixed-rate loop on absolute deadlines, with its timing statistics.

Deadline k is ``t0 + k·period`` from a monotonic clock: a product, not a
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

__all__ = ["FixedRateLoop", "TimingStats"]


@dataclass(frozen=True)
class TimingStats:
    """How well a loop kept its deadlines. Times in seconds."""

    period: float  #: nominal period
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
            f"{self.ticks} ticks at {1 / self.period:g} Hz, overruns {self.overruns}, "
            f"skipped {self.skipped}; period jitter p50 {self.jitter_p50 * us:.0f} µs, "
            f"p99 {self.jitter_p99 * us:.0f} µs, max {self.jitter_max * us:.0f} µs; "
            f"lateness p50 {self.lateness_p50 * us:.0f} µs, p99 {self.lateness_p99 * us:.0f} µs, "
            f"max {self.lateness_max * us:.0f} µs"
        )


class FixedRateLoop:
    """Deadlines ``t0 + k·period``; the caller waits for :attr:`deadline` itself
    (so it can receive frames meanwhile), then calls :meth:`begin` and :meth:`end`
    around each tick's work."""

    def __init__(self, period: float, clock: Callable[[], float] = time.monotonic):
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f"period must be finite and > 0, got {period!r}")
        self.period = float(period)
        self.clock = clock
        self.t0 = math.nan
        self.k = 0
        self.overruns = 0
        self.skipped = 0
        self._last_begin = math.nan
        self._lateness = array("d")
        self._periods = array("d")

    def start(self, now: float | None = None) -> None:
        """Sets t0 (now, unless given); the first deadline is t0 itself."""
        self.t0 = self.clock() if now is None else now
        self.k = 0

    @property
    def deadline(self) -> float:
        """The deadline of tick :attr:`k`."""
        return self.t0 + self.k * self.period

    @property
    def t(self) -> float:
        """Loop time of tick :attr:`k`, ``k·period`` (the controller's clock)."""
        return self.k * self.period

    def begin(self, now: float) -> None:
        """Records the start of tick :attr:`k` at ``now``."""
        self._lateness.append(now - self.deadline)
        if not math.isnan(self._last_begin):
            self._periods.append(now - self._last_begin)
        self._last_begin = now

    def end(self, now: float) -> None:
        """Records the end of tick :attr:`k`'s work and picks the next tick."""
        nxt = self.k + 1
        if now > self.t0 + nxt * self.period:
            self.overruns += 1
            behind = math.floor((now - self.t0) / self.period)
            if behind > nxt:
                self.skipped += behind - nxt
                nxt = behind
        self.k = nxt

    def stats(self) -> TimingStats:
        """Statistics over the ticks run so far."""
        lat = np.frombuffer(self._lateness, dtype=np.float64)
        per = np.frombuffer(self._periods, dtype=np.float64)
        jit = np.abs(per - self.period)

        def q(a: np.ndarray, p: float) -> float:
            return float(np.percentile(a, p)) if a.size else math.nan

        return TimingStats(
            period=self.period,
            ticks=len(lat),
            overruns=self.overruns,
            skipped=self.skipped,
            jitter_p50=q(jit, 50),
            jitter_p99=q(jit, 99),
            jitter_max=float(jit.max()) if jit.size else math.nan,
            lateness_p50=q(lat, 50),
            lateness_p99=q(lat, 99),
            lateness_max=float(lat.max()) if lat.size else math.nan,
            mean_period=float(per.mean()) if per.size else math.nan,
            drift=float(lat[-1]) if lat.size else math.nan,
        )
