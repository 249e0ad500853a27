"""``ddmr emulate``: two emulated ODrive axes and their robot on a CAN bus."""

from __future__ import annotations

import argparse
import signal
import sys
from collections.abc import Sequence
from contextlib import ExitStack
from pathlib import Path

__all__ = ["main", "register"]


#: The option groups the configuration fields' metadata names.
GROUPS = {"imperfections": "imperfections (off by default)"}


def _axis_config() -> type:
    """The emulated axes' settings (ODrive's: ``ddmr emulate`` emulates ODrive)."""
    from firmware_sim.drivers import get_emulated

    config: type = get_emulated("odrive").config_type
    return config


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The bus, the robot and its file's flags, then :class:`EmulatorConfig`'s
    and the axes' fields (:func:`ddmr.commands.flags.add_fields`)."""
    from ddmr.commands.can_options import (
        add_bus_options,
        add_dynamics_option,
        add_realtime_option,
        add_robot_options,
    )
    from ddmr.commands.flags import add_fields, output_file
    from firmware_sim.emulator import EmulatorConfig

    add_bus_options(p)
    p.add_argument("--overwrite", action="store_true", help="replace an existing --trace file")
    add_robot_options(p)
    add_dynamics_option(p)
    p.add_argument(
        "--encoder-cpr",
        dest="cpr",
        type=int,
        default=None,
        help="encoder counts per motor turn (default: the robot file's)",
    )
    p.add_argument(
        "--vel-limit",
        type=float,
        default=None,
        help="the drives' vel_limit until a Set_Limits, motor rev/s (default: the robot "
        "file's, else 2 or 1.5 x the motors' top speed, whichever is more)",
    )
    add_fields(p, EmulatorConfig, groups=GROUPS)
    add_fields(p, _axis_config(), groups=GROUPS)
    p.add_argument("--duration", type=float, default=None, help="stop after this many s")
    p.add_argument(
        "--log", type=output_file, default=None, help="ground-truth log (.csv or .jsonl)"
    )
    p.add_argument(
        "--log-format",
        choices=("csv", "jsonl"),
        default=None,
        help="the log's format (default: from the --log file's name)",
    )
    add_realtime_option(p)


def run(args: argparse.Namespace) -> int:
    """Bad arguments raise ``ValueError`` and a bus that cannot open ``OSError``:
    ``ddmr.cli.run_command`` reports either as one line, exit status 2."""
    from ddmr.can.bus import VIRTUAL_IS_ONE_PROCESS, bus_config
    from ddmr.can.logs import LineLog, LogSpec
    from ddmr.can.realtime import GcPause
    from ddmr.can.trace import TracedBus
    from ddmr.commands.can_options import load_robot, open_command_bus, use_realtime
    from ddmr.commands.flags import field_values
    from firmware_sim.emulator import LOG_COLUMNS, Emulator, EmulatorConfig
    from firmware_sim.plant import GroundTruth
    from firmware_sim.robot import emulator_config

    rf = load_robot(args)
    given = {k: getattr(args, k) for k in ("cpr", "vel_limit") if getattr(args, k) is not None}
    fields = {
        **field_values(args, EmulatorConfig, skip=("start",)),
        **field_values(args, _axis_config()),
    }
    cfg = emulator_config(rf, start=args.start, dynamics=args.drive_dynamics, **given, **fields)
    GroundTruth(cfg.robot, cfg.start, cfg.radius_scale)  # its checks, before any bus is open
    if args.duration is not None and not args.duration > 0:
        raise ValueError(f"duration must be > 0 s, got {args.duration!r}")
    # The ground-truth log is written as FILE.part and renamed to FILE when
    # the emulator stops, as ddmr run's log is: a file named FILE is always
    # complete. An existing FILE is replaced, as before.
    spec = (
        LogSpec(Path(args.log), LOG_COLUMNS, args.log_format, overwrite=True) if args.log else None
    )
    if spec is not None:
        spec.check()
    where = bus_config(args.interface, args.channel, args.bitrate)
    with ExitStack() as stack:
        bus = open_command_bus(args)
        stack.callback(bus.shutdown)
        log: LineLog | None = None
        if spec is not None:
            log = spec.open()
            stack.callback(log.close)
        emu = Emulator(bus, cfg, log)

        def on_signal(signum: int, _frame: object) -> None:
            emu.stop()

        signal.signal(signal.SIGTERM, on_signal)
        signal.signal(signal.SIGINT, on_signal)
        dyn = "with" if cfg.axis.drive is not None else "without"
        print(
            f"emulating {rf.name}: ODrive nodes {cfg.left_node} (left) and {cfg.right_node} "
            f"(right) {dyn} drive dynamics on {where['interface']}"
            + (f":{where['channel']}" if where.get("channel") else "")
            + "; Ctrl-C stops",
            file=sys.stderr,
            flush=True,
        )
        if where["interface"] == "virtual":
            print(f"ddmr emulate: note: {VIRTUAL_IS_ONE_PROCESS}", file=sys.stderr, flush=True)
        use_realtime(args, "ddmr emulate")
        with GcPause():
            emu.run(args.duration)
    x, y, th = emu.pose
    c = emu.counters
    print(
        f"stopped; true pose ({x:.4f}, {y:.4f}, {th:.4f}); frames rx {c.rx} tx {c.tx}, "
        f"malformed {c.malformed}, other nodes {c.foreign}, dropped {emu.dropped}, "
        f"send errors {c.tx_errors}",
        file=sys.stderr,
    )
    cut = bus.cut() if isinstance(bus, TracedBus) else None
    if cut is not None:  # the emulation went on; the record of it did not
        print(f"ddmr emulate: {cut}", file=sys.stderr)
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "emulate",
        help="emulate two ODrive motor drivers and their robot on a CAN bus",
        description=(
            "Two ODrive axes (CAN Simple, firmware 0.6) and the robot they move, with "
            "its ground-truth pose integrated by the core's RK4."
        ),
    )
    add_arguments(p)
    p.set_defaults(func=run)


def main(argv: Sequence[str] | None = None) -> int:
    from ddmr.cli import ArgumentParser, run_command

    p = ArgumentParser(prog="python -m firmware_sim")
    add_arguments(p)
    return run_command(p, run, p.parse_args(argv))
