"""The ``ddmr`` command line.

Each subcommand lives in its own module, which exposes
``register(subparsers)``; that function adds its parser and sets
``func(args) -> int`` as the parser default. Modules are imported lazily by
name so that ``ddmr --help`` stays fast and a command's dependencies (CAN,
matplotlib) load only when it runs.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

#: Modules that each add one subcommand.
COMMAND_MODULES = (
    "ddmr.demo",
    "ddmr.experiments.commands",
    "ddmr.can.cli",
    "firmware_sim.cli",
    "ddmr.parity_cli",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ddmr", description="Trajectory-tracking control for differential-drive robots."
    )
    parser.add_argument("--version", action="store_true", help="print the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.version:
        from ddmr import __version__

        print(__version__)
        return 0
    if args.command is None:
        parser.print_help()
        return 2
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
