"""Bit-for-bit comparison of two dicts of arrays, and of two closed-loop results.

Every float array is viewed as unsigned integers of its width and compared
element by element; NaNs are canonicalised first (IEEE 754 leaves an invalid
operation's NaN sign and payload to the hardware), so only NaN-ness counts.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ddmr._typing import FloatArray
from ddmr.errors import ParameterError, SimulationError
from ddmr.simulation import SimResult

#: The arrays of a ``SimResult`` in the order one step computes them, so that
#: of two fields differing at the same step the cause is reported first.
RESULT_FIELDS = ("t", "q", "q_ref", "u_ref", "e", "u_cmd", "wheel", "saturated", "u")

_UINT = {np.dtype(np.float64): np.uint64, np.dtype(np.float32): np.uint32}
_QNAN = {np.dtype(np.float64): np.float64(np.nan), np.dtype(np.float32): np.float32(np.nan)}


def bits(x: ArrayLike) -> NDArray[np.generic]:
    """The bit patterns of a float array (NaNs canonicalised); other dtypes as they are."""
    a: NDArray[np.generic] = np.asarray(x)
    if a.dtype not in _UINT:
        return a
    canonical = np.where(np.isnan(a), _QNAN[a.dtype], a)  # type: ignore[call-overload]
    return np.ascontiguousarray(canonical).view(_UINT[a.dtype])


def _hex(x: object, dtype: np.dtype) -> str:
    if dtype in _UINT:
        width = 16 if dtype == np.float64 else 8
        return f"0x{int(bits(np.asarray([x], dtype))[0]):0{width}x}"
    return repr(x)


@dataclass(frozen=True)
class Difference:
    """Where two results first differ."""

    step: int  #: row index (the step of a run, the row of a batch)
    field: str  #: array name, or ``"<length>"`` / ``"<error>"``
    column: int | None = None
    core: Any = None
    reference: Any = None
    core_bits: str = ""
    reference_bits: str = ""

    def __str__(self) -> str:
        where = self.field if self.column is None else f"{self.field}[{self.column}]"
        if self.field.startswith("<"):
            return (
                f"step {self.step}: {where} differs: "
                f"core {self.core!r}, reference {self.reference!r}"
            )
        return (
            f"step {self.step}, {where}: core {self.core!r} ({self.core_bits}), "
            f"reference {self.reference!r} ({self.reference_bits})"
        )


@dataclass
class Comparison:
    """The outcome of one check."""

    name: str
    dtype: str
    steps: int = 0  #: rows (steps) compared
    comparisons: int = 0  #: element-wise bit comparisons made
    difference: Difference | None = None
    notes: dict[str, object] = field(default_factory=dict)

    @property
    def identical(self) -> bool:
        return self.difference is None

    def __str__(self) -> str:
        status = "bit-identical" if self.identical else f"DIFFERS at {self.difference}"
        return (
            f"{self.dtype:8} {self.name:34} {self.steps:>7} rows "
            f"{self.comparisons:>9} comparisons  {status}"
        )


def compare_arrays(
    core: Mapping[str, FloatArray], reference: Mapping[str, FloatArray], fields: Sequence[str]
) -> tuple[Difference | None, int, int]:
    """Compares ``fields`` of two dicts of arrays (rows first) bit for bit.

    Returns the first difference (smallest row; at equal rows, the earliest
    field in ``fields``, then the lowest column), the number of element
    comparisons made and the number of rows.
    """
    first: Difference | None = None
    count = 0
    nrows = 0
    for name in fields:
        a, b = np.atleast_1d(core[name]), np.atleast_1d(reference[name])
        if a.dtype != b.dtype or a.shape[1:] != b.shape[1:]:
            d = Difference(0, f"<{name} dtype/shape>", None, (a.dtype, a.shape), (b.dtype, b.shape))
            return d, count, nrows
        n = min(len(a), len(b))
        nrows = max(nrows, n)
        a2, b2 = a[:n].reshape(n, -1), b[:n].reshape(n, -1)
        count += a2.size
        diff = bits(a2) != bits(b2)
        if diff.any():
            r, c = (int(i) for i in np.argwhere(diff)[0])
            if first is None or r < first.step:
                av, bv = a2[r, c], b2[r, c]
                col = None if a.ndim == 1 else c
                first = Difference(
                    r, name, col, av.item(), bv.item(), _hex(av, a.dtype), _hex(bv, b.dtype)
                )
        if len(a) != len(b) and (first is None or n < first.step):
            first = Difference(n, "<length>", None, len(a), len(b))
    return first, count, nrows


def error_fields(e: BaseException | None) -> tuple[object, ...] | None:
    """What two refusals must agree on: a ``ParameterError``'s ``(name,
    allowed, value, row)``, a ``SimulationError``'s step and the fields of its
    cause; never the message, whose numbers Rust and Python format differently.

    A NaN value is compared as NaN-ness (NaN != NaN). Another ``ValueError``
    (a shape the binding refused before the core saw it) keeps its type and
    message, so a mismatch still shows.
    """
    if e is None:
        return None
    if isinstance(e, SimulationError):
        return ("step", e.step, error_fields(e.error))
    if isinstance(e, ParameterError):
        v = e.value
        if isinstance(v, float) and math.isnan(v):
            v = "nan"
        return (e.name, e.allowed, v, e.row)
    return (type(e).__name__, str(e))


def _result_dict(res: SimResult) -> dict[str, FloatArray]:
    return {name: getattr(res, name) for name in RESULT_FIELDS}


def compare_results(
    name: str,
    core: tuple[SimResult, SimulationError | None],
    reference: tuple[SimResult, SimulationError | None],
    dtype: str,
) -> Comparison:
    """Compares two runs: every array of the result, then the refused step, if any."""
    (cr, ce), (rr, re) = core, reference
    d, count, n = compare_arrays(_result_dict(cr), _result_dict(rr), RESULT_FIELDS)
    c_err, r_err = error_fields(ce), error_fields(re)
    if d is None and c_err != r_err:
        d = Difference(len(cr), "<error>", None, c_err, r_err)
    return Comparison(name, dtype, n, count + 1, d)


def max_deviation(core: SimResult, reference: SimResult) -> dict[str, float]:
    """Largest absolute differences of a run: position (m), heading (rad), every field."""
    out = {}
    for name in (*RESULT_FIELDS[:-2], "u"):
        a = np.asarray(getattr(core, name), np.float64)
        b = np.asarray(getattr(reference, name), np.float64)
        n = min(len(a), len(b))
        out[name] = float(np.max(np.abs(a[:n] - b[:n]))) if n else 0.0
    a, b = core.q.astype(np.float64), reference.q.astype(np.float64)
    n = min(len(a), len(b))
    out["position"] = float(np.max(np.abs(a[:n, :2] - b[:n, :2])))
    out["heading"] = float(np.max(np.abs(a[:n, 2] - b[:n, 2])))
    return out
