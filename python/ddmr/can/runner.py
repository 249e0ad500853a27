"""The 100 Hz controller over CAN: start-up, the fixed-rate loop, shutdown.

Start-up is what real drives need: wait for both heartbeats, clear errors,
set velocity control, set limits, request CLOSED_LOOP_CONTROL and wait until
both axes report it. The loop then runs on absolute deadlines
(:class:`~ddmr.can.timing.FixedRateLoop`): between ticks it receives frames;
at each tick it folds the latest encoder positions into the odometry, runs
the core's controller step at loop time ``k·Ts`` and sends both wheel
speeds. It never reads the emulator's ground truth.

Whatever ends the run (the duration, an axis error, a lost heartbeat,
Ctrl-C), the axes are commanded to zero and returned to IDLE.
"""

from __future__ import annotations

import math
import sys
import threading
from collections.abc import Callable, Sequence
from dataclasses import InitVar, dataclass, field

import can

from ddmr._args import dtype_name, finite_tuple, radians
from ddmr._core import Controller, Gains, Law, Odometry, Robot, Trajectory
from ddmr._deprecated import gains_alias, resolve_law
from ddmr.can.axis import AxisBus, BusCounters, ODriveAxis
from ddmr.can.bus import START
from ddmr.can.logs import LineLog
from ddmr.can.protocol import AxisError, AxisState, ControlMode, InputMode
from ddmr.can.timing import FixedRateLoop, TimingStats

__all__ = ["LOG_COLUMNS", "RunConfig", "RunError", "RunSummary", "run"]

#: Controller log columns: loop time, monotonic time, odometry pose,
#: reference pose, tracking error, wheel commands (rad/s), encoder positions
#: (rev), saturation flag and tick lateness (s).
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
)


class RunError(RuntimeError):
    """Start-up failed or the run was aborted (the axes were stopped)."""


@dataclass(frozen=True)
class RunConfig:
    """What to track and how. Lengths in m, angles in rad, times in s.

    ``gains`` is the deprecated alias of ``law`` (DeprecationWarning).
    """

    trajectory: Trajectory
    law: Gains | Law = None  # type: ignore[assignment]  # required: checked in __post_init__
    robot: Robot = field(default_factory=Robot.turtlebot3_burger)
    duration: float = 60.0
    start: tuple[float, float, float] = START  #: where the robot stands
    rate: float = 100.0  #: loop rate, Hz
    left_node: int = 0
    right_node: int = 1
    input_mode: InputMode = InputMode.PASSTHROUGH
    vel_limit: float | None = None  #: rev/s; None: the robot's wheel limit (or 10)
    current_limit: float = 10.0  #: A
    startup_timeout: float = 5.0
    heartbeat_timeout: float = 0.5  #: abort if an axis is silent this long
    dtype: str = "float64"  #: the controller's scalar (float32 as on a Cortex-M4F)
    gains: InitVar[Gains | Law | None] = None

    def __post_init__(self, gains: Gains | Law | None) -> None:
        object.__setattr__(self, "law", resolve_law("RunConfig", self.law, gains, stacklevel=4))

        def need(name: str, ok: bool, allowed: str) -> None:
            if not ok:
                raise ValueError(f"{name} must be {allowed}, got {getattr(self, name)!r}")

        need("duration", math.isfinite(self.duration) and self.duration > 0, "finite and > 0 s")
        need("rate", math.isfinite(self.rate) and 1 <= self.rate <= 1000, "in [1, 1000] Hz")
        for n in ("left_node", "right_node"):
            v = getattr(self, n)
            need(n, isinstance(v, int) and 0 <= v <= 0x3F, "an integer in 0..=63")
        need("right_node", self.left_node != self.right_node, "different from left_node")
        need(
            "input_mode",
            self.input_mode in (InputMode.PASSTHROUGH, InputMode.VEL_RAMP),
            "PASSTHROUGH or VEL_RAMP",
        )
        if self.vel_limit is not None:
            need(
                "vel_limit",
                math.isfinite(self.vel_limit) and self.vel_limit > 0,
                "finite and > 0 rev/s",
            )
        need(
            "current_limit",
            math.isfinite(self.current_limit) and self.current_limit > 0,
            "finite and > 0 A",
        )
        need("startup_timeout", self.startup_timeout > 0, "> 0 s")
        need("heartbeat_timeout", self.heartbeat_timeout > 0, "> 0 s")
        object.__setattr__(self, "start", finite_tuple("start", self.start, 3))
        radians("start[2] (heading)", self.start[2], stacklevel=4)
        object.__setattr__(self, "dtype", dtype_name(self.dtype))

    @property
    def steps(self) -> int:
        """Control steps k = 0 … steps−1; the axes stop at t = steps·Ts."""
        return max(1, round(self.duration * self.rate))

    def bus_vel_limit(self) -> float:
        """vel_limit sent to the drives (rev/s): 5 % above the wheel limit, so
        that the controller's own saturation, not the drive's, shapes the path."""
        if self.vel_limit is not None:
            return self.vel_limit
        w = self.robot.max_wheel_speed
        return 10.0 if w is None else 1.05 * w / math.tau


