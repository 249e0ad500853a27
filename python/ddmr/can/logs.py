"""Line logs: CSV or JSON lines, one record a line, each on disk as written.

Every row goes to the file in one ``write`` of its own (no Python buffer), so
that a process killed mid-run (the controller in the watchdog test, a user's
Ctrl-C) loses nothing it had written. When the disk fills, a row may land
only in part; the file is then cut back to its last complete row, so a
reader never sees a torn record, and the error says how many rows were kept.

A log is never truncated by accident: :class:`LogSpec` checks its path before
anything moves and refuses an existing file unless told to overwrite it.

A run's log (``atomic=True``, as :class:`LogSpec` opens it) grows under
``FILE.part`` beside ``FILE`` (:func:`ddmr.outputs.partial_path`) and takes
its own name when it is closed, at the end of the run however it ended: a
file named ``FILE`` is always a finished log, and an existing ``FILE`` under
``--overwrite`` is replaced only then. A process killed outright (SIGKILL,
power) leaves its rows, every one complete, in ``FILE.part``.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO

from ddmr import outputs

__all__ = [
    "FORMATS",
    "LineLog",
    "LogPathError",
    "LogSpec",
    "LogWriteError",
    "log_format",
    "read_log",
]

#: File suffix → format.
FORMATS = {".csv": "csv", ".jsonl": "jsonl", ".ndjson": "jsonl", ".json": "jsonl"}


class LogPathError(ValueError):
    """The log's path cannot be used (found before anything moves)."""


class LogWriteError(OSError):
    """A row could not be written; the file ends with the last complete row."""


def log_format(path: str | Path, fmt: str | None = None) -> str:
    """``fmt`` if given, else the format named by the file's suffix."""
    if fmt is not None:
        if fmt not in ("csv", "jsonl"):
            raise ValueError(f"log format must be 'csv' or 'jsonl', got {fmt!r}")
        return fmt
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        raise ValueError(
            f"log file must end in one of {', '.join(FORMATS)} (or give the format), got {path!s}"
        )
    return FORMATS[suffix]


def _json_value(v: Any) -> Any:
    # JSON has no NaN/inf: write null rather than an invalid document.
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


class LineLog:
    """Writes rows of ``columns`` to ``path`` as CSV (with a header) or JSON lines.

    ``overwrite=False`` creates the file exclusively (an existing one is an
    error, never truncated). ``atomic=True`` writes ``FILE.part`` (created
    exclusively: another run writing it, or a killed one's rows, is never
    truncated) and renames it to ``FILE`` on :meth:`close`. ``file``
    replaces the opened file by any binary file object (tests use one that
    fills up like a disk).
    """

    def __init__(
        self,
        path: str | Path,
        columns: Sequence[str],
        fmt: str | None = None,
        *,
        overwrite: bool = True,
        atomic: bool = False,
        file: BinaryIO | None = None,
    ):
        self.path = Path(path)
        self.columns = tuple(columns)
        self.format = log_format(path, fmt)
        self.rows = 0  #: complete rows written
        self._good = 0  #: bytes of complete lines in the file
        self._overwrite = overwrite
        if atomic:  # a symlink's target; a device or FIFO in place
            self.path = outputs.target(self.path)
            atomic = outputs.is_replaceable(self.path)
        #: Where the rows go until close (``path`` itself unless atomic).
        self.writing = outputs.partial_path(self.path) if atomic else self.path
        self._file: BinaryIO = (
            file
            if file is not None
            else open(self.writing, "xb" if atomic or not overwrite else "wb", buffering=0)
        )
        self._closed = False
        if self.format == "csv":
            try:
                self._put(self._csv_line(self.columns), header=True)
            except OSError:
                self.close()
                raise

    @staticmethod
    def _csv_line(values: Sequence[Any]) -> str:
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerow(values)
        return buf.getvalue()

    def write(self, row: Sequence[Any]) -> None:
        """One record; ``row`` lists the values in column order."""
        if len(row) != len(self.columns):
            raise ValueError(f"row must have {len(self.columns)} values, got {len(row)}")
        if self.format == "csv":
            line = self._csv_line(row)
        else:
            line = json.dumps({k: _json_value(v) for k, v in zip(self.columns, row)}) + "\n"
        self._put(line)

    def _put(self, line: str, header: bool = False) -> None:
        data = memoryview(line.encode())
        try:
            while data:
                n = self._file.write(data)
                if n is None:  # a non-blocking raw file that took nothing
                    continue
                data = data[n:]
        except OSError as e:
            self._cut_back()
            what = "its header" if header else f"row {self.rows + 1}"
            raise LogWriteError(
                e.errno,
                f"cannot write {what} to log {self.path}: {e.strerror or e}; "
                f"{self.rows} complete rows kept",
            ) from e
        self._good += len(line.encode())
        if not header:
            self.rows += 1

    def _cut_back(self) -> None:
        # A partial row is worse than none: shrink the file to the complete
        # ones (shrinking needs no free space). Devices such as /dev/full
        # cannot be truncated; they keep nothing anyway.
        try:
            self._file.flush()
            os.ftruncate(self._file.fileno(), self._good)
        except (OSError, AttributeError, io.UnsupportedOperation):
            pass

    def close(self) -> None:
        """Closes the file and, for an atomic log, gives it its name. Never
        raises (it runs on the stop path): a log that cannot be renamed stays
        in ``FILE.part``, and a warning says so."""
        if self._closed:
            return
        self._closed = True
        try:
            self._file.close()
        except OSError:
            pass  # every complete row is already on disk
        if self.writing != self.path and self.format == "csv" and self._good == 0:
            # Not even the header was written (a full disk at the start):
            # there is no log to give a name, only an empty temporary.
            with contextlib.suppress(OSError):
                os.unlink(self.writing)
        elif self.writing != self.path:
            try:
                outputs.publish(self.writing, self.path, overwrite=self._overwrite)
            except OSError as e:
                why = "it exists" if isinstance(e, FileExistsError) else (e.strerror or str(e))
                warnings.warn(
                    f"log {self.path}: the {self.rows} rows stay in {self.writing} "
                    f"(cannot take the name: {why})",
                    RuntimeWarning,
                    stacklevel=2,
                )

    def __enter__(self) -> LineLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass(frozen=True)
