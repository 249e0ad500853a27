"""The ``ddmr`` command line.

Each subcommand lives in its own module of :mod:`ddmr.commands`, named by
the subcommand, which exposes ``register(subparsers)``; that function adds
its parser and sets ``func(args) -> int`` as the parser default. This
module only assembles them. Modules are imported lazily by
name so that ``ddmr --help`` stays fast and a command's dependencies (CAN,
matplotlib) load only when it runs.

Every failure a user can cause ends the same way: one line on stderr,
``ddmr COMMAND: error: MESSAGE``, and exit status 2. Commands validate what
is cheap to validate while parsing (:mod:`ddmr.commands.flags`) and otherwise let
the API raise; :func:`run_command` turns the API's ``ValueError`` (which
names the argument and its allowed range) and ``OSError`` into that line, so
no command needs its own ``try``.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import warnings
from collections.abc import Callable, Sequence
from typing import NoReturn, TextIO

__all__ = ["ArgumentParser", "build_parser", "main", "run_command"]

#: Modules that each add one subcommand.
COMMAND_MODULES = tuple(
    f"ddmr.commands.{name}"
    for name in ("run", "decode", "parity", "sweep", "compare", "plan", "check", "firmware", "demo")
)


def _one_line(message: str) -> str:
    # Messages from python-can or the OS may hold newlines; the contract is one line.
    return " ".join(str(message).split())


class ArgumentParser(argparse.ArgumentParser):
    """argparse, with every error on one line and exit status 2.

    argparse prints the usage block before its message; for a command with a
    dozen options that buries the one line saying what is wrong, and a script
    reading stderr would see a different number of lines per command.
    ``--help`` still shows the usage.
    """

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {_one_line(message)}\n")


# --- running a command -------------------------------------------------------------------


def _optional_modules() -> dict[str, str]:
    from ddmr.experiments import extras

    return extras.MODULES


def run_command(
    parser: argparse.ArgumentParser,
    func: Callable[[argparse.Namespace], int],
    args: argparse.Namespace,
) -> int:
    """``func(args)``, with the errors a user can cause reported by ``parser.error``.

    ``ValueError`` is bad input (the API's message names the argument);
    ``OSError`` is a file or bus that cannot be opened; a missing optional
    module says which extra brings it. Warnings print as one line each.
    Anything else is a bug in ddmr and keeps its traceback.
    """
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _warning_line(parser.prog)
            return int(func(args))
    except KeyboardInterrupt:
        print(f"{parser.prog}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # `ddmr sweep | head`: the reader has gone; nothing left to tell it.
        # Python would otherwise complain again while flushing stdout at exit.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except ModuleNotFoundError as e:
        modules = _optional_modules()
        if e.name not in modules:
            raise
        from ddmr.experiments.extras import MissingExtraError, missing

        parser.error(str(e) if isinstance(e, MissingExtraError) else missing(e.name))
    except (ValueError, OSError) as e:
        parser.error(_describe(e))


def _describe(e: Exception) -> str:
    if isinstance(e, OSError) and e.filename is not None and e.strerror:
        return f"cannot open {str(e.filename)!r}: {e.strerror}"
    return str(e) or type(e).__name__


def _warning_line(prog: str) -> Callable[..., None]:
    """A ``warnings.showwarning`` that prints each distinct message once, on one line
    (Python's own adds the file, the line number and the source line)."""
    shown: set[str] = set()

    def show(
        message: Warning | str,
        category: type[Warning],
        filename: str,
        lineno: int,
        file: TextIO | None = None,
        line: str | None = None,
    ) -> None:
        text = _one_line(str(message))
        if text not in shown:
            shown.add(text)
            print(f"{prog}: warning: {text}", file=sys.stderr)

    return show


def build_parser() -> argparse.ArgumentParser:
    parser = ArgumentParser(
        prog="ddmr", description="Trajectory-tracking control for differential-drive robots."
    )
    parser.add_argument("--version", action="store_true", help="print the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in COMMAND_MODULES:
        importlib.import_module(module).register(sub)
    # Commands of other installed packages (`ddmr emulate`): by entry point.
    from ddmr import plugins

    for plugin in plugins.command_modules():
        plugin.register(sub)
    return parser


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action.choices
    return {}


def version_line() -> str:
    """``ddmr 0.1.0 (core 0.1.0, _core.abi3.so for x86_64)``: the package, and the
    compiled core it runs (its own version and file, which say which build)."""
    import platform
    from pathlib import Path

    from ddmr import __version__, _core

    core = Path(_core.__file__ or "_core").name
    return f"ddmr {__version__} (core {_core.__version__}, {core} for {platform.machine()})"


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args, unknown = parser.parse_known_args(argv)
    commands = _subcommands(parser)
    if unknown:
        # argparse would blame `ddmr`; the options belong to the subcommand.
        where = commands[args.command] if args.command else parser
        where.error(f"unrecognized arguments: {' '.join(unknown)}")
    if args.version:
        print(version_line())
        return 0
    if args.command is None:
        parser.error(f"a command is required: one of {', '.join(commands)} (ddmr --help says more)")
    return run_command(commands[args.command], args.func, args)


if __name__ == "__main__":
    sys.exit(main())