gains_alias(RunConfig, "RunConfig")


@dataclass(frozen=True)
class RunSummary:
    """How a run went."""

    reason: str  #: "finished", "interrupted" or the abort's cause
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

    @property
    def ok(self) -> bool:
        return self.reason == "finished"

    def describe(self) -> str:
        c = self.counters
        return "\n".join(
            [
                f"run {self.reason} after {self.steps} steps (t = {self.t_end:.2f} s)",
                f"tracking (odometry vs reference): final {self.final_error * 100:.2f} cm, "
                f"RMS {self.rms_error * 100:.2f} cm, max {self.max_error * 100:.2f} cm",
                f"loop: {self.timing.describe()}",
                f"frames: rx {c.rx}, tx {c.tx}, malformed {c.malformed}, "
                f"other nodes {c.foreign}, ignored {c.ignored}, send errors {c.tx_errors}, "
                f"stale encoder ticks {self.stale}",
            ]
        )


def _startup(ab: AxisBus, axes: Sequence[ODriveAxis], cfg: RunConfig) -> None:
    if not ab.wait_for(lambda: all(a.heartbeat is not None for a in axes), cfg.startup_timeout):
        silent = [f"{a.name} (node {a.node})" for a in axes if a.heartbeat is None]
        raise RunError(f"no heartbeat within {cfg.startup_timeout} s from {', '.join(silent)}")
    for a in axes:
        a.clear_errors()
        a.set_controller_mode(ControlMode.VELOCITY, cfg.input_mode)
        a.set_limits(cfg.bus_vel_limit(), cfg.current_limit)
        a.set_input_vel(0.0)
        a.heartbeat = None  # wait for a report made after the request
        a.set_axis_state(AxisState.CLOSED_LOOP_CONTROL)
    for a in axes:
        a.request("Heartbeat")
    ready = ab.wait_for(
        lambda: all(a.in_closed_loop() and a.encoder is not None for a in axes),
        cfg.startup_timeout,
    )
    if not ready:
        states = ", ".join(
            f"{a.name}: "
            + (
                "silent"
                if a.heartbeat is None
                else f"state {a.heartbeat.axis_state}, error {AxisError(a.heartbeat.axis_error)!r}"
            )
            for a in axes
        )
        raise RunError(f"axes did not reach CLOSED_LOOP_CONTROL ({states})")


def _health(axes: Sequence[ODriveAxis], now: float, timeout: float) -> str | None:
    for a in axes:
        hb = a.heartbeat
        if hb is None or now - hb.t > timeout:
            return f"heartbeat of {a.name} (node {a.node}) lost for > {timeout} s"
        if hb.axis_error:
            return f"{a.name} (node {a.node}) reports {AxisError(hb.axis_error)!r}"
        if hb.axis_state != AxisState.CLOSED_LOOP_CONTROL:
            return f"{a.name} (node {a.node}) left CLOSED_LOOP_CONTROL (state {hb.axis_state})"
    return None


