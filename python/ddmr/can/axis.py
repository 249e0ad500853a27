"""Host-side view of the axes on one CAN bus: commands out, state in.

:class:`Axis` sends one axis's velocity commands and keeps what its frames
said (status, encoder estimates, errors). :class:`AxisBus` owns the
python-can bus, reads each received frame through its motor driver
(:class:`~ddmr.can.drivers.MotorDriver`) and hands the report to its axis,
and counts what could not be used (malformed frames, other nodes' traffic,
send failures) so that a run can report it instead of dying on it. Nothing
here knows a vendor's frames: a driver's own commands live in its axis
subclass (e.g. :class:`ddmr.can.drivers.odrive.ODriveAxis`).
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import can

from ddmr.can.drivers import (
    DriveFault,
    Encoder,
    FrameError,
    MotorDriver,
    Report,
    Status,
    get_driver,
)
from ddmr.can.gearing import Gearing

__all__ = ["Axis", "AxisBus", "BusCounters", "EncoderEstimate", "Heartbeat"]


@dataclass(frozen=True)
class Heartbeat:
    """The last status report of an axis (its heartbeat)."""

    t: float  #: monotonic receive time (s)
    state: int  #: the vendor's state number
    armed: bool  #: in closed-loop velocity control
    idle: bool
    faults: int  #: the vendor's error bits; 0 when healthy


@dataclass(frozen=True)
class EncoderEstimate:
    """The last encoder estimate of an axis."""

    t: float  #: monotonic receive time (s)
    pos: float  #: rev (f32 widened)
    vel: float  #: rev/s
    #: the bus's own receive timestamp (s; SocketCAN: the kernel's, on the
    #: wall clock): frames read in one burst after a stall keep their spacing
    stamp: float = math.nan


@dataclass
class BusCounters:
    """What crossed the bus, and what could not be used."""

    rx: int = 0  #: frames received
    tx: int = 0  #: frames sent
    malformed: int = 0  #: frames the codec refused
    foreign: int = 0  #: well-formed frames for nodes this host does not drive
    ignored: int = 0  #: well-formed frames of no interest (e.g. other hosts' commands)
    tx_errors: int = 0  #: sends python-can refused (e.g. ENOBUFS)


class Axis:
    """One axis: its node id, the commands to it, and its last reports.

    Commands take the wheel's units (rad/s) and :attr:`gearing` turns them
    into the motor's turn/s; reports stay in the motor's turns, as the drive
    sent them, and :meth:`wheel_turns` converts them for the odometry.
    """

    def __init__(self, bus: AxisBus, node: int, name: str = "", gearing: Gearing | None = None):
        self.bus = bus
        self.driver = bus.driver
        self.node = bus.driver.check_node("node", node)
        self.name = name or f"node {node}"
        self.gearing = gearing if gearing is not None else Gearing()
        #: the last velocity sent (motor turn/s, before the bus's f32 rounding)
        self.commanded_vel = 0.0
        self.heartbeat: Heartbeat | None = None
        #: The first heartbeat since the supervisor last looked that reports an
        #: error or a state other than closed loop (None: none did). Kept apart
        #: from :attr:`heartbeat`, the newest: an error followed by a good
        #: heartbeat within one tick must still stop the run, and a flood of
        #: good ones cannot push it out.
        self.alarm: Heartbeat | None = None
        self.heartbeats = 0  #: heartbeats received
        self.encoder: EncoderEstimate | None = None
        self.encoder_count = 0  #: encoder estimates received
        #: estimates refused for a non-finite value (kept out of :attr:`encoder`,
        #: counted so that the supervisor can stop on them)
        self.encoder_rejected = 0
        #: every estimate since the supervisor last looked, not only the
        #: newest: a corrupt one followed by a good one within a tick must
        #: still be seen (bounded, for users that never look)
        self.fresh: deque[EncoderEstimate] = deque(maxlen=64)
        self.error: tuple[int, int] | None = None  #: (active_errors, disarm_reason)

    # Commands -----------------------------------------------------------

    def set_input_vel(self, wheel_rad_s: float, dtype: str = "float64") -> bool:
        """The wheel's speed in rad/s, sent as the motor's turn/s (:attr:`gearing`)."""
        vel = self.gearing.motor_vel(wheel_rad_s, dtype)
        self.commanded_vel = vel
        return self.bus.send(self.driver.velocity_command(self.node, vel))

    def send_all(self, frames: Iterable[can.Message]) -> bool:
        """Sends ``frames`` in order; False if the bus refused any."""
        ok = True
        for f in frames:
            ok = self.bus.send(f) and ok
        return ok

    # Reports ------------------------------------------------------------

    def handle(self, r: Report, t: float, stamp: float = math.nan) -> bool:
        """Takes a report from this axis (received at monotonic ``t``, stamped
        ``stamp`` by the bus); False if it carried nothing of use."""
        if isinstance(r, Status):
            hb = Heartbeat(t, r.state, r.armed, r.idle, r.faults)
            self.heartbeat = hb
            self.heartbeats += 1
            if self.alarm is None and (hb.faults or not hb.armed):
                self.alarm = hb
        elif isinstance(r, Encoder):
            if not (math.isfinite(r.pos) and math.isfinite(r.vel)):
                self.encoder_rejected += 1
                return True
            self.encoder = EncoderEstimate(t, r.pos, r.vel, stamp)
            self.encoder_count += 1
            self.fresh.append(self.encoder)
        elif isinstance(r, DriveFault):
            self.error = (r.active, r.reason)
        else:
            return False
        return True

    def wheel_turns(self) -> float:
        """The last encoder position as the wheel's turns (NaN before any estimate)."""
        if self.encoder is None:
            return math.nan
        return self.gearing.wheel_turns(self.encoder.pos)

    def in_closed_loop(self) -> bool:
        hb = self.heartbeat
        return hb is not None and hb.armed


