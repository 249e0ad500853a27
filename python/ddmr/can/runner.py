"""The 100 Hz controller over CAN: start-up, the supervised loop, shutdown.

Start-up is what real drives need: wait for both heartbeats, clear errors,
configure velocity control (each frame sent a few times: drives such as CAN Simple
acknowledge none), request closed loop until the status
reports it, and wait for the encoder stream. The loop then runs on absolute
deadlines (:class:`~ddmr.can.timing.FixedRateLoop`): between ticks it
receives frames; at each tick the :class:`~ddmr.can.supervision.Supervisor`
judges what arrived, then the latest encoder positions go into the odometry,
the core's controller step runs at loop time ``k·Ts`` and both wheel speeds
go out. It never reads the emulator's ground truth.

Whatever ends the run (the duration, a supervised fault, a stop signal), the
axes are commanded to zero and IDLE, and the heartbeats must confirm IDLE;
the summary names the cause, and its :class:`~ddmr.can.supervision.Fault` is
the command's exit status.
"""

from __future__ import annotations

import math
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import can
import numpy as np

from ddmr._args import dtype_name, finite_tuple, radians
from ddmr._core import Controller, Gains, Law, Odometry, Robot, Trajectory
from ddmr.can.arming import Interrupted, RunError, StopRequest, arm, disarm
from ddmr.can.axis import AxisBus, BusCounters
from ddmr.can.bus import START
from ddmr.can.drivers import MotorDriver, VelocityInput, backends, get_driver
from ddmr.can.gearing import Gearing
from ddmr.can.logs import LineLog, LogSpec, LogWriteError
from ddmr.can.realtime import GcPause
from ddmr.can.supervision import Fault, Supervisor, SupervisorLimits, Trip
from ddmr.can.timing import FixedRateLoop, TimingStats
from ddmr.can.trace import TracedBus

__all__ = ["LOG_COLUMNS", "MAX_START_ERROR", "RunConfig", "RunError", "RunSummary", "run"]

#: The metadata of a field that is no option of ``ddmr run``.
_NO_FLAG = {"flag": None}

#: Controller log columns: loop time, monotonic time, odometry pose,
#: reference pose, tracking error, wheel commands (rad/s), encoder positions
#: (motor turns, as the drives report them), saturation flag, tick lateness
#: (s) and status (0 while running; a run stopped by a fault or a signal
#: ends with one row whose status is the exit status and whose wheel commands are the zeros sent).
LOG_COLUMNS = (
    "t",
    "mono",
    "x",
    "y",
    "theta",
    "x_ref",
    "y_ref",
    "theta_ref",
    "e1",
    "e2",
    "e3",
    "w_right",
    "w_left",
    "pos_right",
    "pos_left",
    "saturated",
    "lateness",
    "status",
)


#: RunConfig's default bound on the start's distance from the path (m).
MAX_START_ERROR = 0.25


