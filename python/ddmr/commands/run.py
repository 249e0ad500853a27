"""``ddmr run``: the fixed-rate controller driving two axes over CAN (ODrive's by default).

Its options are :class:`~ddmr.can.runner.RunConfig`'s fields
(:func:`ddmr.commands.flags.add_fields`), the robot file's flags
(:mod:`ddmr.commands.can_options`) and the few that only a command line
has (the trajectory by name, the log, the in-process emulator).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from contextlib import ExitStack
from typing import TYPE_CHECKING, Any, Protocol, TextIO, cast

from ddmr.commands.can_options import (
    add_bus_options,
    add_dynamics_option,
    add_realtime_option,
    add_robot_options,
    load_robot,
    open_command_bus,
    use_realtime,
)
from ddmr.commands.flags import add_fields, field_values, name, output_file

if TYPE_CHECKING:
    from ddmr.robotfile import RobotFile

__all__ = ["law", "main", "reference", "register"]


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
    from ddmr.can.bus import VIRTUAL_IS_ONE_PROCESS, bus_config
    from ddmr.can.drivers import emulator, get_driver
    from ddmr.can.logs import LogSpec
    from ddmr.can.runner import LOG_COLUMNS, RunConfig, RunError, run
    from ddmr.can.signals import stop_signals
    from ddmr.can.supervision import Fault
    from ddmr.can.trace import TracedBus, check_trace_path

    rf = load_robot(args, run=True)
    cfg = run_config(
        args,
        rf,
        vel_limit=rf.vel_limit,
        current_limit=rf.current_limit,
        **field_values(args, RunConfig),
    )
    if args.fault is not None and args.firmware is None:
        raise ValueError("--fault applies to --firmware (injected by the emulator in lockstep)")
    if args.firmware is not None:
        from ddmr.commands.firmware_run import run_firmware

        return run_firmware(args, rf, cfg)
    log = None
    if args.log:
        log = LogSpec(args.log, LOG_COLUMNS, args.log_format, args.overwrite)
        log.check()  # before anything moves; the file is created once armed
    if args.emulate and bus_config(args.interface, args.channel)["interface"] != "virtual":
        raise ValueError("--emulate needs --interface virtual")
    if args.emulate:
        emulator(args.driver)  # before any bus opens: --driver names one
    if args.drive_dynamics is not None and not args.emulate:
        raise ValueError("--drive-dynamics applies to the emulator: use it with --emulate")
    if args.trace is not None:
        # Start-up and shutdown ask for statuses with remote frames.
        asks = get_driver(cfg.driver).status_request(cfg.right_node) is not None
        check_trace_path(args.trace, sends_requests=asks, overwrite=args.overwrite)

    # Before the emulator's thread starts, which inherits the priority.
    use_realtime(args, "ddmr run")
    # Signals are caught from before the bus opens until the report is out.
    with stop_signals() as stop:
        with ExitStack() as stack:
            bus = open_command_bus(args)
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
                alone = bus_config(args.interface, args.channel)["interface"] == "virtual"
                hint = f"; {VIRTUAL_IS_ONE_PROCESS}" if alone and not args.emulate else ""
                _say(f"ddmr run: {e}{hint}", sys.stderr)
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


def reference(args: argparse.Namespace, rf: RobotFile) -> tuple[Any, float]:
    """``--trajectory`` (a preset, with ``--period``, or a path file) and the
    run's duration: ``--duration``, else one period, the path's length, or 30 s.
    ``ddmr firmware build`` resolves the same words the same way."""
    from ddmr.can.presets import preset
    from ddmr.trajectories import from_csv, is_path_file

    period: float | None
    if is_path_file(args.trajectory):  # a path file: t,x,y[,theta,v,w]
        if args.period is not None:
            raise ValueError("period applies to the periodic presets, not to a path file")
        traj = from_csv(args.trajectory, rf.robot)  # waypoints are planned for the robot
        period = float(traj.params["t"][-1])  # the path's own length in time
    else:
        traj = preset(args.trajectory, args.period)
        period = cast("float | None", traj.params.get("period"))
    duration = args.duration if args.duration is not None else (period or 30.0)
    return traj, duration


def run_config(args: argparse.Namespace, rf: RobotFile, **fields: Any) -> Any:
    """The ``RunConfig`` of robot file ``rf`` and the command's words
    (:func:`reference`, :func:`law`), ``fields`` over the rest; its checks
    are the ones ``ddmr run`` makes before it arms anything, which ``ddmr
    firmware build`` makes too."""
    from ddmr.can.runner import MAX_START_ERROR, RunConfig

    traj, duration = reference(args, rf)
    return RunConfig(
        **{
            "trajectory": traj,
            "law": law(args, rf),
            "robot": rf.robot,
            "rate": rf.rate,
            "left_node": rf.left.node,
            "right_node": rf.right.node,
            "gear_ratio": rf.gear_ratio,
            "directions": rf.directions,
            "max_start_error": (
                MAX_START_ERROR if rf.max_start_error is None else rf.max_start_error
            ),
            **fields,
            "duration": duration,
        }
    )


def law(args: argparse.Namespace, rf: RobotFile) -> Any:
    """``--law`` if given; else the robot file's law, with ``--zeta`` and
    ``--g`` over its parameters when that law is the scheduled one."""
    from ddmr.laws import build_law
    from ddmr.lawspec import parse_law

    dt = 1.0 / rf.rate
    tuned = {
        k: v
        for k, v in (("zeta", getattr(args, "zeta", None)), ("g", getattr(args, "g", None)))
        if v is not None
    }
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
    """The emulator of ``--driver``'s drives and robot ``rf``, standing at
    ``pose`` (the run's start), on its own handle of the virtual bus, stopped
    when ``stack`` closes.

    The driver registry names each driver's emulator
    (:func:`ddmr.can.drivers.emulator`); ddmr does not import it otherwise.
    """
    from ddmr.can.bus import open_bus
    from ddmr.can.drivers import emulator

    emulated = emulator(args.driver)
    emu_bus = open_bus("virtual", args.channel)
    stack.callback(emu_bus.shutdown)
    emu: Emulated = emulated.start(emu_bus, start=pose, robot=rf, dynamics=args.drive_dynamics)
    stack.callback(emu.stop)
    return emu


def trajectory_name(text: str) -> str:
    """A preset's name in either spelling (figure-eight, figure_eight), or a path file."""
    from ddmr.trajectories import is_path_file

    return text if is_path_file(text) else name(text)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    from ddmr.can.presets import PRESETS
    from ddmr.can.runner import RunConfig
    from ddmr.can.supervision import EXIT_STATUS_HELP
    from ddmr.laws import LAWS

    p = sub.add_parser(
        "run",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=EXIT_STATUS_HELP
        + "\n\nEvery stop (end, fault, signal) zeroes both axes and sets them IDLE; "
        "see docs/fault-matrix.md.",
        help="track a trajectory with two motor drivers (ODrive's by default) over CAN",
        description=(
            "The fixed-rate controller (at the robot file's rate; 100 Hz for the presets):\n"
            "waits for both drives' heartbeats, arms them in velocity control, tracks the\n"
            "trajectory from encoder odometry, then stops them (also on a supervised fault,\n"
            "SIGINT, SIGTERM or SIGHUP)."
        ),
    )
    add_bus_options(p)
    p.add_argument(
        "--trajectory",
        type=trajectory_name,
        default="figure-eight",
        help="; ".join(f"{k}: {v[0]}" for k, v in PRESETS.items())
        + "; or FILE.csv, a path file with columns t,x,y[,theta,v,w] (default: %(default)s)",
    )
    p.add_argument("--period", type=float, default=None, help="period of a periodic trajectory, s")
    add_fields(
        p,
        RunConfig,
        groups={"supervision": "supervision (each fault stops both axes; exit status below)"},
        defaults={"duration": None},
        helps={"duration": "s (default: one period of the trajectory, or 30)"},
    )
    add_robot_options(p, run=True)
    p.add_argument("--zeta", type=float, default=None, help="scheduled gains' ζ (the file's)")
    p.add_argument("--g", type=float, default=None, help="scheduled gains' g (the file's)")
    p.add_argument(
        "--law",
        default=None,
        help="any law as NAME[:key=value,...], e.g. ltv:v_max=0.3 or ramsete:b=2,zeta=0.7 ("
        + "; ".join(f"{n}: {spec.summary}" for n, spec in LAWS.items() if not spec.required)
        + "; default: the robot file's)",
    )
    p.add_argument("--log", type=output_file, default=None, help="per-step log (.csv or .jsonl)")
    p.add_argument(
        "--log-format",
        choices=("csv", "jsonl"),
        default=None,
        help="the log's format (default: from the --log file's name)",
    )
    p.add_argument(
        "--overwrite", action="store_true", help="replace an existing --log or --trace file"
    )
    p.add_argument("--quiet", action="store_true", help="no live status line")
    p.add_argument(
        "--emulate",
        action="store_true",
        help="also run --driver's emulator in this process (with --interface virtual), "
        "from the same robot file",
    )
    p.add_argument(
        "--firmware",
        metavar="ELF",
        default=None,
        help="with --emulate: run the wheel loop as firmware instead, the qemu board's ELF "
        "(`ddmr firmware build`) under qemu-system-arm, in lockstep with the emulator "
        "(with --realtime: on its own timer at the loop rate, the emulator on the wall clock)",
    )
    p.add_argument(
        "--fault",
        metavar="KIND[:AXIS][@S]",
        default=None,
        help="with --firmware: the emulator injects a fault from S s of robot time "
        "(default 1) on AXIS, right (default) or left; KIND: stale-encoder (its estimates "
        "stop), heartbeat-lost, axis-error (the drive faults), estop (another node's "
        "Estop), short-frames (its estimates cut to 4 bytes)",
    )
    add_dynamics_option(p)
    add_realtime_option(p)
    p.set_defaults(func=main)
