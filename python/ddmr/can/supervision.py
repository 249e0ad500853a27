"""Fail-safe supervision of the CAN loop: what stops a run, and with which status.

Each check looks at what the host itself receives and sends (never the
emulator's ground truth) and answers, once per loop tick, with a
:class:`Trip` naming the :class:`Fault` or nothing. The runner then stops
both axes (zero velocity, IDLE), flushes its log and ends with the fault's
exit status. The checks are separate classes so that each can be tested and
reasoned about on its own; :class:`Supervisor` only runs them in order.

Limits are in loop ticks or in the drive's own units (rev, rev/s), the units
the quantities arrive in; see ``docs/fault-matrix.md`` for the defaults and
why they never trip on a healthy run.
"""

from __future__ import annotations

import enum
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

from ddmr.can.axis import Axis, EncoderEstimate

__all__ = [
    "EXIT_STATUS_HELP",
    "FAULT_HELP",
    "Fault",
    "Supervisor",
    "SupervisorLimits",
    "Trip",
]


class Fault(enum.IntEnum):
    """Why a run ended; the value is ``ddmr run``'s exit status."""

    FINISHED = 0
    STARTUP = 1  #: start-up failed (no drives, not armed, no encoder stream)
    USAGE = 2  #: bad arguments, an unusable log or bus, found before anything moved
    DRIVE_ERROR = 3  #: a Heartbeat reports an axis error or a state other than closed loop
    HEARTBEAT_LOST = 4
    STALE_FEEDBACK = 5  #: no new encoder estimate for too many ticks
    NOT_FOLLOWING = 6  #: encoder velocity far from the command for too long
    IMPLAUSIBLE_FEEDBACK = 7  #: a position jump or velocity no wheel can make, or non-finite
    SEND_FAILED = 8  #: too many refused sends within a window
    LOG_FAILED = 9  #: the log could not be written mid-run (e.g. disk full)
    CONTROLLER = 10  #: the controller could not compute a command from the feedback
    INTERRUPTED = 130  #: SIGINT, SIGTERM or SIGHUP


#: What each exit status means, for ``ddmr run --help`` and the docs.
FAULT_HELP = {
    Fault.FINISHED: "the trajectory ran to its end",
    Fault.STARTUP: "start-up failed (heartbeats, arming, encoder stream)",
    Fault.USAGE: "bad argument, unusable --log or bus, found before anything moved",
    Fault.DRIVE_ERROR: "a heartbeat reported an axis error or a state other than closed loop",
    Fault.HEARTBEAT_LOST: "an axis's heartbeat stopped for --heartbeat-timeout",
    Fault.STALE_FEEDBACK: "no new encoder estimate from an axis for --stale-ticks ticks",
    Fault.NOT_FOLLOWING: "a wheel's encoder velocity stayed off its command (--follow-*)",
    Fault.IMPLAUSIBLE_FEEDBACK: "encoder value non-finite or beyond --jump-margin x vel_limit",
    Fault.SEND_FAILED: "--send-error-limit sends refused within --send-error-window",
    Fault.LOG_FAILED: "the log could not be written mid-run (complete rows kept)",
    Fault.CONTROLLER: "the controller could not compute a command from the feedback",
    Fault.INTERRUPTED: "SIGINT, SIGTERM or SIGHUP",
}

#: The exit-status table for ``ddmr run --help``.
EXIT_STATUS_HELP = "exit status:\n" + "\n".join(
    f"  {f.value:3d}  {f.name.lower():20s} {FAULT_HELP[f]}" for f in Fault
)


@dataclass(frozen=True)
class Trip:
    """A fault found at a tick: its kind and a one-line reason."""

    fault: Fault
    reason: str


@dataclass(frozen=True)
class SupervisorLimits:
    """The checks' limits (see :class:`ddmr.can.runner.RunConfig` for defaults)."""

    dt: float  #: the control period (s)
    vel_limit: float  #: the drives' vel_limit (rev/s)
    stale_ticks: int
    follow_tolerance: float  #: rev/s
    follow_ticks: int
    jump_margin: float
    send_error_limit: int
    send_error_ticks: int
    heartbeat_timeout: float  #: s


def _name(a: Axis) -> str:
    return f"{a.name} (node {a.node})"