@dataclass(frozen=True)
class RunConfig:
    """What to track, how, and when to give up. Lengths in m, angles in rad,
    times in s; speeds at the drive (limits, tolerances) in motor turn/s.

    ``gear_ratio`` and ``directions`` say how each wheel's motor turns it
    (:class:`~ddmr.can.gearing.Gearing`); ``vel_limit`` and ``current_limit``
    go to the drives in one Set_Limits frame, so both or neither are given:
    without them the drives keep their own configuration.

    Each field's ``metadata`` says how ``ddmr run`` spells it
    (:mod:`ddmr.commands.flags`): a field added here is an option there.
    """

    #: Not options: the command line builds these from a name or a robot file.
    trajectory: Trajectory = field(metadata=_NO_FLAG)
    law: Gains | Law = field(metadata=_NO_FLAG)
    robot: Robot = field(default_factory=Robot.turtlebot3_burger, metadata=_NO_FLAG)
    duration: float = field(default=60.0, metadata={"help": "s"})
    #: Where the robot stands (m, m, rad). None: the reference's own first
    #: pose for a path from data (kind ``sampled``: a CSV, waypoints), so the
    #: run begins on the path; :data:`~ddmr.can.bus.START`, where ``ddmr
    #: emulate`` puts the robot, for the analytic trajectories.
    start: tuple[float, float, float] = field(
        default=None,  # type: ignore[assignment]  # resolved in __post_init__
        metadata={
            "help": "where the robot stands, m, m, rad",
            "metavar": ("X", "Y", "THETA"),
            "default_help": f"a path file's first pose; {START} for a preset",
        },
    )
    #: Refuse to arm when ``start`` is farther than this (m) from the
    #: reference's position at t = 0: the controller would first drive the
    #: robot that far, at full wheel speed, to reach the path. 0.25 m is
    #: about a second of a TurtleBot3 Burger at its top speed (0.22 m/s) and
    #: leaves room for the presets' own start offsets (≤ 0.1 m from START).
    #: A larger value (``inf``: no bound) is the user asking for it. (The
    #: robot file's ``[controller] max_start_error``; its flag is a robot
    #: option, over the file.)
    max_start_error: float = field(default=MAX_START_ERROR, metadata=_NO_FLAG)
    rate: float = field(default=100.0, metadata=_NO_FLAG)  #: loop rate, Hz (the robot file's)
    left_node: int = field(default=0, metadata=_NO_FLAG)
    right_node: int = field(default=1, metadata=_NO_FLAG)
    #: PASSTHROUGH or VEL_RAMP (a driver's own enum member of that name is taken too)
    input_mode: VelocityInput = field(
        default=VelocityInput.PASSTHROUGH,
        metadata={"help": "how the drives follow a new velocity command"},
    )
    #: the motor driver's registry name (:func:`ddmr.can.drivers.backends`), or a driver
    driver: str | MotorDriver = field(
        default="odrive",
        metadata={"help": "the drives' CAN protocol", "choices": lambda: sorted(backends())},
    )
    #: motor turn/s sent to the drives (with current_limit); None: not sent
    vel_limit: float | None = field(default=None, metadata=_NO_FLAG)
    current_limit: float | None = field(default=None, metadata=_NO_FLAG)  #: A (with vel_limit)
    gear_ratio: float = field(default=1.0, metadata=_NO_FLAG)  #: motor turns per wheel turn
    #: (right, left): -1 for a mirrored motor
    directions: tuple[int, int] = field(default=(1, 1), metadata=_NO_FLAG)
    startup_timeout: float = field(
        default=5.0,
        metadata={"help": "s, for each start-up stage: heartbeats, closed loop, encoder stream"},
    )
    startup_retries: int = field(
        default=3, metadata={"help": "sends of each configuration frame; arming attempts"}
    )
    heartbeat_timeout: float = field(
        default=0.5, metadata={"help": "s an axis may be silent", "group": "supervision"}
    )
    #: Abort after this many ticks in a row without a new encoder estimate
    #: from an axis. 20 at 100 Hz is 200 ms, the silence a drive's watchdog
    #: commonly tolerates from the host (≤ 44 mm of blind driving at a
    #: Burger's 0.22 m/s). The emulator under User-Mode Linux on a loaded
    #: host leaves gaps of up to 136 ms between estimates (measured; see
    #: docs/fault-matrix.md); a real drive's firmware timer sends every 10 ms,
    #: so with real drives 5 is a sound choice.
    stale_ticks: int = field(
        default=20,
        metadata={"help": "ticks in a row without a new encoder estimate", "group": "supervision"},
    )
    #: |encoder velocity − command| (rev/s) above which a wheel is "not
    #: following"; None: a quarter of the drives' vel_limit.
    follow_tolerance: float | None = field(
        default=None,
        metadata={
            "help": "|encoder velocity - command|, rev/s",
            "default_help": "a quarter of vel_limit",
            "group": "supervision",
        },
    )
    #: …for this long (s). Half a second is 25 times the worst lag of a
    #: healthy drive in PASSTHROUGH (the command acts within the next encoder
    #: period, ≤ 2 ticks) and shorter than the time a stuck wheel needs to
    #: turn the robot visibly off its path.
    follow_time: float = field(
        default=0.5, metadata={"help": "...for this long, s", "group": "supervision"}
    )
    #: The drives' VEL_RAMP rate (rev/s²), which CAN Simple cannot set: in
    #: VEL_RAMP mode a full reversal ramps for 2·vel_limit/vel_ramp_rate, and
    #: that time is added to follow_time. 1 rev/s² is ODrive's factory default
    #: (the slowest a drive ramps unless configured otherwise).
    vel_ramp_rate: float = field(
        default=1.0,
        metadata={
            "help": "the drives' VEL_RAMP rate, rev/s^2: lengthens the follow time",
            "group": "supervision",
        },
    )
    #: A position step (or velocity) beyond jump_margin × vel_limit is no
    #: wheel's: the drive itself faults at 1.2 × vel_limit.
    jump_margin: float = field(
        default=2.0,
        metadata={
            "help": "implausible: a step or velocity beyond this x vel_limit",
            "group": "supervision",
        },
    )
    send_error_limit: int = field(
        default=5, metadata={"help": "refused sends...", "group": "supervision"}
    )  #: abort when this many sends are refused…
    send_error_window: float = field(
        default=0.5, metadata={"help": "...within s", "group": "supervision"}
    )  #: …within this many seconds
    dtype: str = field(
        default="float64",
        metadata={
            "help": "the controller's scalar (float32 as on a Cortex-M4F)",
            "choices": ("float64", "float32"),
        },
    )

    def __post_init__(self) -> None:
        if not isinstance(self.law, (Gains, Law)):
            raise TypeError(f"law must be a ddmr.Gains or a ddmr.Law, got {self.law!r}")

        def need(name: str, ok: bool, allowed: str) -> None:
            if not ok:
                raise ValueError(f"{name} must be {allowed}, got {getattr(self, name)!r}")

        def positive(name: str, unit: str) -> None:
            v = getattr(self, name)
            need(name, _real(v) and math.isfinite(v) and v > 0, f"finite and > 0 {unit}")

        def count(name: str, lo: int, hi: int) -> None:
            v = getattr(self, name)
            need(name, isinstance(v, int) and lo <= v <= hi, f"an integer in {lo}..={hi}")

        need("duration", math.isfinite(self.duration) and self.duration > 0, "finite and > 0 s")
        need("rate", math.isfinite(self.rate) and 1 <= self.rate <= 1000, "in [1, 1000] Hz")
        names = sorted(backends())
        known = isinstance(self.driver, str) and self.driver in names
        need(
            "driver",
            known or (not isinstance(self.driver, str) and hasattr(self.driver, "read")),
            f"one of {', '.join(names)} (or a MotorDriver)",
        )
        drv = get_driver(self.driver)
        for n in ("left_node", "right_node"):
            drv.check_node(n, getattr(self, n))
        need("right_node", self.left_node != self.right_node, "different from left_node")
        mode = VelocityInput.__members__.get(getattr(self.input_mode, "name", ""))
        need("input_mode", mode is not None, "PASSTHROUGH or VEL_RAMP")
        object.__setattr__(self, "input_mode", mode)

        if self.vel_limit is not None:
            positive("vel_limit", "rev/s")
        if self.current_limit is not None:
            positive("current_limit", "A")
        if (self.vel_limit is None) != (self.current_limit is None):
            given = "vel_limit" if self.current_limit is None else "current_limit"
            raise ValueError(
                f"{given} needs {'current_limit' if given == 'vel_limit' else 'vel_limit'} too: "
                "both go to the drives in one Set_Limits frame (give both, or neither "
                "to keep the drives' own)"
            )
        need("gear_ratio", _real(self.gear_ratio) and math.isfinite(self.gear_ratio)
             and self.gear_ratio > 0, "finite and > 0")  # fmt: skip
        need(
            "directions",
            isinstance(self.directions, tuple)
            and len(self.directions) == 2
            and all(not isinstance(d, bool) and d in (1, -1) for d in self.directions),
            "(right, left), each 1 or -1",
        )
        need("startup_timeout", self.startup_timeout > 0, "> 0 s")
        need("heartbeat_timeout", self.heartbeat_timeout > 0, "> 0 s")
        count("startup_retries", 1, 10)
        count("stale_ticks", 1, 1000)
        if self.follow_tolerance is not None:
            positive("follow_tolerance", "rev/s")
        positive("follow_time", "s")
        positive("vel_ramp_rate", "rev/s²")
        need("jump_margin", _real(self.jump_margin) and 1 <= self.jump_margin <= 100, "in [1, 100]")
        count("send_error_limit", 1, 100000)
        positive("send_error_window", "s")
        need(
            "max_start_error",
            _real(self.max_start_error) and self.max_start_error > 0,
            "> 0 m (inf: no bound)",
        )
        first_pose = self._first_pose()
        if self.start is None:
            default = first_pose if self.trajectory.kind == "sampled" else START
            object.__setattr__(self, "start", default)
        object.__setattr__(self, "start", finite_tuple("start", self.start, 3))
        radians("start[2] (heading)", self.start[2], stacklevel=4)
        object.__setattr__(self, "dtype", dtype_name(self.dtype))
        # Counted in ticks once armed: each must be a finite number of them
        # (1e308 s is finite, 1e308 s × 100 Hz is not).
        ticks = "a finite number of loop ticks (× rate)"
        need("duration", math.isfinite(self.duration * self.rate), ticks)
        window = self.follow_window() * self.rate
        need("follow_time", math.isfinite(window), f"{ticks}, with the VEL_RAMP ramp time")
        need("send_error_window", math.isfinite(self.send_error_window * self.rate), ticks)
        first = self._preflight()
        self._check_start_distance(first_pose)
        self._prove_encodable(first)

    def _first_pose(self) -> tuple[float, float, float]:
        """The reference's pose at t = 0 (m, m, rad)."""
        x, y, theta = (float(c) for c in self.trajectory.sample(0.0)[:3])
        return x, y, theta

    def _check_start_distance(self, first: tuple[float, float, float]) -> None:
        """Refuses a start farther than ``max_start_error`` from the path's
        first position: a robot placed away from its path (or a path whose
        coordinates are not the robot's) would otherwise lunge toward it the
        moment it is armed. Checked here, before any bus is opened."""
        d = math.hypot(self.start[0] - first[0], self.start[1] - first[1])
        if not d <= self.max_start_error:  # a NaN distance is refused too
            raise ValueError(
                f"start ({self.start[0]:g}, {self.start[1]:g}) is {d:.3g} m from the "
                f"reference's first position ({first[0]:g}, {first[1]:g}), more than "
                f"max_start_error = {self.max_start_error:g} m: the robot would lunge "
                "toward its path; give the start where the robot stands, or a larger "
                "max_start_error to drive it there"
            )

    def _preflight(self) -> tuple[float, float]:
        """One controller step from the start pose, before anything moves:
        a start the controller cannot work from (``1e308``, or past float32's
        range) is an argument error, not a fault mid-run. Returns the first
        command (right, left), rad/s at the wheels."""
        big = float(np.finfo(np.float32 if self.dtype == "float32" else np.float64).max)
        bad = f"start must be a pose the {self.dtype} controller can work from, got {self.start!r}"
        if any(abs(c) >= big for c in self.start):
            raise ValueError(bad)
        try:
            ctl = Controller(self.robot, self.law, self.trajectory, 1.0 / self.rate, self.dtype)
            out = ctl.step(self.start, 0.0)
        except ValueError as e:
            raise ValueError(f"{bad} ({e})") from None
        if not all(math.isfinite(w) for w in out.wheel):
            raise ValueError(bad)
        w_r, w_l = out.wheel
        return float(w_r), float(w_l)

    def _prove_encodable(self, first: tuple[float, float]) -> None:
        """Every frame the run can send, made by the driver's own codec before
        any bus is opened: the configuration and arming frames with this
        configuration's values, the stop, the status request, and velocity
        commands at the robot's largest wheel speed (±``max_wheel_speed``
        through each wheel's gear and direction, in ``dtype``; the first
        step's command for a robot without a limit, whose commands have no
        bound to prove). The codec's ranges are the one source of truth: a
        value it refuses here is a ValueError naming the key, not a refusal
        after the drives were armed. (A command that still fails mid-run
        stops the run as a controller fault.)"""
        drv = get_driver(self.driver)
        w_max = self.robot.max_wheel_speed
        wheel_speeds = (w_max, -w_max) if w_max is not None else ()
        for node, gear, w_first, side in zip(
            (self.right_node, self.left_node), self.gearing(), first, ("right", "left")
        ):
            try:
                for mode in VelocityInput:
                    drv.configure(node, mode, self.set_limits())
            except ValueError as e:
                raise ValueError(
                    f"vel_limit and current_limit must be values the drives' Set_Limits "
                    f"can carry, got {self.vel_limit!r} rev/s, {self.current_limit!r} A ({e})"
                ) from None
            for w in (*wheel_speeds, w_first):
                with np.errstate(all="ignore"):  # an overflow is the codec's to refuse
                    motor = gear.motor_vel(w, self.dtype)
                try:
                    drv.velocity_command(node, motor)
                except ValueError as e:
                    which = "max_wheel_speed" if w_max is not None else "first command"
                    raise ValueError(
                        f"gear_ratio must turn the robot's wheel speeds into motor speeds "
                        f"the drives' velocity command can carry: gear_ratio "
                        f"{self.gear_ratio!r} makes the {side} wheel's {which} {w:.6g} rad/s "
                        f"{motor:.6g} turn/s ({e})"
                    ) from None
            try:
                drv.velocity_command(node, 0.0)
                for retry in (False, True):
                    drv.arm(node, retry)
                drv.disarm(node)
                drv.status_request(node)
            except ValueError as e:  # node ids were checked: a driver that disagrees
                name = "right_node" if side == "right" else "left_node"
                raise ValueError(f"{name} {node!r}: the driver cannot address it ({e})") from None

    @property
    def steps(self) -> int:
        """Control steps k = 0 … steps−1; the axes stop at t = steps·Ts."""
        return max(1, round(self.duration * self.rate))

    def gearing(self) -> tuple[Gearing, Gearing]:
        """(right, left) wheels' gearboxes and motor directions."""
        r, lft = self.directions
        return Gearing(self.gear_ratio, r), Gearing(self.gear_ratio, lft)

    def set_limits(self) -> tuple[float, float] | None:
        """(vel_limit, current_limit) for Set_Limits, or None: nothing is sent."""
        if self.vel_limit is None or self.current_limit is None:
            return None
        return self.vel_limit, self.current_limit

    def bus_vel_limit(self) -> float:
        """The motors' speed bound (turn/s) the supervisor judges against:
        ``vel_limit`` when sent, else 5 % above the wheel limit through the
        gearbox, so that the controller's own saturation, not the drive's,
        shapes the path (10 for a robot with no wheel limit)."""
        if self.vel_limit is not None:
            return self.vel_limit
        w = self.robot.max_wheel_speed
        return 10.0 if w is None else 1.05 * w / math.tau * self.gear_ratio

    def follow_window(self) -> float:
        """How long (s) a wheel may stay off its command."""
        ramp = 0.0
        if self.input_mode == VelocityInput.VEL_RAMP:
            ramp = 2 * self.bus_vel_limit() / self.vel_ramp_rate
        return self.follow_time + ramp

    def limits(self) -> SupervisorLimits:
        vl = self.bus_vel_limit()
        tol = self.follow_tolerance if self.follow_tolerance is not None else 0.25 * vl
        return SupervisorLimits(
            dt=1.0 / self.rate,
            vel_limit=vl,
            stale_ticks=self.stale_ticks,
            follow_tolerance=tol,
            follow_ticks=max(1, math.ceil(self.follow_window() * self.rate)),
            jump_margin=self.jump_margin,
            send_error_limit=self.send_error_limit,
            send_error_ticks=max(1, round(self.send_error_window * self.rate)),
            heartbeat_timeout=self.heartbeat_timeout,
        )


