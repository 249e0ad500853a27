"""Two emulated drives (ODrive's by default) and the robot they move, on a CAN bus.

The emulator answers the bus as two real drives would: cyclic Heartbeat
(100 ms) and Encoder Estimates (10 ms) per axis, replies to remote frames,
and commands applied as they arrive. What a drive does with a frame is its
vendor's axis model, chosen by name from :mod:`firmware_sim.drivers`.
Physics runs in fixed control ticks
(1 ms by default) on sim time that follows the monotonic clock, caught up
lazily whenever a frame or a cyclic message is due, so the CPU cost stays
small while the watchdog and the ramps act at tick resolution.

Imperfections, all off by default: wheel-radius mismatch (in the plant),
encoder noise (in the axes), and frame drop and delay (both directions).
"""

from __future__ import annotations

import heapq
import itertools
import math
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import can
import numpy as np

import ddmr
from ddmr.can.axis import BusCounters
from ddmr.can.logs import LineLog
from ddmr.can.presets import START
from ddmr.emulation import DriveTrain
from firmware_sim.drivers import EmulatedAxis, get_emulated
from firmware_sim.plant import GroundTruth

__all__ = ["DEFAULT_START", "LOG_COLUMNS", "Emulator", "EmulatorConfig"]

#: Where the robot stands at power-on unless told otherwise: ``ddmr run``'s
#: default start too (Klančar's figure-eight start).
DEFAULT_START = START

#: The metadata of a field that is no option of ``ddmr emulate``.
_NO_FLAG = {"flag": None}
#: The option group of the imperfections (off by default).
_FAULTS = "imperfections"

#: Ground-truth log columns: monotonic time, true pose, wheel speeds (rad/s),
#: true wheel positions (rev), axis states and error bits.
LOG_COLUMNS = (
    "t",
    "x",
    "y",
    "theta",
    "w_right",
    "w_left",
    "pos_right",
    "pos_left",
    "state_right",
    "state_left",
    "error_right",
    "error_left",
)


@dataclass(frozen=True)
class EmulatorConfig:
    """Settings of the emulated drives and robot."""

    #: Not options of ``ddmr emulate`` (metadata ``flag: None``): these come
    #: from the robot file, or are objects (:mod:`ddmr.commands.flags`).
    left_node: int = field(default=0, metadata=_NO_FLAG)
    right_node: int = field(default=1, metadata=_NO_FLAG)
    #: the emulated driver's registry name (``ddmr.can.drivers.DRIVERS``)
    driver: str = field(default="odrive", metadata=_NO_FLAG)
    #: the axes' settings: the driver's ``config_type`` (None: its defaults)
    axis: Any = field(default=None, metadata=_NO_FLAG)
    robot: ddmr.Robot = field(default_factory=ddmr.Robot.turtlebot3_burger, metadata=_NO_FLAG)
    start: tuple[float, float, float] = field(
        default=DEFAULT_START,
        metadata={"help": "the robot's true start pose, m, m, rad", "metavar": ("X", "Y", "THETA")},
    )
    dt: float = field(default=0.001, metadata={"help": "the emulator's own time step, s"})
    heartbeat_period: float = field(default=0.1, metadata={"help": "s; 0 disables"})
    encoder_period: float = field(default=0.01, metadata={"help": "s; 0 disables"})
    radius_scale: tuple[float, float] = field(
        default=(1.0, 1.0),
        metadata={
            "help": "true wheel radius / nominal, per wheel",
            "metavar": ("RIGHT", "LEFT"),
            "group": _FAULTS,
        },
    )
    #: Motor turns per wheel turn: the axes report and take motor turns.
    gear_ratio: float = field(default=1.0, metadata=_NO_FLAG)
    #: (right, left): +1, or −1 for a motor mounted mirrored, whose positive
    #: turns drive its wheel backwards.
    directions: tuple[int, int] = field(default=(1, 1), metadata=_NO_FLAG)
    drop: float = field(
        default=0.0,
        metadata={
            "help": "probability that a frame (either way) is lost",
            "group": "imperfections",
        },
    )
    delay: float = field(
        default=0.0,
        metadata={"help": "latency added to every frame (either way), s", "group": _FAULTS},
    )
    seed: int | None = field(
        default=None,
        metadata={
            "help": "random seed for noise and drop",
            "default_help": "a fresh one",
            "group": _FAULTS,
            "min": 0,
        },
    )

    def __post_init__(self) -> None:
        drv = get_emulated(self.driver)
        for name in ("left_node", "right_node"):
            drv.check_node(name, getattr(self, name))
        if self.axis is None:
            object.__setattr__(self, "axis", drv.config_type())
        elif not isinstance(self.axis, drv.config_type):
            raise ValueError(
                f"axis must be a {drv.config_type.__name__} ({self.driver}), got {self.axis!r}"
            )
        if self.left_node == self.right_node:
            raise ValueError(f"left_node and right_node must differ, both are {self.left_node}")
        if not (math.isfinite(self.dt) and 0 < self.dt <= 0.01):
            raise ValueError(f"dt must be in (0, 0.01] s, got {self.dt!r}")
        for name in ("heartbeat_period", "encoder_period"):
            v = getattr(self, name)
            if not (math.isfinite(v) and (v == 0 or v >= self.dt)):
                raise ValueError(f"{name} must be 0 (off) or >= dt ({self.dt} s), got {v!r}")
        if not (math.isfinite(self.gear_ratio) and self.gear_ratio > 0):
            raise ValueError(f"gear_ratio must be finite and > 0, got {self.gear_ratio!r}")
        if len(self.directions) != 2 or any(d not in (1, -1) for d in self.directions):
            raise ValueError(f"directions must be two of 1 or -1, got {self.directions!r}")
        if not (0.0 <= self.drop < 1.0):
            raise ValueError(f"drop must be in [0, 1), got {self.drop!r}")
        if not (math.isfinite(self.delay) and 0.0 <= self.delay <= 1.0):
            raise ValueError(f"delay must be in [0, 1] s, got {self.delay!r}")


