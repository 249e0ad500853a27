"""Reading a CAN trace back, frame by frame, decoded with the DBC (``ddmr decode``).

Reads any trace python-can reads (candump ``.log``, Vector ``.asc`` and
``.blf``, PEAK ``.trc``), from ``ddmr run --trace`` or from a capture of a
real robot, and prints one line per frame: time, direction, id, node,
message and signals. Which frames are CAN Simple messages, and which are
requests, is the core's codec's word (the one ``ddmr run`` speaks); the
signals are cantools' decoding with the DBC ddmr ships (or one given with
``--dbc``). A frame that is not a CAN Simple message is printed raw, with
what it is instead.

A trace cut while it was written (a full disk, a killed writer) ends in a
torn record: the text formats' last line without its newline. It is not
decoded as a frame; :func:`decode_trace` says so with a :class:`TornRecord`,
and ``ddmr decode`` on stderr, after every complete frame. Any other record
that cannot be read is an error naming its line (``.log``) or, in a
``.blf``, how many frames were read before it.
"""

from __future__ import annotations

import io
import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["TornRecord", "decode_trace"]

#: The direction column of a candump record without its ``R``/``T`` flag
#: (``candump -l`` writes none): not known, rather than taken for rx.
NO_DIRECTION = "??"


@dataclass(frozen=True)
class TornRecord:
    """The end of a trace that was cut while it was written: ``where`` (the
    line, or the frame after which a ``.blf`` ends) and what is there."""

    where: str
    detail: str


class _Unreadable(ValueError):
    """A record or a file that is not what its format says."""


def _text(path: Path) -> tuple[list[str], TornRecord | None]:
    """The complete lines of a text trace, and the torn last one if the file
    does not end with a newline (every writer ends each record with one)."""
    raw = path.read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        line = raw[: e.start].count(b"\n") + 1
        raise _Unreadable(f"line {line} is not text (byte {e.start})") from None
    lines = text.split("\n")
    last = lines.pop()  # "" when the file ends with a newline
    torn = TornRecord(f"line {len(lines) + 1}", repr(last[:40])) if last.strip() else None
    return lines, torn


def _candump(path: Path) -> Iterator[tuple[Any, str | None] | TornRecord]:
    """The frames of a candump ``.log``, each with its direction (None without
    a flag), parsed one line at a time by python-can so that a malformed line
    is named."""
    import can

    lines, torn = _text(path)
    for number, line in enumerate(lines, 1):
        record = line.strip()
        if not record:
            continue
        flag = record[-2:].lower()
        direction = {" r": "rx", " t": "tx"}.get(flag)
        try:
            msgs = list(can.CanutilsLogReader(io.StringIO(record)))
        except (ValueError, IndexError) as e:
            raise _Unreadable(
                f"line {number} is not a candump record ({e}): {record[:60]!r}"
            ) from None
        if len(msgs) != 1:
            raise _Unreadable(f"line {number} is not a candump record: {record[:60]!r}")
        yield msgs[0], direction
    if torn is not None:
        yield torn


def _vector_or_peak(path: Path, suffix: str) -> Iterator[tuple[Any, str | None] | TornRecord]:
    import can

    lines, torn = _text(path)
    reader_type = can.ASCReader if suffix == ".asc" else can.TRCReader
    try:
        reader = reader_type(io.StringIO("\n".join(lines) + "\n"))
        for msg in reader:
            yield msg, "rx" if msg.is_rx else "tx"
    except (ValueError, IndexError, KeyError) as e:
        raise _Unreadable(f"not a {suffix} trace python-can reads ({e})") from None
    if torn is not None:
        yield torn


def _blf(path: Path) -> Iterator[tuple[Any, str | None] | TornRecord]:
    import can

    frames = 0
    try:
        with can.BLFReader(str(path)) as reader:
            said, size = reader.file_size, os.fstat(reader.file.fileno()).st_size
            for msg in reader:
                frames += 1
                yield msg, "rx" if msg.is_rx else "tx"
    except Exception as e:  # struct.error, zlib.error, BLFParseError: a cut or foreign file
        what = f"{type(e).__name__}: {e}".splitlines()[0]
        where = "not a BLF file" if frames == 0 else f"cut or damaged after {frames} frames"
        raise _Unreadable(f"{where} ({what})") from None
    # The writer puts the file's size in the header when it closes the file:
    # a file of another size was cut, or its writer never finished it (and
    # the frames of its last, unwritten container are not in it).
    if said != size:
        yield TornRecord(
            f"after frame {frames}", f"its header says {said} bytes, the file has {size}"
        )


