"""``ddmr run``: the fixed-rate controller driving two axes over CAN (ODrive's by default)."""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from contextlib import ExitStack
from typing import TYPE_CHECKING, Any, Protocol, TextIO, cast

if TYPE_CHECKING:
    from ddmr.robotfile import RobotFile

__all__ = ["main", "register"]


class Emulated(Protocol):
    """What ``ddmr run --emulate`` needs of the in-process emulator."""

    @property
    def pose(self) -> tuple[float, float, float]: ...

    def stop(self) -> None: ...


def _emulator_error(truth: tuple[float, float, float], ref: tuple[float, float, float]) -> float:
    return math.hypot(truth[0] - ref[0], truth[1] - ref[1])


def _say(line: str, file: TextIO | None = None) -> None:
    # A dropped terminal (SIGHUP after ssh died), or one that cannot encode
    # the line, must not turn the summary into a traceback: the axes are
    # already stopped when this runs.
    try:
        print(line, file=file or sys.stdout, flush=True)
    except Exception:
        pass


def main(args: argparse.Namespace) -> int:
    """Bad arguments, an unusable ``--log`` and a bus that cannot open raise
    ``ValueError`` or ``OSError`` before anything is armed: ``ddmr.cli``
    reports either as one line, exit 2. Once the drives are involved, the
    exit status is the run's :class:`~ddmr.can.supervision.Fault`."""
    from ddmr.can.bus import open_bus
    from ddmr.can.drivers import VelocityInput, get_driver
    from ddmr.can.logs import LogSpec
    from ddmr.can.presets import preset
    from ddmr.can.realtime import use_realtime
    from ddmr.can.robot_args import load_robot
    from ddmr.can.runner import LOG_COLUMNS, MAX_START_ERROR, RunConfig, RunError, run
    from ddmr.can.signals import stop_signals
    from ddmr.can.supervision import Fault
    from ddmr.can.trace import TracedBus, check_trace_path
    from ddmr.trajectories import from_csv, is_path_file

    period: float | None
    if is_path_file(args.trajectory):  # a path file: t,x,y[,theta,v,w]
        if args.period is not None:
            raise ValueError("period applies to the periodic presets, not to a path file")
        traj = from_csv(args.trajectory)
        period = float(traj.params["t"][-1])  # the path's own length in time
    else:
        traj = preset(args.trajectory, args.period)
        period = cast("float | None", traj.params.get("period"))
    duration = args.duration if args.duration is not None else (period or 30.0)
    rf = load_robot(args, run=True)
    cfg = RunConfig(
        trajectory=traj,
        law=_law(args, rf),
        robot=rf.robot,
        duration=duration,
        start=cast("tuple[float, float, float]", None if args.start is None else tuple(args.start)),
        max_start_error=MAX_START_ERROR if rf.max_start_error is None else rf.max_start_error,
        rate=rf.rate,
        left_node=rf.left.node,
        right_node=rf.right.node,
        input_mode=VelocityInput(args.input_mode),
        driver=args.driver,
        vel_limit=rf.vel_limit,
        current_limit=rf.current_limit,
        gear_ratio=rf.gear_ratio,
        directions=rf.directions,
        startup_timeout=args.startup_timeout,
        startup_retries=args.startup_retries,
        heartbeat_timeout=args.heartbeat_timeout,
        stale_ticks=args.stale_ticks,
        follow_tolerance=args.follow_tolerance,
        follow_time=args.follow_time,
        vel_ramp_rate=args.vel_ramp_rate,
        jump_margin=args.jump_margin,
        send_error_limit=args.send_error_limit,
        send_error_window=args.send_error_window,
        dtype=args.dtype,
    )
    log = None
    if args.log:
        log = LogSpec(args.log, LOG_COLUMNS, args.log_format, args.overwrite)
        log.check()  # before anything moves; the file is created once armed
    if args.emulate and args.interface != "virtual":
        raise ValueError("--emulate needs --interface virtual")
    if args.drive_dynamics is not None and not args.emulate:
        raise ValueError("--drive-dynamics applies to the emulator: use it with --emulate")
    if args.trace is not None:
        # Start-up and shutdown ask for statuses with remote frames.
        asks = get_driver(cfg.driver).status_request(cfg.right_node) is not None
        check_trace_path(args.trace, sends_requests=asks)

    # Before the emulator's thread starts, which inherits the priority.
    use_realtime(args, "ddmr run")
    # Signals are caught from before the bus opens until the report is out.
    with stop_signals() as stop:
        with ExitStack() as stack:
            bus = open_bus(args.interface, args.channel, trace=args.trace)
            stack.callback(bus.shutdown)
            emu = None
            if args.emulate:
                emu = _start_emulator(stack, args, rf, cfg.start)
            show = None
            shown = []  # whether a status line waits for its newline
            if not args.quiet:

                def show(line: str) -> None:
                    shown.append(True)
                    try:
                        print(f"\r{line}", end="", file=sys.stderr, flush=True)
                    except Exception:
                        pass  # a console gone: the run goes on

            try:
                summary = run(bus, cfg, log, show, stop)
            except RunError as e:
                # The drives misbehaved (no heartbeat, not armed): a failure of
                # the run, not of its arguments, hence 1 and not 2.
                if shown:
                    _say("", sys.stderr)
                _say(f"ddmr run: {e}", sys.stderr)
                stack.close()
                cut = bus.cut() if isinstance(bus, TracedBus) else None
                if cut is not None:
                    _say(f"ddmr run: {cut}", sys.stderr)
                return int(Fault.STARTUP)
            if shown:
                _say("", sys.stderr)
        # Everything is stopped and closed; only the report is left. Closing
        # the trace flushes its writer: a failure there cuts it too.
        if isinstance(bus, TracedBus) and not any(n.startswith("trace ") for n in summary.notes):
            cut = bus.cut(summary.loop_start)
            if cut is not None:
                summary = dataclasses.replace(summary, notes=(*summary.notes, cut))
        if not summary.ok:
            _say(f"ddmr run: stopped: {summary.reason}", sys.stderr)
        for note in summary.notes:
            _say(f"ddmr run: {note}", sys.stderr)
        _say(summary.describe())
        if emu is not None:
            err = _emulator_error(emu.pose, summary.final_reference)
            _say(f"ground truth (in-process emulator): final position error {err * 100:.2f} cm")
        return summary.exit_status


