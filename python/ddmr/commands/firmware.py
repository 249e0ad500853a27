"""``ddmr firmware build``: the wheel loop's firmware for a robot file.

The configuration (robot, drives, law, reference, duration, start) is read
from the same words ``ddmr run`` takes and checked by the same
:class:`~ddmr.can.runner.RunConfig`, then written as Rust source
(:mod:`ddmr.firmware.config`) and compiled into the ELF of ``--board``
(:mod:`ddmr.firmware.build`): ``qemu``, which ``ddmr run --firmware`` runs,
or ``stm32f446``, for the real board. Whatever the firmware cannot hold is
one line and exit status 2 before cargo runs.

A real board's CPU load can only be estimated here: ``--estimate-load``
builds the ``qemu`` board of the same configuration too, runs it in
lockstep against the emulator (where its instructions per step are exact)
and divides them by the board's clock, one instruction a cycle.
"""

from __future__ import annotations

import argparse
import shlex
import shutil
import sys
from pathlib import Path
from typing import Any

from ddmr.commands.can_options import add_robot_options, load_robot
from ddmr.commands.flags import output_file

__all__ = ["register"]


def _kib(n: int) -> str:
    return f"{n / 1024:.1f} KiB"


def _build(args: argparse.Namespace) -> int:
    from ddmr import outputs
    from ddmr.commands.run import run_config
    from ddmr.firmware.build import BOARDS, build_elf, find_crate, footprint
    from ddmr.firmware.config import rust_config

    crate = find_crate(args.crate)
    if args.estimate_load and args.board == "qemu":
        raise ValueError("--estimate-load estimates a real board's load: give --board stm32f446")
    if args.estimate_load and shutil.which("qemu-system-arm") is None:
        raise OSError(
            "--estimate-load needs qemu-system-arm (Debian: apt-get install qemu-system-arm)"
        )
    rf = load_robot(args, run=True)
    # the checks `ddmr run` makes before it arms anything; f32, the firmware's
    cfg = run_config(args, rf, start=args.start, dtype="float32")
    words = shlex.join(
        ["--robot", str(args.robot or rf.name), "--trajectory", str(args.trajectory)]
        + (["--law", args.law] if args.law else [])
    )
    text = rust_config(
        robot=cfg.robot,
        gear_ratio=cfg.gear_ratio,
        right=(rf.right.node, rf.right.direction),
        left=(rf.left.node, rf.left.direction),
        rate=cfg.rate,
        duration=cfg.duration,
        start=cfg.start,
        law=cfg.law,
        trajectory=cfg.trajectory,
        source=f"robot {rf.name}, from: ddmr firmware build {words}",
    )
    # Beside the ELF, named for it: what it was built from, for its user to read.
    config = args.output.with_suffix(".rs")
    with outputs.writing(config, "w") as f:  # cargo never reads half a configuration
        f.write(text)
    if args.config_only:
        print(f"wrote {config}")
        return 0
    board = BOARDS[args.board]
    print(
        f"building the {args.board} board for robot {rf.name} in {crate} (cargo) ...",
        file=sys.stderr,
    )
    try:
        elf = build_elf(crate, config, args.output, quiet=not args.verbose, board=args.board)
    except RuntimeError as e:
        print(f"ddmr firmware build: {e}", file=sys.stderr)
        return 1
    size = footprint(elf)
    print(
        f"wrote {elf}: the {args.board} board ({board.chip}), robot {rf.name}, "
        f"law {cfg.law.kind}, trajectory {cfg.trajectory.kind}, {cfg.duration:g} s at "
        f"{cfg.rate:g} Hz; flash {_kib(size.flash)} of {_kib(board.flash)}, "
        f"RAM {_kib(size.ram)} of {_kib(board.ram)} (static; the stack comes on top)"
    )
    if args.board != "qemu":
        if not args.estimate_load:
            print("no CPU load estimate (give --estimate-load to get one from a QEMU run)")
            return 0
        return _estimate_load(args, crate, config, cfg, rf, board)
    return 0