def _records(path: Path) -> Iterator[tuple[Any, str | None] | TornRecord]:
    suffix = path.suffix.lower()
    if suffix == ".log":
        return _candump(path)
    if suffix in (".asc", ".trc"):
        return _vector_or_peak(path, suffix)
    if suffix == ".blf":
        return _blf(path)
    raise _Unreadable("not a trace: the name must end in .log, .asc, .blf or .trc")


def _database(dbc: Path | None) -> Any:
    import cantools

    from ddmr.can.drivers.odrive.protocol import DBC_PATH

    try:
        db = cantools.database.load_file(str(dbc or DBC_PATH))
    except Exception as e:  # cantools: UnsupportedDatabaseFormatError, parse errors, OSError
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise ValueError(f"dbc {str(dbc)!r} is not a DBC file cantools reads: {first}") from None
    if not isinstance(db, cantools.database.can.Database):
        raise ValueError(f"dbc {str(dbc)!r} is not a CAN database")
    return db


def decode_trace(path: Path, dbc: Path | None = None) -> Iterator[str | TornRecord]:
    """The lines ``ddmr decode`` prints for the trace at ``path``, one per frame,
    and at the end a :class:`TornRecord` if the trace was cut mid-record.
    Raises ``ValueError`` (one line) for a DBC or a record that cannot be read."""
    from ddmr.can.drivers.odrive.protocol import CanCodecError, decode

    db = _database(dbc)
    t0 = None
    try:
        for record in _records(path):
            if isinstance(record, TornRecord):
                yield record
                continue
            msg, direction = record
            t0 = msg.timestamp if t0 is None else t0
            width = 8 if msg.is_extended_id else 3
            ident = f"{msg.arbitration_id:0{width}X}"
            head = f"{msg.timestamp - t0:12.6f} {direction or NO_DIRECTION} {ident}"
            if msg.is_error_frame:
                yield f"{head} error frame"
                continue
            raw = "RTR" if msg.is_remote_frame else (msg.data.hex(" ") or "(no data)")
            if msg.is_fd:
                yield f"{head} CAN FD frame, not CAN Simple (classic CAN only): {raw}"
                continue
            if msg.is_extended_id:
                yield f"{head} 29-bit id, not CAN Simple (11-bit ids only): {raw}"
                continue
            node = msg.arbitration_id >> 5
            try:
                spec = db.get_message_by_frame_id(msg.arbitration_id)
            except KeyError:
                yield f"{head} node {node:2d} ? {raw}"
                continue
            try:
                request = decode(msg).is_request
            except CanCodecError as e:  # the protocol's word on what the frame is not
                yield f"{head} node {node:2d} {spec.name} not CAN Simple ({e}): {raw}"
                continue
            if request:
                yield f"{head} node {node:2d} {spec.name} request ({raw})"
                continue
            try:
                signals = db.decode_message(
                    msg.arbitration_id, bytes(msg.data), decode_choices=True
                )
            except Exception as e:  # cantools raises several types for a bad payload
                yield f"{head} node {node:2d} {spec.name} undecodable ({e}): {raw}"
                continue
            if not isinstance(signals, dict):  # a container message: not CAN Simple's
                yield f"{head} node {node:2d} {spec.name} container: {raw}"
                continue
            text = ", ".join(f"{k}={_value(v)}" for k, v in signals.items())
            yield f"{head} node {node:2d} {spec.name} {text}"
    except (_Unreadable, OSError) as e:
        why = e.strerror if isinstance(e, OSError) and e.strerror else str(e)
        raise ValueError(f"cannot read trace {str(path)!r}: {why}") from None


def _value(v: object) -> str:
    return f"{v:.9g}" if isinstance(v, float) else str(v)
