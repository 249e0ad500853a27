"""Arming and disarming the axes through their motor driver, with read-back.

Drives such as ODrive's CAN Simple acknowledge no command. What can be read
back is read back: the axis state and error through a status asked for after
the request, the encoder stream by its fresh estimates. What cannot (the
driver's configuration frames) is sent several times, idempotently; if it is
lost all the same, the supervisor's velocity-follow check finds the wheel
that does not move. Which frames go out is the driver's
(:class:`~ddmr.can.drivers.MotorDriver`); the order and the read-back are here.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import partial
from typing import Protocol

import can

from ddmr.can.axis import Axis, AxisBus
from ddmr.can.drivers import VelocityInput

__all__ = ["IDLE_TRIES", "IDLE_WAIT", "Interrupted", "RunError", "StopRequest", "arm", "disarm"]


class RunError(RuntimeError):
    """Start-up failed (the axes were stopped)."""


class StopRequest(Protocol):
    def is_set(self) -> bool: ...


class Interrupted(Exception):
    """A stop request arrived during start-up."""


def _send(ab: AxisBus, send: Callable[[], bool], tries: int) -> bool:
    """One frame, tried again (after 2 ms of receiving) while the bus refuses it."""
    for _ in range(tries):
        if send():
            return True
        ab.pump_until(ab.clock() + 0.002)
    return False


def _send_all(ab: AxisBus, frames: Sequence[can.Message], tries: int) -> None:
    for f in frames:
        _send(ab, partial(ab.send, f), tries)


def _ask_status(ab: AxisBus, a: Axis, tries: int) -> None:
    req = ab.driver.status_request(a.node)
    if req is not None:
        _send(ab, partial(ab.send, req), tries)


#: While arming waits for a read-back, a zero velocity goes to every axis this
#: often (s): an axis that is already armed must not starve its watchdog
#: (0.2 s by default on an ODrive) while a lost status of the other keeps the
#: sequence waiting.
FEED_PERIOD = 0.02


def _wait(
    ab: AxisBus,
    cond: Callable[[], bool],
    timeout: float,
    stop: StopRequest | None,
    feed: Sequence[Axis] = (),
) -> bool:
    def done() -> bool:
        if stop is not None and stop.is_set():
            raise Interrupted
        return cond()

    end = ab.clock() + timeout
    while True:
        left = end - ab.clock()
        if ab.wait_for(done, min(left, FEED_PERIOD) if feed else left):
            return True
        if ab.clock() >= end:
            return False
        for a in feed:
            a.set_input_vel(0.0)  # a frame the bus refuses is fed again next period


def _state(a: Axis) -> str:
    hb = a.heartbeat
    if hb is None:
        return f"{a.name}: silent"
    d = a.driver
    return f"{a.name}: state {d.state_name(hb.state)}, error {d.describe_faults(hb.faults)}"


def _all(axes: Sequence[Axis], pred: Callable[[Axis, float], bool], t: float) -> bool:
    return all(pred(a, t) for a in axes)


def _armed_since(a: Axis, t: float) -> bool:
    """The status, sent at or after ``t``, reports closed loop without error."""
    hb = a.heartbeat
    return hb is not None and hb.t >= t and hb.armed and not hb.faults


def _idle_since(a: Axis, t: float) -> bool:
    hb = a.heartbeat
    return hb is not None and hb.t >= t and hb.idle


class _Confirmed:
    """Whether every axis has read back closed loop since ``t_req``.

    Called after each frame received, it notes the moment each axis confirms
    and clears that axis's :attr:`~ddmr.can.axis.Axis.alarm` then: what came
    before (IDLE, the errors just cleared) was judged by this read-back, and
    every heartbeat after it (while the other axis, or the encoder stream,
    is still awaited) is left for the supervisor to judge.
    """

    def __init__(self, axes: Sequence[Axis], t_req: float):
        self.axes = axes
        self.t_req = t_req
        self.done: set[int] = set()

    def __call__(self) -> bool:
        for a in self.axes:
            if a.node not in self.done and _armed_since(a, self.t_req):
                self.done.add(a.node)
                a.alarm = None
        return len(self.done) == len(self.axes)


def arm(
    ab: AxisBus,
    axes: Sequence[Axis],
    *,
    input_mode: VelocityInput,
    limits: tuple[float, float] | None,
    timeout: float,
    retries: int,
    stop: StopRequest | None = None,
) -> None:
    """Velocity control in ``input_mode``, armed and streaming; ``limits``
    (vel_limit in motor turn/s, current_limit in A) go out as Set_Limits only
    when given, so a drive's own configuration is not overwritten unasked;
    raises :class:`RunError` naming what did not happen within
    ``timeout`` s, :class:`Interrupted` if ``stop`` is set meanwhile."""
    n = retries
    if not _wait(ab, lambda: all(a.heartbeat is not None for a in axes), timeout, stop):
        silent = [f"{a.name} (node {a.node})" for a in axes if a.heartbeat is None]
        raise RunError(f"no heartbeat within {timeout} s from {', '.join(silent)}")
    # Configuration: nothing reads these back, so each goes out n times
    # (idempotent); a mode lost all n times is caught by the velocity-follow
    # check once the loop runs.
    driver = ab.driver
    for a in axes:
        for _ in range(n):
            _send_all(ab, driver.configure(a.node, input_mode, limits), n)
        _send(ab, partial(a.set_input_vel, 0.0), n)
    # Arming: read back through the heartbeat, asked for after the request.
    per_try = timeout / n

    armed = False
    for attempt in range(n):
        t_req = ab.clock()
        for a in axes:
            _send_all(ab, driver.arm(a.node, retry=attempt > 0), n)
            _ask_status(ab, a, n)
        if _wait(ab, _Confirmed(axes, t_req), per_try, stop, feed=axes):
            armed = True
            break
    if not armed:
        states = ", ".join(_state(a) for a in axes)
        raise RunError(f"axes did not reach closed-loop control ({states})")
    # The encoder stream: two fresh estimates from each axis.
    counts = {a.node: a.encoder_count for a in axes}
    if not _wait(
        ab,
        lambda: all(a.encoder_count >= counts[a.node] + 2 for a in axes),
        timeout,
        stop,
        feed=axes,
    ):
        quiet = [a.name for a in axes if a.encoder_count < counts[a.node] + 2]
        raise RunError(f"no encoder estimates within {timeout} s from {quiet}")


#: How long the stop waits for the heartbeats' word that the axes are IDLE
#: (s), and how often it asks: at most IDLE_TRIES × IDLE_WAIT after the stop.
IDLE_WAIT = 0.25
IDLE_TRIES = 2


def disarm(ab: AxisBus, axes: Sequence[Axis], tries: int) -> bool:
    """Zero, the driver's disarm, then the statuses' word for it (asked for,
    at most :data:`IDLE_TRIES` × :data:`IDLE_WAIT`); True if every axis confirmed.

    Every axis is sent the stop; the wait is only for those heard from
    before. An axis that never sent a heartbeat (absent, or on another bus)
    cannot confirm, and waiting for it would only delay the report of a
    failed start-up past ``--startup-timeout`` (by 0.5 s, measured before
    this rule); the result is then False all the same."""
    heard = [a for a in axes if a.heartbeat is not None]
    for _ in range(IDLE_TRIES):
        for a in axes:
            _send(ab, partial(a.set_input_vel, 0.0), tries)
        for a in axes:
            _send_all(ab, ab.driver.disarm(a.node), tries)
        if not heard:
            return False
        t0 = ab.clock()
        for a in heard:
            _ask_status(ab, a, tries)

        if ab.wait_for(partial(_all, heard, _idle_since, t0), IDLE_WAIT):
            return len(heard) == len(axes)
    return False