class HeartbeatCheck:
    """The drive's own verdict: an error bit, a state change, or silence.

    Every heartbeat received since the previous tick is judged, not only the
    newest (:attr:`Axis.alarm` keeps the first bad one): a heartbeat with an
    error that a good one follows within the tick (another node's, or a
    drive that reported a fault and cleared it) still stops the run, as the
    encoder path judges every estimate. Arming clears the alarms once it has
    read back closed loop, so that heartbeats from then on (the wait for the
    encoder stream included) are all judged here.
    """

    def __init__(self, timeout: float):
        self.timeout = timeout

    def check(self, axes: Sequence[Axis], now: float) -> Trip | None:
        for a in axes:
            last = a.heartbeat
            if last is None or now - last.t > self.timeout:
                return Trip(
                    Fault.HEARTBEAT_LOST, f"heartbeat of {_name(a)} lost for > {self.timeout} s"
                )
            hb = a.alarm or last
            if hb.faults:
                faults = a.driver.describe_faults(hb.faults)
                return Trip(Fault.DRIVE_ERROR, f"{_name(a)} reports {faults}")
            if not hb.armed:
                return Trip(
                    Fault.DRIVE_ERROR,
                    f"{_name(a)} left closed-loop control (state {a.driver.state_name(hb.state)})",
                )
        return None


class StaleCheck:
    """Counts, per axis, the ticks in a row that brought no new encoder estimate.

    Counted in ticks run, not in elapsed time: when the host itself is late,
    the estimates wait in the socket's queue and arrive with the next tick, so
    only a drive that really stopped reporting (or a bus that lost its frames)
    builds up a run of empty ticks.
    """

    def __init__(self, axes: Sequence[Axis], limit: int):
        self.limit = limit
        self.seen = {a.node: a.encoder_count for a in axes}
        self.empty = {a.node: 0 for a in axes}
        self.stale = 0  #: axis-ticks without a new estimate, over the run

    def check(self, axes: Sequence[Axis]) -> Trip | None:
        for a in axes:
            if a.encoder_count == self.seen[a.node]:
                self.empty[a.node] += 1
                self.stale += 1
            else:
                self.empty[a.node] = 0
            self.seen[a.node] = a.encoder_count
        for a in axes:
            if self.empty[a.node] >= self.limit:
                return Trip(
                    Fault.STALE_FEEDBACK,
                    f"no encoder estimate from {_name(a)} for {self.empty[a.node]} ticks "
                    f"(limit {self.limit})",
                )
        return None


class PlausibilityCheck:
    """Feedback a wheel cannot produce: non-finite values, a velocity beyond
    ``margin × vel_limit``, or a position step larger than the wheel can turn
    at that speed in the time between the two estimates plus ``slack``.
    Every estimate is judged, not only the newest of a tick.

    The slack is there because an estimate's sampling time is not its
    arrival time: a sender that stalls between sampling and sending (the
    emulator on a loaded host: 80 ms measured under UML) delivers two
    estimates milliseconds apart that were sampled far apart. The stale
    limit is the silence the supervision accepts anyway, so it is the slack;
    what this check is for (1e20 rev, a flipped exponent bit, a spoofing
    node) is orders of magnitude beyond it.

    Runs before the odometry takes the new positions, so a corrupt frame can
    never enter the pose.
    """

    def __init__(self, axes: Sequence[Axis], vel_limit: float, margin: float, slack: float):
        self.max_vel = margin * vel_limit
        self.slack = slack
        self.last: dict[int, EncoderEstimate | None] = {a.node: a.encoder for a in axes}
        self.rejected = {a.node: a.encoder_rejected for a in axes}
        for a in axes:
            a.fresh.clear()

    def check(self, axes: Sequence[Axis]) -> Trip | None:
        for a in axes:
            if a.encoder_rejected != self.rejected[a.node]:
                return Trip(
                    Fault.IMPLAUSIBLE_FEEDBACK, f"non-finite encoder estimate from {_name(a)}"
                )
            while a.fresh:
                trip = self._judge(a, a.fresh.popleft())
                if trip is not None:
                    return trip
        return None

    def _judge(self, a: Axis, new: EncoderEstimate) -> Trip | None:
        if abs(new.vel) > self.max_vel:
            return Trip(
                Fault.IMPLAUSIBLE_FEEDBACK,
                f"encoder velocity {new.vel:.6g} rev/s from {_name(a)} beyond "
                f"{self.max_vel:.6g} rev/s",
            )
        old = self.last[a.node]
        if old is not None:
            step = abs(new.pos - old.pos)
            # The longer of the two spacings: frames that waited in the
            # socket while this process stalled arrive together, but their
            # bus timestamps still tell how far apart the drive sent them.
            spacing = max(new.t - old.t, new.stamp - old.stamp, 0.0)
            allowed = self.max_vel * (spacing + self.slack)
            if not step <= allowed:
                return Trip(
                    Fault.IMPLAUSIBLE_FEEDBACK,
                    f"encoder position of {_name(a)} jumped {step:.6g} rev "
                    f"(at most {allowed:.6g} rev possible)",
                )
        self.last[a.node] = new
        return None


