"""``ddmr decode``: a CAN trace, frame by frame, decoded with the DBC.

Reads any trace python-can reads (candump ``.log``, Vector ``.asc`` and
``.blf``, PEAK ``.trc``), from ``ddmr run --trace`` or from a capture of a
real robot, and prints one line per frame: time, direction, id, node,
message and signals. Decoding is cantools' on the DBC ddmr ships (or one
given with ``--dbc``); a frame the DBC does not know is printed raw.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterator
from pathlib import Path

__all__ = ["decode_trace", "register", "run"]


def decode_trace(path: Path, dbc: Path | None = None) -> Iterator[str]:
    """The lines ``ddmr decode`` prints for the trace at ``path``, one per frame."""
    import can
    import cantools

    from ddmr.can.drivers.odrive.protocol import DBC_PATH

    db = cantools.database.load_file(str(dbc or DBC_PATH))
    if not isinstance(db, cantools.database.can.Database):
        raise ValueError(f"dbc {str(dbc)!r} is not a CAN database")
    t0 = None
    with can.LogReader(str(path)) as reader:
        for msg in reader:
            t0 = msg.timestamp if t0 is None else t0
            direction = "rx" if msg.is_rx else "tx"
            width = 8 if msg.is_extended_id else 3
            ident = f"{msg.arbitration_id:0{width}X}"
            head = f"{msg.timestamp - t0:12.6f} {direction} {ident}"
            if msg.is_error_frame:
                yield f"{head} error frame"
                continue
            raw = "RTR" if msg.is_remote_frame else (msg.data.hex(" ") or "(no data)")
            try:
                spec = db.get_message_by_frame_id(msg.arbitration_id)
            except KeyError:
                yield f"{head} node {msg.arbitration_id >> 5:2d} ? {raw}"
                continue
            name = spec.name
            if msg.is_remote_frame or not msg.data:
                yield f"{head} node {msg.arbitration_id >> 5:2d} {name} request ({raw})"
                continue
            try:
                signals = db.decode_message(
                    msg.arbitration_id, bytes(msg.data), decode_choices=True
                )
            except Exception as e:  # cantools raises several types for a bad payload
                yield f"{head} node {msg.arbitration_id >> 5:2d} {name} undecodable ({e}): {raw}"
                continue
            if not isinstance(signals, dict):  # a container message: not CAN Simple's
                yield f"{head} node {msg.arbitration_id >> 5:2d} {name} container: {raw}"
                continue
            text = ", ".join(f"{k}={_value(v)}" for k, v in signals.items())
            yield f"{head} node {msg.arbitration_id >> 5:2d} {name} {text}"


def _value(v: object) -> str:
    return f"{v:.9g}" if isinstance(v, float) else str(v)


def run(args: argparse.Namespace) -> int:
    if not args.trace.is_file():
        raise ValueError(f"trace {str(args.trace)!r} is not a file")
    if args.dbc is not None and not args.dbc.is_file():
        raise ValueError(f"dbc {str(args.dbc)!r} is not a file")
    try:
        for line in decode_trace(args.trace, args.dbc):
            print(line)
    except (ValueError, NotImplementedError) as e:  # python-can: an unknown or bad format
        raise ValueError(f"cannot read trace {str(args.trace)!r}: {e}") from e
    sys.stdout.flush()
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