def _real(v: object) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


@dataclass(frozen=True)
class RunSummary:
    """How a run went."""

    reason: str  #: "finished", "interrupted…" or the fault's one-line cause
    steps: int  #: control steps run
    t_end: float  #: loop time when the axes were stopped (s)
    timing: TimingStats
    counters: BusCounters
    stale: int  #: axis-ticks with no new encoder estimate since the previous tick
    final_error: float  #: position error |odometry − reference| at the last step (m)
    rms_error: float  #: RMS of that error over the run (m)
    max_error: float  #: its maximum (m)
    final_pose: tuple[float, float, float]  #: odometry pose at the end
    final_reference: tuple[float, float, float]  #: reference at the last step
    fault: Fault = Fault.FINISHED  #: why it ended; its value is the exit status
    fault_tick: int | None = None  #: loop tick k at which the fault was found
    stopped: bool = False  #: both heartbeats confirmed IDLE after the stop
    log_rows: int | None = None  #: complete rows in the log (None: no log)
    #: Side tasks (trace, status line, log) that failed and were stopped, one line each
    notes: tuple[str, ...] = ()
    #: The loop's t0 on the run's monotonic clock (NaN: the loop never started)
    loop_start: float = math.nan

    @property
    def ok(self) -> bool:
        return self.fault == Fault.FINISHED

    @property
    def exit_status(self) -> int:
        return int(self.fault)

    def describe(self) -> str:
        c = self.counters
        stop = (
            "both axes zeroed and IDLE (confirmed by their heartbeats)"
            if self.stopped
            else "IDLE NOT confirmed by the heartbeats (the drives' watchdog must stop them)"
        )
        lines = [
            f"run {self.reason} after {self.steps} steps (t = {self.t_end:.2f} s)",
            f"stop: {stop}",
            f"tracking (odometry vs reference): final {self.final_error * 100:.2f} cm, "
            f"RMS {self.rms_error * 100:.2f} cm, max {self.max_error * 100:.2f} cm",
            f"loop: {self.timing.describe()}",
            f"frames: rx {c.rx}, tx {c.tx}, malformed {c.malformed}, "
            f"other nodes {c.foreign}, ignored {c.ignored}, send errors {c.tx_errors}, "
            f"stale encoder ticks {self.stale}",
        ]
        if not self.ok:
            lines.insert(1, f"fault: {self.fault.name} (exit status {self.exit_status})")
        if self.log_rows is not None:
            lines.append(f"log: {self.log_rows} complete rows")
        lines += [f"side task: {n}" for n in self.notes]
        return "\n".join(lines)