class AxisBus:
    """A python-can bus and the axes on it, all of one motor driver."""

    def __init__(
        self,
        bus: can.BusABC,
        clock: Callable[[], float] = time.monotonic,
        driver: str | MotorDriver = "odrive",
    ):
        self.can = bus
        self.clock = clock
        self.driver = get_driver(driver)
        self.axes: dict[int, Axis] = {}
        self.counters = BusCounters()

    def axis(self, node: int, name: str = "", gearing: Gearing | None = None) -> Axis:
        """The axis with ``node`` (created on first use, with ``gearing``)."""
        if node not in self.axes:
            self.axes[node] = self.driver.axis_type(self, node, name, gearing)
        return self.axes[node]

    def send(self, msg: can.Message) -> bool:
        try:
            self.can.send(msg)
        except can.CanError:
            self.counters.tx_errors += 1
            return False
        self.counters.tx += 1
        return True

    def dispatch(self, msg: can.Message, t: float) -> None:
        """Hands one received frame to its axis, counting what is unusable."""
        self.counters.rx += 1
        try:
            r = self.driver.read(msg)
        except FrameError:
            self.counters.malformed += 1
            return
        ax = self.axes.get(r.node)
        if ax is None:
            self.counters.foreign += 1
        elif not ax.handle(r, t, msg.timestamp):
            self.counters.ignored += 1

    def pump_until(self, deadline: float) -> None:
        """Receives and dispatches frames until the monotonic ``deadline``,
        and at least those already waiting: a late tick must still see the
        frames that came meanwhile, or it would count them as missing."""
        while True:
            remaining = deadline - self.clock()
            if remaining <= 0:
                self.drain()
                return
            msg = self.can.recv(timeout=remaining)
            if msg is not None:
                self.dispatch(msg, self.clock())

    def drain(self, limit: int = 1024) -> None:
        """Dispatches the frames already waiting, without blocking (at most
        ``limit``, so that a flooded bus cannot hold the caller forever)."""
        for _ in range(limit):
            msg = self.can.recv(timeout=0)
            if msg is None:
                return
            self.dispatch(msg, self.clock())

    def wait_for(self, cond: Callable[[], bool], timeout: float) -> bool:
        """Pumps frames until ``cond()`` holds or ``timeout`` s pass."""
        end = self.clock() + timeout
        while not cond():
            now = self.clock()
            if now >= end:
                return False
            msg = self.can.recv(timeout=min(end - now, 0.05))
            if msg is not None:
                self.dispatch(msg, self.clock())
        return True

    def all(self, nodes: Iterable[int]) -> list[Axis]:
        return [self.axes[n] for n in nodes]
