"""Host-side view of ODrive axes on one CAN bus: commands out, state in.

:class:`ODriveAxis` sends one axis's commands and keeps what its frames
said (heartbeat, encoder estimates, errors). :class:`AxisBus` owns the
python-can bus, receives frames and hands each to its axis, and counts what
could not be used (malformed frames, other nodes' traffic, send failures) so
that a run can report it instead of dying on it.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import can

from ddmr.can.gearing import Gearing
from ddmr.can.protocol import (
    AxisState,
    CanCodecError,
    ControlMode,
    Decoded,
    InputMode,
    decode,
    encode,
)

__all__ = ["AxisBus", "BusCounters", "EncoderEstimate", "Heartbeat", "ODriveAxis"]


@dataclass(frozen=True)
class Heartbeat:
    """The last Heartbeat of an axis."""

    t: float  #: monotonic receive time (s)
    axis_error: int
    axis_state: int
    procedure_result: int
    trajectory_done: bool


@dataclass(frozen=True)
class EncoderEstimate:
    """The last Get_Encoder_Estimates of an axis."""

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


class ODriveAxis:
    """One axis: its node id, the commands to it, and its last reports.

    Commands take the wheel's units (rad/s) and :attr:`gearing` turns them
    into the motor's turn/s; reports stay in the motor's turns, as the drive
    sent them, and :meth:`wheel_turns` converts them for the odometry.
    """

    def __init__(self, bus: AxisBus, node: int, name: str = "", gearing: Gearing | None = None):
        if not (isinstance(node, int) and 0 <= node <= 0x3F):
            raise ValueError(f"node must be an integer in 0..=63, got {node!r}")
        self.bus = bus
        self.node = node
        self.name = name or f"node {node}"
        self.gearing = gearing if gearing is not None else Gearing()
        #: the last velocity sent (motor turn/s, before the bus's f32 rounding)
        self.commanded_vel = 0.0
        self.heartbeat: Heartbeat | None = None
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

    def set_axis_state(self, state: AxisState) -> bool:
        return self.bus.send(encode("Set_Axis_State", self.node, state=int(state)))

    def set_controller_mode(self, control: ControlMode, input_mode: InputMode) -> bool:
        return self.bus.send(
            encode(
                "Set_Controller_Mode",
                self.node,
                control_mode=int(control),
                input_mode=int(input_mode),
            )
        )

    def set_input_vel(self, wheel_rad_s: float, dtype: str = "float64") -> bool:
        """The wheel's speed in rad/s, sent as the motor's turn/s (:attr:`gearing`)."""
        vel = self.gearing.motor_vel(wheel_rad_s, dtype)
        self.commanded_vel = vel
        return self.bus.send(encode("Set_Input_Vel", self.node, vel=vel, torque_ff=0.0))

    def set_limits(self, vel_limit_rev_s: float, current_limit: float) -> bool:
        return self.bus.send(
            encode(
                "Set_Limits",
                self.node,
                vel_limit=float(vel_limit_rev_s),
                current_limit=float(current_limit),
            )
        )

    def clear_errors(self) -> bool:
        return self.bus.send(encode("Clear_Errors", self.node, identify=0))

    def estop(self) -> bool:
        return self.bus.send(encode("Estop", self.node))

    def request(self, name: str) -> bool:
        """A remote frame asking for ``name`` (e.g. ``"Get_Error"``)."""
        return self.bus.send(encode(name, self.node, rtr=True))

    # Reports ------------------------------------------------------------

    def handle(self, d: Decoded, t: float, stamp: float = math.nan) -> bool:
        """Takes a frame from this axis (received at monotonic ``t``, stamped
        ``stamp`` by the bus); False if it carried nothing of use."""
        f = d.fields
        if d.is_request:
            return False
        if d.name == "Heartbeat":
            self.heartbeat = Heartbeat(
                t,
                f["axis_error"],
                f["axis_state"],
                f["procedure_result"],
                bool(f["trajectory_done"]),
            )
        elif d.name == "Get_Encoder_Estimates":
            if not (math.isfinite(f["pos"]) and math.isfinite(f["vel"])):
                self.encoder_rejected += 1
                return True
            self.encoder = EncoderEstimate(t, f["pos"], f["vel"], stamp)
            self.encoder_count += 1
            self.fresh.append(self.encoder)
        elif d.name == "Get_Error":
            self.error = (f["active_errors"], f["disarm_reason"])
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
        return hb is not None and hb.axis_state == AxisState.CLOSED_LOOP_CONTROL


class AxisBus:
    """A python-can bus and the axes on it."""

    def __init__(self, bus: can.BusABC, clock: Callable[[], float] = time.monotonic):
        self.can = bus
        self.clock = clock
        self.axes: dict[int, ODriveAxis] = {}
        self.counters = BusCounters()

    def axis(self, node: int, name: str = "", gearing: Gearing | None = None) -> ODriveAxis:
        """The axis with ``node`` (created on first use, with ``gearing``)."""
        if node not in self.axes:
            self.axes[node] = ODriveAxis(self, node, name, gearing)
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
            d = decode(msg)
        except CanCodecError:
            self.counters.malformed += 1
            return
        ax = self.axes.get(d.node)
        if ax is None:
            self.counters.foreign += 1
        elif not ax.handle(d, t, msg.timestamp):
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

    def all(self, nodes: Iterable[int]) -> list[ODriveAxis]:
        return [self.axes[n] for n in nodes]
