"""``ddmr firmware build``: the wheel loop's firmware for a robot file.

The configuration (robot, drives, law, reference, duration, start) is read
from the same words ``ddmr run`` takes and checked by the same
:class:`~ddmr.can.runner.RunConfig`, then written as Rust source
(:mod:`ddmr.firmware.config`) and compiled into the ``qemu`` board's ELF
(:mod:`ddmr.firmware.build`). Whatever the firmware cannot hold is one
line and exit status 2 before cargo runs.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from ddmr.commands.can_options import add_robot_options, load_robot
from ddmr.commands.flags import output_file

__all__ = ["register"]

#: QEMU's mps2-an386 memories (crates/ddmr-fw/memory.x), for the footprint line.
QEMU_FLASH = QEMU_RAM = 4 * 1024 * 1024


def _kib(n: int) -> str:
    return f"{n / 1024:.1f} KiB"


def _build(args: argparse.Namespace) -> int:
    from ddmr import outputs
    from ddmr.can.runner import MAX_START_ERROR, RunConfig
    from ddmr.commands.run import law, reference
    from ddmr.firmware.build import build_elf, find_crate, footprint
    from ddmr.firmware.config import rust_config

    crate = find_crate(args.crate)
    rf = load_robot(args, run=True)
    traj, duration = reference(args, rf)
    cfg = RunConfig(  # the checks `ddmr run` makes before it arms anything
        trajectory=traj,
        law=law(args, rf),
        robot=rf.robot,
        rate=rf.rate,
        left_node=rf.left.node,
        right_node=rf.right.node,
        gear_ratio=rf.gear_ratio,
        directions=rf.directions,
        max_start_error=MAX_START_ERROR if rf.max_start_error is None else rf.max_start_error,
        duration=duration,
        start=args.start,
        dtype="float32",  # the firmware's controller
    )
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
    print(f"building the qemu board for robot {rf.name} in {crate} (cargo) ...", file=sys.stderr)
    try:
        elf = build_elf(crate, config, args.output, quiet=not args.verbose)
    except RuntimeError as e:
        print(f"ddmr firmware build: {e}", file=sys.stderr)
        return 1
    size = footprint(elf)
    print(
        f"wrote {elf}: the qemu board (mps2-an386, Cortex-M4F), robot {rf.name}, "
        f"law {cfg.law.kind}, trajectory {cfg.trajectory.kind}, {cfg.duration:g} s at "
        f"{cfg.rate:g} Hz; flash {_kib(size.flash)} of {_kib(QEMU_FLASH)}, "
        f"RAM {_kib(size.ram)} of {_kib(QEMU_RAM)} (static; the stack comes on top)"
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
        help="the qemu board's ELF for a robot file, law and trajectory",
        description=(
            "Writes the firmware's configuration from the robot file and the --law and\n"
            "--trajectory words `ddmr run` takes, builds the qemu board with cargo\n"
            "(needs the thumbv7em-none-eabihf target) and prints its flash and RAM use.\n"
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
    b.add_argument("--verbose", action="store_true", help="show cargo's progress")
    b.set_defaults(func=_build)
