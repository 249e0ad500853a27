"""Path files: a timed path or waypoints in CSV, read with errors that name
the file and the row, and a path written back.

Two shapes, told apart by the header:

- a **timed path**: ``t, x, y`` and optionally ``theta, v, w`` (s, m, m, rad,
  m/s, rad/s), as a planner or a recorded run writes it;
- **waypoints**: ``x, y`` only (m), which the caller plans into a timed path
  with the robot's limits (:func:`ddmr.trajectories.through_waypoints`).

Why not ``numpy.genfromtxt``: it turns text in a number column into NaN and
reports a short row by its index among the data rows, so a user learns
neither which row nor what was wrong; a path file is at most a few hundred
thousand rows, and :mod:`csv` with one ``float()`` per field says both.
"""

from __future__ import annotations

import csv
import math
import os
import warnings
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ddmr._typing import FloatArray
from ddmr.outputs import writing

__all__ = [
    "CSV_COLUMNS",
    "WAYPOINT_COLUMNS",
    "PathTable",
    "check_heading_units",
    "read",
    "write",
]

#: The columns a timed path file may have, in their units: s, m, m, rad, m/s, rad/s.
CSV_COLUMNS = ("t", "x", "y", "theta", "v", "w")
#: Of them, the ones a timed path file must have.
CSV_REQUIRED = ("t", "x", "y")
#: The columns of a waypoint file (m).
WAYPOINT_COLUMNS = ("x", "y")

#: Heading mismatches of :func:`check_heading_units` (rad, median over the
#: moving samples): below the first, a reading of θ explains the path's
#: direction of travel; above the second, it does not.
HEADING_EXPLAINS, HEADING_CONTRADICTS = 0.1, 0.3


@dataclass(frozen=True)
class PathTable:
    """A path file's columns, checked: every value a finite number, ``t``
    (when there is one) strictly increasing, at least two rows."""

    source: str  #: the file, as given
    columns: Mapping[str, FloatArray]  #: by header name, in the file's order

    @property
    def timed(self) -> bool:
        """Whether it is a timed path (it has ``t``) rather than waypoints."""
        return "t" in self.columns


def _where(path: str | os.PathLike[str]) -> str:
    return f"trajectory file {os.fspath(path)!r}"


def _header(names: list[str], where: str, line: int) -> None:
    unknown = [c for c in names if c not in CSV_COLUMNS]
    if unknown:
        raise ValueError(
            f"{where}: unknown column {', '.join(map(repr, unknown))} in the header "
            f"(line {line}; known: {', '.join(CSV_COLUMNS)})"
        )
    twice = sorted({c for c in names if names.count(c) > 1}, key=names.index)
    if twice:
        raise ValueError(f"{where}: column {', '.join(twice)} given more than once")
    if "t" not in names and set(names) - set(WAYPOINT_COLUMNS):
        extra = ", ".join(c for c in names if c not in WAYPOINT_COLUMNS)
        raise ValueError(
            f"{where}: column {extra} needs a t column (a timed path t,x,y[,theta,v,w]); "
            "waypoints have x,y only"
        )
    missing = [c for c in (CSV_REQUIRED if "t" in names else WAYPOINT_COLUMNS) if c not in names]
    if missing:
        raise ValueError(
            f"{where} needs columns t,x,y[,theta,v,w] (a timed path) or x,y (waypoints); "
            f"missing {', '.join(missing)}"
        )


def read(path: str | os.PathLike[str]) -> PathTable:
    """The columns of the path file ``path``.

    The header must name known columns, each once (a ``thetaa`` or a second
    ``x`` is a typo, never ignored); a UTF-8 byte-order mark (as spreadsheets
    write) is allowed; blank lines are skipped. A row error names the file
    and the line, as compilers do: ``path.csv:5: t must increase (4 after
    4)``. A ``theta`` column in degrees is refused or warned about
    (:func:`check_heading_units`).
    """
    name, where = os.fspath(path), _where(path)
    try:
        with open(path, encoding="utf-8-sig", newline="") as f:
            text = f.read()
    except (OSError, UnicodeDecodeError) as e:
        why = e.strerror if isinstance(e, OSError) and e.strerror else str(e)
        raise ValueError(f"{where}: cannot read it ({why})") from None
    rows = [
        (i, r) for i, r in enumerate(csv.reader(text.splitlines()), 1) if any(c.strip() for c in r)
    ]
    if not rows:
        raise ValueError(
            f"{where} is empty: it needs a header t,x,y[,theta,v,w] (or x,y for waypoints) and rows"
        )
    head_line, header = rows[0]
    names = [c.strip() for c in header]
    _header(names, where, head_line)
    body = rows[1:]
    if len(body) < 2:
        raise ValueError(f"{where}: needs at least 2 rows under the header, got {len(body)}")
    data = np.empty((len(body), len(names)))
    for r, (line, fields) in enumerate(body):
        if len(fields) != len(names):
            raise ValueError(
                f"{name}:{line}: {len(fields)} values for the header's {len(names)} columns "
                f"({','.join(names)})"
            )
        for c, (col, text_value) in enumerate(zip(names, fields)):
            try:
                v = float(text_value)
            except ValueError:
                raise ValueError(
                    f"{name}:{line}: {col} must be a number, got {text_value.strip()!r}"
                ) from None
            if not math.isfinite(v):
                raise ValueError(f"{name}:{line}: {col} must be finite, got {text_value.strip()}")
            data[r, c] = v
    cols = {c: np.ascontiguousarray(data[:, i]) for i, c in enumerate(names)}
    if "t" in cols:
        t = cols["t"]
        bad = np.flatnonzero(np.diff(t) <= 0)
        if len(bad):
            i = int(bad[0]) + 1
            raise ValueError(f"{name}:{body[i][0]}: t must increase ({t[i]:g} after {t[i - 1]:g})")
    if "theta" in cols:
        check_heading_units(cols["x"], cols["y"], cols["theta"], where)
    return PathTable(name, cols)


