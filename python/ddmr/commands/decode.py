"""``ddmr decode``: a CAN trace, frame by frame (:func:`ddmr.can.trace_reader.decode_trace`)."""

from __future__ import annotations

import argparse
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

    torn: TornRecord | None = None
    for line in decode_trace(args.trace, args.dbc):
        if isinstance(line, TornRecord):
            torn = line
        else:
            print(line)
    sys.stdout.flush()
    if torn is not None:
        print(
            f"ddmr decode: trace {str(args.trace)!r} was cut while it was written: it ends "
            f"in a torn record ({torn.where}: {torn.detail}), not decoded",
            file=sys.stderr,
        )
    return 0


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
    p.set_defaults(func=run)