class LogSpec:
    """A log to open once the run is armed: checked first, opened late.

    :meth:`check` finds the usual mistakes (no such directory, no write
    permission, an existing file) before the bus is even opened; :meth:`open`
    creates the file only when nothing is left that could stop the run from
    starting, so a run that never starts leaves any file there untouched.
    """

    path: Path
    columns: tuple[str, ...]
    fmt: str | None = None
    overwrite: bool = False

    def check(self) -> None:
        log_format(self.path, self.fmt)
        p = self.path
        parent = p.parent if str(p.parent) else Path(".")
        if p.is_dir():
            raise LogPathError(f"log {p} is a directory")
        part = outputs.partial_path(outputs.target(p))
        if outputs.is_replaceable(p) and (part.exists() or part.is_symlink()):
            raise LogPathError(
                f"log {part} exists: another run is writing {p.name}, or a killed one "
                "left its rows there (move it away first)"
            )
        if p.exists() or p.is_symlink():
            if not self.overwrite:
                raise LogPathError(f"log {p} exists (give --overwrite to replace it)")
            if not os.access(p, os.W_OK):
                raise LogPathError(f"log {p} is not writable")
            if not outputs.is_replaceable(p):
                return  # a device or FIFO, written in place
            # Replaced by renaming FILE.part onto it: the folder must take that.
            parent = outputs.target(p).parent
        if not parent.is_dir():
            raise LogPathError(f"log directory {parent} does not exist")
        if not os.access(parent, os.W_OK | os.X_OK):
            raise LogPathError(f"log directory {parent} is not writable")

    def open(self) -> LineLog:
        """The log, created now; raises :class:`LogPathError` if that fails."""
        try:
            return LineLog(self.path, self.columns, self.fmt, overwrite=self.overwrite, atomic=True)
        except FileExistsError:
            part = outputs.partial_path(self.path)
            raise LogPathError(f"log {part} exists: another run is writing it") from None
        except LogWriteError as e:
            raise LogPathError(e.strerror) from None
        except OSError as e:
            raise LogPathError(f"cannot open log {self.path}: {e.strerror or e}") from None


def read_log(path: str | Path) -> dict[str, list[float]]:
    """Reads a log written by :class:`LineLog` back into columns (for tests, analysis)."""
    path = Path(path)
    cols: dict[str, list[float]] = {}
    with open(path, newline="") as f:
        if log_format(path) == "csv":
            for rec in csv.DictReader(f):
                for k, v in rec.items():
                    cols.setdefault(k, []).append(float(v) if v not in ("", None) else math.nan)
        else:
            for line in f:
                if line.strip():
                    for k, v in json.loads(line).items():
                        cols.setdefault(k, []).append(math.nan if v is None else float(v))
    return cols
