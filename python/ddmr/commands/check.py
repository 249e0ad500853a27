"""``ddmr check``: a robot file checked, and what it resolved to."""

from __future__ import annotations

import argparse

__all__ = ["register"]


def _check(args: argparse.Namespace) -> int:
    """Loads the file with every check ``ddmr run`` makes (a bad key is one
    line, exit 2) and prints the robot it describes."""
    from ddmr.robotfile import load

    for line in load(args.robot).describe():
        print(line)
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    from ddmr.robotfile import PRESETS

    p = sub.add_parser(
        "check",
        help="check a robot file and print what it resolves to",
        description=(
            "Reads a robot file (or a preset) with the checks ddmr run and ddmr emulate "
            "make, and prints the robot, its drives and its law, with every speed limit "
            "at the wheel and at the motor, in both units."
        ),
    )
    p.add_argument(
        "robot", metavar="ROBOT", help=f"a robot file (.toml) or a preset: {', '.join(PRESETS)}"
    )
    p.set_defaults(func=_check)