def _law(args: argparse.Namespace, rf: RobotFile) -> Any:
    """``--law`` if given; else the robot file's law, with ``--zeta`` and
    ``--g`` over its parameters when that law is the scheduled one."""
    from ddmr.laws import build_law
    from ddmr.lawspec import parse_law

    dt = 1.0 / rf.rate
    tuned = {k: v for k, v in (("zeta", args.zeta), ("g", args.g)) if v is not None}
    if args.law:
        if tuned:
            raise ValueError("zeta and g are the scheduled law's: give them in --law instead")
        return parse_law(args.law, dt)
    if tuned and rf.law_name != "scheduled":
        raise ValueError(
            f"zeta and g are the scheduled law's, and the robot's law is {rf.law_name}: "
            f"use --law {rf.law_name}:key=value,..."
        )
    return build_law(rf.law_name, {**rf.law_params, **tuned}, dt)


def _start_emulator(
    stack: ExitStack, args: argparse.Namespace, rf: RobotFile, pose: tuple[float, float, float]
) -> Emulated:
    """The emulator of robot ``rf``, standing at ``pose`` (the run's start),
    on its own handle of the virtual bus, stopped when ``stack`` closes.

    Found through the ``ddmr.emulators`` entry point (:mod:`ddmr.plugins`):
    ddmr does not import the emulator's package by name.
    """
    from ddmr import plugins
    from ddmr.can.bus import open_bus

    start = plugins.emulator("odrive")
    emu_bus = open_bus("virtual", args.channel)
    stack.callback(emu_bus.shutdown)
    emu: Emulated = start(emu_bus, start=pose, robot=rf, dynamics=args.drive_dynamics)
    stack.callback(emu.stop)
    return emu