class FollowCheck:
    """A wheel that does not follow its command: the encoder velocity farther
    than ``tolerance`` from the previous tick's command (clamped to the drive's
    vel_limit, as the drive clamps it) for ``ticks`` ticks in a row.

    CAN Simple gives no read-back of the control mode, so this is what catches
    a lost Set_Controller_Mode or another node switching an axis to position
    control: the wheel then holds still whatever it is told.
    """

    def __init__(self, axes: Sequence[Axis], vel_limit: float, tolerance: float, ticks: int):
        self.vel_limit = vel_limit
        self.tolerance = tolerance
        self.ticks = ticks
        self.off = {a.node: 0 for a in axes}
        self.commanded: dict[int, float | None] = {a.node: None for a in axes}

    def command(self, a: Axis, rev_s: float) -> None:
        """Records what ``a`` was just told (rev/s), for the next tick's check."""
        self.commanded[a.node] = min(max(rev_s, -self.vel_limit), self.vel_limit)

    def check(self, axes: Sequence[Axis]) -> Trip | None:
        for a in axes:
            cmd = self.commanded[a.node]
            if cmd is None or a.encoder is None:
                continue
            if abs(a.encoder.vel - cmd) > self.tolerance:
                self.off[a.node] += 1
            else:
                self.off[a.node] = 0
            if self.off[a.node] >= self.ticks:
                return Trip(
                    Fault.NOT_FOLLOWING,
                    f"{_name(a)} does not follow its command: {a.encoder.vel:+.3f} rev/s "
                    f"for {cmd:+.3f} rev/s over {self.off[a.node]} ticks "
                    f"(tolerance {self.tolerance:.3f} rev/s)",
                )
        return None


class SendCheck:
    """Refused sends (e.g. ENOBUFS): ``limit`` of them within ``ticks`` ticks."""

    def __init__(self, limit: int, ticks: int, errors: int = 0):
        self.limit = limit
        self.ticks = ticks
        self.total = errors
        self.window: deque[tuple[int, int]] = deque()  #: (tick, new errors)
        self.in_window = 0

    def check(self, tick: int, errors: int) -> Trip | None:
        new, self.total = errors - self.total, errors
        if new:
            self.window.append((tick, new))
            self.in_window += new
        while self.window and self.window[0][0] <= tick - self.ticks:
            self.in_window -= self.window.popleft()[1]
        if self.in_window >= self.limit:
            return Trip(
                Fault.SEND_FAILED,
                f"{self.in_window} sends refused within {self.ticks} ticks (limit {self.limit})",
            )
        return None


class Supervisor:
    """All checks, in the order a tick needs them: the drive's own report,
    then whether feedback came, then whether it is believable, then whether
    the wheels do what they are told, then whether commands leave the host."""

    def __init__(self, axes: Sequence[Axis], lim: SupervisorLimits, send_errors: int = 0):
        self.axes = tuple(axes)
        self.heartbeat = HeartbeatCheck(lim.heartbeat_timeout)
        self.stale = StaleCheck(axes, lim.stale_ticks)
        self.plausible = PlausibilityCheck(
            axes, lim.vel_limit, lim.jump_margin, lim.stale_ticks * lim.dt
        )
        self.follow = FollowCheck(axes, lim.vel_limit, lim.follow_tolerance, lim.follow_ticks)
        self.send = SendCheck(lim.send_error_limit, lim.send_error_ticks, send_errors)

    def before_step(self, tick: int, now: float, send_errors: int) -> Trip | None:
        """The checks on what arrived since the previous tick."""
        return (
            self.heartbeat.check(self.axes, now)
            or self.stale.check(self.axes)
            or self.plausible.check(self.axes)
            or self.follow.check(self.axes)
            or self.send.check(tick, send_errors)
        )

    def commanded(self, a: Axis, rev_s: float) -> None:
        self.follow.command(a, rev_s)