def _estimate_load(
    args: argparse.Namespace, crate: Path, config: Path, cfg: Any, rf: Any, board: Any
) -> int:
    """The ``qemu`` board of the same configuration, run in lockstep: its
    instructions per step (exact under ``-icount``) over ``board``'s clock."""
    import tempfile

    from ddmr.can.drivers import emulator
    from ddmr.commands.firmware_run import LOAD_FLAG
    from ddmr.firmware.build import build_elf

    with tempfile.TemporaryDirectory() as tmp:
        qemu_elf = build_elf(crate, config, Path(tmp) / "qemu.elf", quiet=not args.verbose)
        run = emulator("odrive").lockstep_firmware(
            qemu_elf,
            rf=rf,
            trajectory=cfg.trajectory,
            law=cfg.law,
            start=cfg.start,
            dynamics=None,
        )
    if run.end["fault"] != 0:
        print(
            f"ddmr firmware build: the QEMU run of this configuration stopped with exit "
            f"status {run.end['fault']}, so its instructions per step are no estimate",
            file=sys.stderr,
        )
        return 1
    mean, worst = run.instructions()
    period = 1.0 / cfg.rate
    load_mean, load_max = mean / board.clock / period, worst / board.clock / period
    print(
        f"est. CPU load at {board.clock / 1e6:g} MHz: {load_mean * 100:.2f} % of the "
        f"{period * 1e3:g} ms period mean, {load_max * 100:.2f} % at the max "
        f"({mean:.0f} and {worst:.0f} instructions per step in a {run.end['ticks']}-tick "
        "lockstep run under QEMU, one a cycle: an estimate, QEMU is not cycle-accurate "
        "and flash wait states add cycles)"
        + (f"; over {LOAD_FLAG:.0%} of the period" if load_max > LOAD_FLAG else "")
    )
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    from ddmr.commands.run import trajectory_name

    p = sub.add_parser(
        "firmware",
        help="build the wheel loop as Cortex-M4F firmware (see docs/firmware.md)",
        description="The wheel loop as firmware (crates/ddmr-fw); see docs/firmware.md.",
    )
    fsub = p.add_subparsers(dest="firmware_command", metavar="COMMAND", required=True)
    b = fsub.add_parser(
        "build",
        help="the firmware's ELF for a robot file, law and trajectory",
        description=(
            "Writes the firmware's configuration from the robot file and the --law and\n"
            "--trajectory words `ddmr run` takes, builds --board with cargo (needs the\n"
            "thumbv7em-none-eabihf target) and prints its flash and RAM use.\n"
            "Run it from the clone's root, or give --crate."
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    b.add_argument(
        "--trajectory",
        type=trajectory_name,
        default="figure-eight",
        help="a preset of `ddmr run`, or FILE.csv, a path file (t,x,y[,theta,v,w]; "
        "at most 8192 samples) (default: %(default)s)",
    )
    b.add_argument("--period", type=float, default=None, help="period of a periodic trajectory, s")
    b.add_argument(
        "--law",
        default=None,
        help="any law as NAME[:key=value,...], as `ddmr run --law` (default: the robot file's)",
    )
    b.add_argument(
        "--duration",
        type=float,
        default=None,
        help="s (default: one period of the trajectory, the path's length, or 30)",
    )
    b.add_argument(
        "--start",
        type=float,
        nargs=3,
        metavar=("X", "Y", "THETA"),
        default=None,
        help="where the robot stands, m, m, rad (default: a path file's first pose, "
        "or `ddmr run`'s start for a preset)",
    )
    # The robot flags of `ddmr run` but the drives' limits, which the
    # firmware does not send.
    add_robot_options(b)
    g = next(a for a in b._action_groups if a.title and a.title.startswith("robot"))
    g.add_argument("--rate", type=float, default=None, help="control loop rate, Hz")
    g.add_argument(
        "--max-start-error",
        type=float,
        default=None,
        metavar="M",
        help="refuse a start farther than M m from the path's first position",
    )
    b.add_argument(
        "-o",
        "--output",
        type=output_file,
        default=Path("ddmr-fw.elf"),
        help="the ELF to write, its configuration beside it as .rs (both replaced if there) "
        "(default: %(default)s)",
    )
    b.add_argument(
        "--crate",
        default=None,
        metavar="DIR",
        help="the firmware crate (default: crates/ddmr-fw under the current folder)",
    )
    b.add_argument(
        "--config-only",
        action="store_true",
        help="write the configuration's Rust source (beside -o, as .rs) and stop (no cargo)",
    )
    b.add_argument(
        "--board",
        choices=("qemu", "stm32f446"),
        default="qemu",
        help="the board to build: qemu (mps2-an386 under QEMU, for ddmr run --firmware) or "
        "stm32f446 (bxCAN1; see docs/firmware.md) (default: %(default)s)",
    )
    b.add_argument(
        "--estimate-load",
        action="store_true",
        help="with --board stm32f446: also build the qemu board of this configuration, run "
        "it in lockstep (needs qemu-system-arm) and estimate the CPU load at the board's clock",
    )
    b.add_argument("--verbose", action="store_true", help="show cargo's progress")
    b.set_defaults(func=_build)
