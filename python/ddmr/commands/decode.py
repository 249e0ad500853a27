"""``ddmr decode``: a CAN trace, frame by frame (:func:`ddmr.can.trace_reader.decode_trace`)."""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

__all__ = ["register", "run"]


def run(args: argparse.Namespace) -> int:
    """Prints the trace; a torn last record is said on stderr after every
    complete frame (exit 0: each frame there was has been decoded)."""
    if not args.trace.is_file():
        raise ValueError(f"trace {str(args.trace)!r} is not a file")
    if args.dbc is not None and not args.dbc.is_file():
        raise ValueError(f"dbc {str(args.dbc)!r} is not a file")
    from ddmr.can.trace_reader import TornRecord, decode_trace

    # One line a frame into a pipe or a file (for grep and wc -l); at a
    # terminal, lines that fit it, unless --wide.
    width = None if args.wide or not sys.stdout.isatty() else _terminal_width()
    torn: TornRecord | None = None
    for line in decode_trace(args.trace, args.dbc):
        if isinstance(line, TornRecord):
            torn = line
        else:
            print(line if width is None else _fit(line, width))
    sys.stdout.flush()
    if torn is not None:
        print(
            f"ddmr decode: trace {str(args.trace)!r} was cut while it was written: it ends "
            f"in a torn record ({torn.where}: {torn.detail}), not decoded",
            file=sys.stderr,
        )
    return 0


#: Where a frame's signals start in a line (after time, direction, id and
#: node): a continuation line is indented to there.
_INDENT = " " * 30


def _terminal_width() -> int:
    """The terminal's width, at least wide enough for a frame's head and a signal."""
    return max(60, shutil.get_terminal_size((100, 24)).columns)


def _fit(line: str, width: int) -> str:
    """``line`` in lines of at most ``width`` where it can be, broken only
    between signals (after ``A=1,``), never inside one, its head untouched."""
    if len(line) <= width:
        return line
    pieces = line.split(", ")
    out, cur = [], pieces[0]
    for p in pieces[1:]:
        if len(cur) + 2 + len(p) <= width:
            cur += ", " + p
        else:
            out.append(cur + ",")
            cur = _INDENT + p
    return "\n".join([*out, cur])


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "decode",
        help="print a CAN trace (.log, .asc, .blf, .trc) decoded with the DBC",
        description=(
            "Prints a CAN trace frame by frame, decoded with ddmr's ODrive CAN Simple DBC "
            "(or --dbc FILE): a trace of `ddmr run --trace`, or a capture from a real robot."
        ),
    )
    p.add_argument("trace", type=Path, help="the trace file")
    p.add_argument("--dbc", type=Path, help="decode with this DBC instead of ddmr's")
    p.add_argument(
        "--wide",
        action="store_true",
        help="one line a frame at a terminal too, however long (default there: lines that "
        "fit it; into a pipe or a file, always one line a frame)",
    )
    p.set_defaults(func=run)