def _trajectory_name(text: str) -> str:
    """A preset's name in either spelling (figure-eight, figure_eight), or a path file."""
    from ddmr.cli import name
    from ddmr.trajectories import is_path_file

    return text if is_path_file(text) else name(text)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    from ddmr.can.bus import START, add_bus_arguments, add_robot_arguments
    from ddmr.can.drivers import DRIVERS
    from ddmr.can.presets import PRESETS
    from ddmr.can.realtime import add_realtime_argument
    from ddmr.can.robot_args import add_dynamics_argument, add_robot_file_arguments
    from ddmr.can.runner import MAX_START_ERROR
    from ddmr.can.supervision import EXIT_STATUS_HELP
    from ddmr.cli import output_file
    from ddmr.laws import LAWS

    p = sub.add_parser(
        "run",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=EXIT_STATUS_HELP
        + "\n\nEvery stop (end, fault, signal) zeroes both axes and sets them IDLE; "
        "see docs/fault-matrix.md.",
        help="track a trajectory with two ODrive motor drivers over CAN",
        description=(
            "The 100 Hz controller: waits for both drives' heartbeats, arms them in\n"
            "velocity control, tracks the trajectory from encoder odometry, then stops\n"
            "them (also on a supervised fault, SIGINT, SIGTERM or SIGHUP)."
        ),
    )
    add_bus_arguments(p)
    p.add_argument(
        "--trajectory",
        type=_trajectory_name,
        default="figure-eight",
        help="; ".join(f"{k}: {v[0]}" for k, v in PRESETS.items())
        + "; or FILE.csv, a path file with columns t,x,y[,theta,v,w]",
    )
    p.add_argument("--period", type=float, default=None, help="period of a periodic trajectory, s")
    p.add_argument("--duration", type=float, default=None, help="s (default: one period, or 30)")
    p.add_argument("--rate", type=float, default=None, help="loop rate, Hz (the robot file's)")
    add_robot_arguments(
        p,
        "where the robot stands at start-up (default: a path file's first pose; "
        f"{START} for a preset, where ddmr emulate puts the robot)",
        default=None,
    )
    add_robot_file_arguments(p)
    p.add_argument(
        "--max-start-error",
        type=float,
        default=None,
        metavar="M",
        help="refuse to arm when the start is farther than M m from the path's first position "
        f"(the robot file's; else {MAX_START_ERROR:g}); a larger M to drive the robot there",
    )
    p.add_argument("--zeta", type=float, default=None, help="scheduled gains' ζ (the file's)")
    p.add_argument("--g", type=float, default=None, help="scheduled gains' g (the file's)")
    p.add_argument(
        "--law",
        default=None,
        help="any law as NAME[:key=value,...], e.g. ltv:v_max=0.3 or ramsete:b=2,zeta=0.7 ("
        + "; ".join(f"{n}: {spec.summary}" for n, spec in LAWS.items() if not spec.required)
        + "; default: the robot file's)",
    )
    p.add_argument("--input-mode", choices=("passthrough", "vel-ramp"), default="passthrough")
    p.add_argument(
        "--driver",
        choices=sorted(DRIVERS),
        default="odrive",
        help="the drives' CAN protocol (odrive: ODrive CAN Simple)",
    )
    p.add_argument(
        "--vel-limit",
        type=float,
        default=None,
        help="drives' vel_limit, motor rev/s, sent with --current-limit (the file's; else none)",
    )
    p.add_argument(
        "--current-limit",
        type=float,
        default=None,
        help="drives' current limit, A, sent with --vel-limit (the file's; else not sent)",
    )
    p.add_argument("--dtype", choices=("float64", "float32"), default="float64")
    p.add_argument(
        "--startup-timeout",
        type=float,
        default=5.0,
        help="s, for each start-up stage: heartbeats, closed loop, encoder stream (5)",
    )
    p.add_argument(
        "--startup-retries",
        type=int,
        default=3,
        help="sends of each configuration frame, arming attempts (3)",
    )
    g = p.add_argument_group("supervision (each fault stops both axes; exit status below)")
    g.add_argument("--heartbeat-timeout", type=float, default=0.5, help="s (0.5)")
    g.add_argument(
        "--stale-ticks",
        type=int,
        default=20,
        help="ticks in a row without a new encoder estimate (20)",
    )
    g.add_argument(
        "--follow-tolerance",
        type=float,
        default=None,
        help="|encoder velocity - command|, rev/s (a quarter of vel_limit)",
    )
    g.add_argument("--follow-time", type=float, default=0.5, help="...for this long, s (0.5)")
    g.add_argument(
        "--vel-ramp-rate",
        type=float,
        default=1.0,
        help="the drives' VEL_RAMP rate, rev/s^2: lengthens the follow time (1)",
    )
    g.add_argument(
        "--jump-margin",
        type=float,
        default=2.0,
        help="implausible: a step or velocity beyond this x vel_limit (2)",
    )
    g.add_argument("--send-error-limit", type=int, default=5, help="refused sends... (5)")
    g.add_argument("--send-error-window", type=float, default=0.5, help="...within s (0.5)")
    p.add_argument("--log", type=output_file, default=None, help="per-step log (.csv or .jsonl)")
    p.add_argument("--log-format", choices=("csv", "jsonl"), default=None)
    p.add_argument("--overwrite", action="store_true", help="replace an existing --log file")
    p.add_argument("--quiet", action="store_true", help="no live status line")
    p.add_argument(
        "--emulate",
        action="store_true",
        help="also run the emulator in this process (with --interface virtual), "
        "from the same robot file",
    )
    add_dynamics_argument(p)
    add_realtime_argument(p)
    p.set_defaults(func=main)
