"""The arming sequence keeps an armed axis's watchdog fed while it waits.

On a lossy bus one axis may report closed loop while the other's heartbeat
is lost; the sequence then waits for the read-back, and an ODrive whose
watchdog (0.2 s by default) is not fed meanwhile drops back to IDLE with
WATCHDOG_TIMER_EXPIRED. These tests drive ``arming._wait`` on a simulated
clock, so what they check is the schedule, not this machine's timing.
"""

from __future__ import annotations

from collections.abc import Callable

import can
import pytest

from ddmr.can import arming
from ddmr.can.drivers.odrive.protocol import AxisState, decode, encode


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


class OneDriveBus:
    """A python-can bus on simulated time with ODrive axes ``nodes`` on it,
    IDLE, answering every status request at once (and going IDLE when told,
    to closed loop only if ``arms``); other nodes are absent. A receive that
    finds nothing waiting takes its whole timeout."""

    def __init__(self, nodes: tuple[int, ...], arms: bool = True) -> None:
        self.now = 0.0
        self.nodes = nodes
        self.arms = arms
        self.state = dict.fromkeys(nodes, AxisState.IDLE)
        self.sent: list = []
        self.queue = [self._heartbeat(n) for n in nodes]

    def clock(self) -> float:
        return self.now

    def _heartbeat(self, node: int) -> can.Message:
        return encode(
            "Heartbeat", node, axis_error=0, axis_state=int(self.state[node]), procedure_result=0,
            trajectory_done=0,
        )  # fmt: skip

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        d = decode(msg)
        self.sent.append(d)
        if d.node not in self.nodes:
            return
        if d.name == "Set_Axis_State" and (self.arms or d.fields["state"] == AxisState.IDLE):
            self.state[d.node] = AxisState(d.fields["state"])
        if d.is_request and d.name == "Heartbeat":
            self.queue.append(self._heartbeat(d.node))

    def recv(self, timeout: float | None = None) -> can.Message | None:
        if self.queue:
            msg = self.queue.pop(0)
            msg.timestamp = self.now
            return msg
        self.now += timeout or 0.0
        return None

    def shutdown(self) -> None:
        pass


def test_a_missing_drive_is_reported_within_the_startup_timeout():
    """With one drive absent the start-up gives up at
    ``startup_timeout`` on the simulated clock; the stop after it is sent to
    both axes but waits only for the one that answers, which confirms IDLE
    at once (the absent one would have added 2 × 0.25 s)."""
    from ddmr import Gains
    from ddmr.can.presets import preset
    from ddmr.can.runner import RunConfig, RunError, run

    bus = OneDriveBus(nodes=(0,))  # the left drive; the right (node 1) is absent
    cfg = RunConfig(trajectory=preset("line"), law=Gains.scheduled(0.9, 85.0), startup_timeout=0.5)
    with pytest.raises(RunError, match=r"no heartbeat within 0.5 s from right \(node 1\)"):
        run(bus, cfg, clock=bus.clock)  # type: ignore[arg-type]
    assert bus.now == pytest.approx(cfg.startup_timeout, abs=1e-9)
    for node in (0, 1):  # the stop went to both all the same
        mine = [d for d in bus.sent if d.node == node and not d.is_request]
        assert any(d.name == "Set_Input_Vel" and d.fields["vel"] == 0.0 for d in mine)
        assert any(d.name == "Set_Axis_State" and d.fields["state"] == AxisState.IDLE for d in mine)
    assert bus.state == {0: AxisState.IDLE}


def test_drives_that_never_arm_are_reported_within_the_startup_timeout():
    """Both answer, neither reaches closed loop: the arming stage's
    ``startup_timeout`` (shared by its attempts), then a stop both confirm
    at once, so nothing is added (docs/fault-matrix.md states the bound)."""
    from ddmr import Gains
    from ddmr.can.presets import preset
    from ddmr.can.runner import RunConfig, RunError, run

    bus = OneDriveBus(nodes=(0, 1), arms=False)
    cfg = RunConfig(trajectory=preset("line"), law=Gains.scheduled(0.9, 85.0), startup_timeout=0.5)
    with pytest.raises(RunError, match="did not reach closed-loop control"):
        run(bus, cfg, clock=bus.clock)  # type: ignore[arg-type]
    # the configuration frames and arming requests take no simulated time
    assert bus.now == pytest.approx(cfg.startup_timeout, abs=1e-9)