def _shutdown(ab: AxisBus, axes: Sequence[ODriveAxis]) -> None:
    for a in axes:
        a.set_input_vel(0.0)
    for a in axes:
        a.set_axis_state(AxisState.IDLE)


def run(
    bus: can.BusABC,
    cfg: RunConfig,
    log: LineLog | None = None,
    status: Callable[[str], None] | None = None,
    stop: threading.Event | None = None,
) -> RunSummary:
    """Tracks ``cfg.trajectory`` with the two axes on ``bus``.

    ``status`` gets a one-line progress report twice a second; ``stop``, when
    set from another thread, ends the run as Ctrl-C would. Raises
    :class:`RunError` if start-up fails; once running, an abort is reported in
    the summary's ``reason`` (the axes are stopped either way).
    """
    ab = AxisBus(bus)
    left = ab.axis(cfg.left_node, "left")
    right = ab.axis(cfg.right_node, "right")
    axes = (right, left)
    loop = FixedRateLoop(1.0 / cfg.rate, ab.clock)
    dt = loop.period
    odo = Odometry(cfg.robot, cfg.start)
    seen = {a.node: -1 for a in axes}
    stale = 0
    sum_e2 = 0.0
    max_e = 0.0
    pos_e = math.nan
    q_ref = (math.nan,) * 3
    reason = "finished"
    steps = 0
    status_every = max(1, round(cfg.rate / 2))
    ctl = Controller(cfg.robot, cfg.law, cfg.trajectory, dt, cfg.dtype)
    try:
        _startup(ab, axes, cfg)
        odo.update(right.encoder.pos, left.encoder.pos)  # type: ignore[union-attr]
        for a in axes:
            seen[a.node] = a.encoder_count
        loop.start()
        while loop.k < cfg.steps:
            ab.pump_until(loop.deadline)
            now = ab.clock()
            loop.begin(now)
            if stop is not None and stop.is_set():
                reason = "interrupted"
                break
            bad = _health(axes, now, cfg.heartbeat_timeout)
            if bad is not None:
                reason = bad
                break
            for a in axes:
                if a.encoder_count == seen[a.node]:
                    stale += 1  # odometry holds: positions are absolute
                seen[a.node] = a.encoder_count
            pr, pl = right.encoder.pos, left.encoder.pos  # type: ignore[union-attr]
            q = odo.update(pr, pl)
            t = loop.t
            out = ctl.step(q, t)
            w_r, w_l = out.wheel
            right.set_input_vel(w_r, cfg.dtype)
            left.set_input_vel(w_l, cfg.dtype)
            e = out.e
            pos_e = math.hypot(float(e[0]), float(e[1]))
            sum_e2 += pos_e * pos_e
            max_e = max(max_e, pos_e)
            q_ref = out.q_ref
            steps += 1
            if log is not None:
                err = (float(x) for x in e)
                sat = int(out.saturated)
                log.write((t, now, *q, *q_ref, *err, w_r, w_l, pr, pl, sat, now - loop.deadline))
            if status is not None and steps % status_every == 0:
                status(
                    f"t {t:6.2f}/{cfg.duration:.2f} s  pose ({q[0]:+.3f}, {q[1]:+.3f}, "
                    f"{q[2]:+.3f})  |e| {pos_e * 100:5.2f} cm  overruns {loop.overruns}"
                )
            loop.end(ab.clock())
    except KeyboardInterrupt:
        reason = "interrupted"
    finally:
        try:
            _shutdown(ab, axes)
        except Exception as exc:  # the bus itself failed: nothing else to try
            print(f"ddmr: could not stop the axes: {exc}", file=sys.stderr)
    return RunSummary(
        reason=reason,
        steps=steps,
        t_end=loop.t if steps else 0.0,
        timing=loop.stats(),
        counters=ab.counters,
        stale=stale,
        final_error=pos_e,
        rms_error=math.sqrt(sum_e2 / steps) if steps else math.nan,
        max_error=max_e if steps else math.nan,
        final_pose=odo.pose,
        final_reference=q_ref,  # type: ignore[arg-type]
    )
