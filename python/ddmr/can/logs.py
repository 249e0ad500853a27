"""Line logs: CSV or JSON lines, one record a line, flushed as written.

Line-buffered so that a process killed mid-run (the controller in the
watchdog test, a user's Ctrl-C) loses nothing it had written.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

__all__ = ["FORMATS", "LineLog", "log_format"]

#: File suffix → format.
FORMATS = {".csv": "csv", ".jsonl": "jsonl", ".ndjson": "jsonl", ".json": "jsonl"}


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
    """Writes rows of ``columns`` to ``path`` as CSV (with a header) or JSON lines."""

    def __init__(self, path: str | Path, columns: Sequence[str], fmt: str | None = None):
        self.path = Path(path)
        self.columns = tuple(columns)
        self.format = log_format(path, fmt)
        self._file = open(self.path, "w", buffering=1, newline="")
        self._csv = csv.writer(self._file, lineterminator="\n") if self.format == "csv" else None
        if self._csv is not None:
            self._csv.writerow(self.columns)

    def write(self, row: Sequence[Any]) -> None:
        """One record; ``row`` lists the values in column order."""
        if len(row) != len(self.columns):
            raise ValueError(f"row must have {len(self.columns)} values, got {len(row)}")
        if self._csv is not None:
            self._csv.writerow(row)
        else:
            rec = {k: _json_value(v) for k, v in zip(self.columns, row)}
            self._file.write(json.dumps(rec) + "\n")

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> LineLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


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