class Emulator:
    """Two axes (left, right) and the ground-truth robot, served on ``bus``."""

    def __init__(
        self,
        bus: can.BusABC,
        config: EmulatorConfig | None = None,
        log: LineLog | None = None,
        clock: Callable[[], float] = time.monotonic,
    ):
        self.bus = bus
        self.config = cfg = config or EmulatorConfig()
        self.log = log
        self.clock = clock
        self.rng = np.random.default_rng(cfg.seed)
        self.driver = get_emulated(cfg.driver)
        self.left: EmulatedAxis = self.driver.axis(cfg.left_node, cfg.axis, self.rng)
        self.right: EmulatedAxis = self.driver.axis(cfg.right_node, cfg.axis, self.rng)
        self.axes = {cfg.left_node: self.left, cfg.right_node: self.right}
        self.truth = GroundTruth(cfg.robot, cfg.start, cfg.radius_scale)
        self._train = DriveTrain(
            self.right.loop and self.right.loop.core,
            self.left.loop and self.left.loop.core,
            self.truth.core,
            cfg.gear_ratio,
            cfg.directions,
        )
        self.counters = BusCounters()
        self.dropped = 0  #: frames lost on purpose (cfg.drop)
        self._stop = threading.Event()
        self._pending: list[tuple[float, int, str, can.Message]] = []
        self._seq = itertools.count()
        self._t0 = math.nan
        self._ticks = 0
        self.sim_t = math.nan  #: sim time reached (monotonic s)

    # Physics ---------------------------------------------------------------

    def start_clock(self, now: float) -> None:
        self._t0 = self.sim_t = now
        self._ticks = 0

    def advance(self, now: float) -> None:
        """Runs the control ticks up to ``now``, integrating the robot over them.

        Each tick: both axes' state machines in Python, then their motion
        and the plant in the core with the GIL released
        (:class:`ddmr.emulation.DriveTrain`). Spans over which both wheel
        speeds stay the same go to the RK4 as one step (the speeds are held,
        so this is the same motion). A motor's turns reach its wheel divided
        by the gear ratio, and reversed where the motor is mounted mirrored.
        """
        tick = self.config.dt
        r, lft, train = self.right, self.left, self._train
        while self._t0 + (self._ticks + 1) * tick <= now:
            t = self._t0 + self._ticks * tick
            r.command(t, tick)
            lft.command(t, tick)
            vr, tr, vl, tl = train.tick(
                r.vel_setpoint, r.armed, r.current_limit,
                lft.vel_setpoint, lft.armed, lft.current_limit, tick,
            )  # fmt: skip
            r.moved(vr, tr, t)
            lft.moved(vl, tl, t)
            self._ticks += 1
        train.flush()
        self.sim_t = self._t0 + self._ticks * tick

    @property
    def pose(self) -> tuple[float, float, float]:
        """The robot's true pose."""
        return self.truth.pose

    # Frames ----------------------------------------------------------------

    def _send(self, msg: can.Message, now: float) -> None:
        cfg = self.config
        if cfg.drop and self.rng.random() < cfg.drop:
            self.dropped += 1
            return
        if cfg.delay:
            heapq.heappush(self._pending, (now + cfg.delay, next(self._seq), "tx", msg))
            return
        self._transmit(msg)

    def _transmit(self, msg: can.Message) -> None:
        try:
            self.bus.send(msg)
            self.counters.tx += 1
        except can.CanError:
            self.counters.tx_errors += 1

    def _receive(self, msg: can.Message, now: float) -> None:
        self.counters.rx += 1
        cfg = self.config
        if cfg.drop and self.rng.random() < cfg.drop:
            self.dropped += 1
            return
        if cfg.delay:
            heapq.heappush(self._pending, (now + cfg.delay, next(self._seq), "rx", msg))
            return
        self._apply(msg, now)

    def _apply(self, msg: can.Message, now: float) -> None:
        try:
            node, d = self.driver.route(msg)
        except ValueError:
            self.counters.malformed += 1
            return
        axis = self.axes.get(node)
        if axis is None:
            self.counters.foreign += 1
            return
        self.advance(now)
        for reply in axis.on_message(d, self.sim_t):
            self._send(reply, now)

    def _run_pending(self, now: float) -> None:
        while self._pending and self._pending[0][0] <= now:
            _, _, kind, msg = heapq.heappop(self._pending)
            if kind == "tx":
                self._transmit(msg)
            else:
                self._apply(msg, now)

    def _write_log(self) -> None:
        if self.log is None:
            return
        x, y, th = self.truth.pose
        r, lft = self.right, self.left
        (r_state, r_err), (l_state, l_err) = r.log_state(), lft.log_state()
        self.log.write(
            (
                self.sim_t,
                x,
                y,
                th,
                r.vel * math.tau,
                lft.vel * math.tau,
                r.pos,
                lft.pos,
                r_state,
                l_state,
                r_err,
                l_err,
            )
        )

    # Main loop -------------------------------------------------------------

    def stop(self) -> None:
        """Asks :meth:`run` to return (from another thread or a signal handler)."""
        self._stop.set()

    def run(self, duration: float | None = None) -> None:
        """Serves the bus until :meth:`stop` or ``duration`` seconds."""
        cfg = self.config
        now = self.clock()
        self.start_clock(now)
        end = math.inf if duration is None else now + duration
        hb_p, enc_p = cfg.heartbeat_period, cfg.encoder_period
        next_hb = now if hb_p else math.inf
        next_enc = now if enc_p else math.inf
        while not self._stop.is_set() and now < end:
            due = min(next_hb, next_enc, end, self._pending[0][0] if self._pending else math.inf)
            msg = self.bus.recv(timeout=min(max(due - now, 0.0), 0.1))
            now = self.clock()
            if msg is not None:
                self._receive(msg, now)
            self._run_pending(now)
            if now >= next_enc:
                self.advance(now)
                for ax in (self.left, self.right):
                    self._send(ax.encoder_estimates(), now)
                self._write_log()
                next_enc = _next_deadline(next_enc, enc_p, now)
            if now >= next_hb:
                self.advance(now)
                for ax in (self.left, self.right):
                    self._send(ax.heartbeat(), now)
                next_hb = _next_deadline(next_hb, hb_p, now)
        self.advance(self.clock())
        self._write_log()

    def run_in_thread(self, duration: float | None = None) -> threading.Thread:
        """Starts :meth:`run` in a daemon thread (for in-process tests and demos)."""
        th = threading.Thread(target=self.run, args=(duration,), name="firmware_sim", daemon=True)
        th.start()
        return th


def _next_deadline(prev: float, period: float, now: float) -> float:
    """The next of ``prev + k·period`` after ``now`` (absolute, no drift)."""
    nxt = prev + period
    if nxt <= now:
        nxt = prev + (math.floor((now - prev) / period) + 1) * period
    return nxt


def make_config(
    *,
    left_node: int = 0,
    right_node: int = 1,
    start: Sequence[float] = DEFAULT_START,
    driver: str = "odrive",
    **kw: object,
) -> EmulatorConfig:
    """An :class:`EmulatorConfig` with the driver's axis settings given by name alongside."""
    config_type = get_emulated(driver).config_type
    axis_keys = set(config_type.__dataclass_fields__)
    axis = config_type(**{k: v for k, v in kw.items() if k in axis_keys})
    rest = {k: v for k, v in kw.items() if k not in axis_keys}
    return EmulatorConfig(
        left_node=left_node,
        right_node=right_node,
        driver=driver,
        axis=axis,
        start=tuple(float(c) for c in start),  # type: ignore[arg-type]
        **rest,  # type: ignore[arg-type]
    )
