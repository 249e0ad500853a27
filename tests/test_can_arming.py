"""The arming sequence keeps an armed axis's watchdog fed while it waits.

On a lossy bus one axis may report closed loop while the other's heartbeat
is lost; the sequence then waits for the read-back, and an ODrive whose
watchdog (0.2 s by default) is not fed meanwhile drops back to IDLE with
WATCHDOG_TIMER_EXPIRED. These tests drive ``arming._wait`` on a simulated
clock, so what they check is the schedule, not this machine's timing.
"""

from __future__ import annotations

from collections.abc import Callable

import pytest

from ddmr.can import arming


class SimulatedBus:
    """``AxisBus``'s clock and ``wait_for``, on simulated time: a wait that
    does not end early takes exactly its timeout."""

    def __init__(self, ready_at: float) -> None:
        self.now = 0.0
        self.ready_at = ready_at

    def clock(self) -> float:
        return self.now

    def wait_for(self, cond: Callable[[], bool], timeout: float) -> bool:
        if cond():
            return True
        if self.now + timeout >= self.ready_at:
            self.now = max(self.now, self.ready_at)
            return cond()
        self.now += max(timeout, 0.0)
        return cond()


class FedAxis:
    def __init__(self, bus: SimulatedBus) -> None:
        self.bus = bus
        self.fed_at: list[float] = []

    def set_input_vel(self, wheel_rad_s: float) -> bool:
        assert wheel_rad_s == 0.0
        self.fed_at.append(self.bus.clock())
        return True


@pytest.mark.parametrize("ready_at", [0.0, 0.015, 0.2, 0.97, 5.0])
def test_every_axis_is_fed_at_least_every_feed_period_while_waiting(ready_at):
    bus = SimulatedBus(ready_at)
    axes = [FedAxis(bus), FedAxis(bus)]
    timeout = 1.0
    ok = arming._wait(bus, lambda: bus.now >= bus.ready_at, timeout, None, feed=axes)  # type: ignore[arg-type]
    assert ok == (ready_at <= timeout)
    waited = min(ready_at, timeout)
    for a in axes:
        gaps = [b - a_ for a_, b in zip([0.0, *a.fed_at], [*a.fed_at, waited])]
        assert max(gaps) <= arming.FEED_PERIOD + 1e-12
        # and no more often than the period: the bus is not flooded
        assert len(a.fed_at) <= waited / arming.FEED_PERIOD + 1


def test_without_axes_to_feed_the_wait_is_one_wait():
    bus = SimulatedBus(ready_at=0.5)
    assert arming._wait(bus, lambda: bus.now >= 0.5, 1.0, None)  # type: ignore[arg-type]
    assert bus.now == 0.5


def test_a_stop_request_interrupts_the_wait():
    class Stop:
        def is_set(self) -> bool:
            return True

    bus = SimulatedBus(ready_at=0.5)
    with pytest.raises(arming.Interrupted):
        arming._wait(bus, lambda: False, 1.0, Stop(), feed=[FedAxis(bus)])  # type: ignore[arg-type]