def run(
    bus: can.BusABC,
    cfg: RunConfig,
    log: LineLog | LogSpec | None = None,
    status: Callable[[str], None] | None = None,
    stop: StopRequest | threading.Event | None = None,
    clock: Callable[[], float] = time.monotonic,
) -> RunSummary:
    """Tracks ``cfg.trajectory`` with the two axes on ``bus``.

    ``log`` is an open :class:`LineLog` (the caller closes it) or a
    :class:`LogSpec`, opened once the axes are armed and closed here.
    ``status`` gets a one-line progress report twice a second; ``stop``, when
    set (another thread, a signal handler), ends the run as ``interrupted``.
    Raises :class:`RunError` if start-up fails and :class:`LogPathError` if
    the log cannot be created; once running, every abort is reported in the
    summary (``fault``, ``reason``). The axes are stopped either way.
    From arming to the stop, the garbage collector is held still
    (:class:`~ddmr.can.realtime.GcPause`), and restored however the run ends.

    The side tasks (the log, the ``status`` line, a :class:`TracedBus`'s
    trace) cannot break the stop: any exception of theirs ends that task
    only, and the summary's :attr:`~RunSummary.notes` say so. A log that
    fails stops the run (:attr:`Fault.LOG_FAILED`), as documented; a status
    line or a trace that fails is dropped and the run goes on. ``clock`` is
    the monotonic clock the loop and the start-up run on.
    """
    ab = AxisBus(bus, clock, driver=cfg.driver)
    g_right, g_left = cfg.gearing()
    left = ab.axis(cfg.left_node, "left", g_left)
    right = ab.axis(cfg.right_node, "right", g_right)
    axes = (right, left)
    loop = FixedRateLoop(1.0 / cfg.rate, ab.clock)
    dt = loop.dt
    odo = Odometry(cfg.robot, cfg.start)
    sup: Supervisor | None = None
    sum_e2 = 0.0
    max_e = 0.0
    pos_e = math.nan
    q_ref = (math.nan,) * 3
    trip = Trip(Fault.FINISHED, "finished")
    steps = 0
    status_every = max(1, round(cfg.rate / 2))
    ctl = Controller(cfg.robot, cfg.law, cfg.trajectory, dt, cfg.dtype)
    out_log = log if isinstance(log, LineLog) else None
    own_log = False
    log_ok = True
    fault_tick = None
    stopped = False
    pr = pl = math.nan
    gc_pause = GcPause()
    notes: list[str] = []  #: side tasks that failed and were stopped
    tick_lateness = math.nan  #: the last tick's start − its deadline

    def show(line: str) -> None:
        nonlocal status
        if status is None:
            return
        try:
            status(line)
        except Exception as exc:  # a console that fails is no reason to stop
            status = None
            notes.append(f"status line stopped: {type(exc).__name__}: {exc}")

    def interrupted() -> Trip:
        name = getattr(stop, "name", None)
        return Trip(Fault.INTERRUPTED, f"interrupted by {name}" if name else "interrupted")

    try:
        # Before arming: its one collection must not starve the drives' watchdog.
        gc_pause.start()
        try:
            arm(
                ab,
                axes,
                input_mode=cfg.input_mode,
                limits=cfg.set_limits(),
                timeout=cfg.startup_timeout,
                retries=cfg.startup_retries,
                stop=stop,
            )
        except Interrupted:
            trip = interrupted()
        else:
            if isinstance(log, LogSpec):
                out_log = log.open()
                own_log = True
            pr, pl = right.encoder.pos, left.encoder.pos  # type: ignore[union-attr]
            odo.update(right.wheel_turns(), left.wheel_turns())
            sup = Supervisor(axes, cfg.limits(), ab.counters.tx_errors)
            loop.start()
        while sup is not None and loop.k < cfg.steps:
            ab.pump_until(loop.deadline)
            now = ab.clock()
            loop.begin(now)
            tick_lateness = loop.lateness
            found = interrupted() if stop is not None and stop.is_set() else None
            found = found or sup.before_step(loop.k, now, ab.counters.tx_errors)
            if found is None:
                pr, pl = right.encoder.pos, left.encoder.pos  # type: ignore[union-attr]
                q = odo.update(right.wheel_turns(), left.wheel_turns())
                t = loop.t
                try:
                    out = ctl.step(q, t)
                except ValueError as e:
                    found = Trip(Fault.CONTROLLER, f"controller step failed: {e}")
            if found is None:
                w_r, w_l = out.wheel
                try:
                    right.set_input_vel(w_r, cfg.dtype)
                    left.set_input_vel(w_l, cfg.dtype)
                except ValueError as e:  # the codec refused the command
                    found = Trip(Fault.CONTROLLER, f"command cannot be sent: {e}")
            if found is not None:
                trip, fault_tick = found, loop.k
                loop.finish(ab.clock())  # a stall before this tick is an overrun too
                break
            sup.commanded(right, right.commanded_vel)
            sup.commanded(left, left.commanded_vel)
            e_out = out.e
            pos_e = math.hypot(float(e_out[0]), float(e_out[1]))
            sum_e2 += pos_e * pos_e
            max_e = max(max_e, pos_e)
            q_ref = out.q_ref
            steps += 1
            if out_log is not None:
                err = (float(x) for x in e_out)
                sat = int(out.saturated)
                row = (t, now, *q, *q_ref, *err, w_r, w_l, pr, pl, sat, now - loop.deadline, 0)
                try:
                    out_log.write(row)
                except Exception as exc:  # a full disk, or anything else: the log is cut
                    reason = str(exc) if isinstance(exc, LogWriteError) else _failed("log", exc)
                    trip, fault_tick, log_ok = Trip(Fault.LOG_FAILED, reason), loop.k, False
                    loop.finish(ab.clock())
                    break
            if status is not None and steps % status_every == 0:
                show(
                    f"t {t:6.2f}/{cfg.duration:.2f} s  pose ({q[0]:+.3f}, {q[1]:+.3f}, "
                    f"{q[2]:+.3f})  |e| {pos_e * 100:5.2f} cm  overruns {loop.overruns}"
                )
            loop.end(ab.clock())
    except KeyboardInterrupt:
        trip, fault_tick = Trip(Fault.INTERRUPTED, "interrupted"), loop.k
    finally:
        gc_pause.stop()
        try:
            stopped = disarm(ab, axes, cfg.startup_retries)
        except Exception as exc:  # the bus itself failed: nothing else to try
            try:
                print(f"ddmr: could not stop the axes: {exc}", file=sys.stderr)
            except Exception:
                pass  # the summary says IDLE was not confirmed
        if out_log is not None and log_ok and trip.fault != Fault.FINISHED:
            now = ab.clock()
            nan3 = (math.nan,) * 3
            row = (loop.t, now, *odo.pose, *nan3, *nan3, 0.0, 0.0, pr, pl, 0, tick_lateness)
            try:
                out_log.write((*row, int(trip.fault)))
            except LogWriteError:
                pass  # the summary still names the cause
            except Exception as exc:
                notes.append(_failed("log's stop row", exc))
        if own_log and out_log is not None:
            try:
                out_log.close()
            except Exception as exc:
                notes.append(_failed("log's close", exc))
    if isinstance(bus, TracedBus):
        cut = bus.cut(loop.t0)
        if cut is not None:
            notes.append(cut)
    return RunSummary(
        reason=trip.reason,
        steps=steps,
        t_end=loop.t if steps else 0.0,
        timing=loop.stats(),
        counters=ab.counters,
        stale=sup.stale.stale if sup is not None else 0,
        final_error=pos_e,
        rms_error=math.sqrt(sum_e2 / steps) if steps else math.nan,
        max_error=max_e if steps else math.nan,
        final_pose=odo.pose,
        final_reference=q_ref,
        fault=trip.fault,
        fault_tick=fault_tick,
        stopped=stopped,
        log_rows=out_log.rows if out_log is not None else None,
        notes=tuple(notes),
        loop_start=loop.t0,
    )


def _failed(task: str, exc: BaseException) -> str:
    return f"{task} failed: {type(exc).__name__}: {exc}"