def check_heading_units(x: FloatArray, y: FloatArray, theta: FloatArray, where: str) -> None:
    """Refuses a θ column that is in degrees, and warns about one that may be.

    A wheeled robot's heading is its direction of travel (or the opposite,
    backing up): atan2 of the path's velocity, here from central differences
    of x and y over the samples that move. The check reads θ both ways: if
    θ·π/180 matches that direction (median mismatch below
    :data:`HEADING_EXPLAINS`, or π off all along: backing up) and θ itself does
    not (above :data:`HEADING_CONTRADICTS`), the column is in degrees. A path
    whose θ matches neither reading is left alone (a reference may ask for a
    heading of its own), as is one that never moves (nothing to compare
    with); but where the path does not confirm radians, a column whose values
    look like degrees all the same (|θ| beyond 2π) gets a UserWarning, as an
    angle argument does.
    """
    dx, dy = np.gradient(x), np.gradient(y)
    moving = np.hypot(dx, dy) > 1e-9 * max(1.0, float(np.max(np.abs(np.r_[x, y]), initial=0.0)))
    good = moving & np.isfinite(theta) & np.isfinite(dx) & np.isfinite(dy)
    if np.any(good):
        travel = np.arctan2(dy[good], dx[good])

        def mismatch(th: FloatArray) -> float:
            d = np.abs(np.remainder(th - travel + np.pi, 2 * np.pi) - np.pi)  # in [0, π]
            return float(min(np.median(d), np.median(np.pi - d)))  # or backing up all along

        as_rad = mismatch(theta[good])
        as_deg = mismatch(np.deg2rad(theta[good]))
        if as_deg < HEADING_EXPLAINS and as_rad > HEADING_CONTRADICTS:
            raise ValueError(
                f"{where}: column theta looks like degrees (as degrees it is the path's "
                f"direction of travel within {as_deg:.2g} rad, as radians it is off by "
                f"{as_rad:.2g} rad): give theta in radians (degrees × π/180)"
            )
        if as_rad < HEADING_EXPLAINS:
            return  # radians, confirmed by the path itself (wound up beyond 2π or not)
    # (A heading in whole steps of 45 or 90 reaches 45 at the latest: this
    # bound catches those too.)
    top = float(np.max(np.abs(theta), initial=0.0))
    if top > 2 * math.pi:
        warnings.warn(
            f"{where}: column theta may be in degrees (|theta| reaches {top:g}, beyond 2π); "
            "headings are in radians (degrees × π/180)",
            UserWarning,
            stacklevel=3,
        )


def write(
    columns: Mapping[str, FloatArray],
    path: str | os.PathLike[str],
    *,
    overwrite: bool = False,
) -> None:
    """``columns`` (named as :data:`CSV_COLUMNS`) as a path file at ``path``.

    Each value is written as the shortest text that reads back as the same
    float (``repr``), so :func:`read` gives back every bit. The file is
    complete or absent (:func:`ddmr.outputs.writing`); an existing one is
    replaced only with ``overwrite``.
    """
    names = [c for c in CSV_COLUMNS if c in columns]
    unknown = sorted(set(columns) - set(CSV_COLUMNS))
    if unknown:
        raise ValueError(f"columns must be among {', '.join(CSV_COLUMNS)}, got {unknown}")
    cols = [np.asarray(columns[c], dtype=np.float64) for c in names]
    with writing(path, newline="", encoding="utf-8", overwrite=overwrite) as f:
        out = csv.writer(f, lineterminator="\n")
        out.writerow(names)
        out.writerows(zip(*(map(repr, map(float, c)) for c in cols)))
