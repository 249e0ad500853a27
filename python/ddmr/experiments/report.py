"""Tables for the terminal and for markdown, and CSV/JSON files for scripts."""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ddmr import outputs


def fmt(v: Any, spec: str = ".3g") -> str:
    """A number for a table; infinity prints as "never" (a signal that did not settle)."""
    if isinstance(v, float):
        if math.isinf(v):
            return "never"
        if math.isnan(v):
            return "-"
        return format(v, spec)
    if isinstance(v, (tuple, list)):
        return ", ".join(fmt(x, spec) for x in v)
    return str(v)


#: The widest line a table is printed in (characters): a terminal's width.
TABLE_WIDTH = 100


def text_table(
    headers: Sequence[str], rows: Sequence[Sequence[Any]], keys: int = 0, width: int | None = None
) -> str:
    """Aligned plain-text columns, at most ``width`` characters a line
    (:data:`TABLE_WIDTH`; ``width=0``: one block, however wide).

    A table wider than that is printed in blocks of columns one after the
    other, as pandas wraps a wide frame, each block led by the first ``keys``
    columns (the ones that name a row), so that every value is shown and
    every line still reads against its row's name.
    """
    limit = TABLE_WIDTH if width is None else width
    cells = [[str(h) for h in headers]] + [[fmt(v) for v in r] for r in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(headers))]

    def block(cols: list[int]) -> list[str]:
        lines = ["  ".join(row[i].rjust(widths[i]) for i in cols) for row in cells]
        lines.insert(1, "  ".join("-" * widths[i] for i in cols))
        return lines

    lead = list(range(min(keys, len(headers))))
    blocks: list[list[int]] = []
    cols = list(lead)
    for i in range(len(lead), len(headers)):
        used = sum(widths[j] + 2 for j in cols) - 2
        if cols != lead and limit and used + 2 + widths[i] > limit:
            blocks.append(cols)
            cols = [*lead]
        cols.append(i)
    blocks.append(cols)
    return "\n\n".join("\n".join(block(b)) for b in blocks)


def markdown_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A GitHub-flavoured markdown table."""
    out = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    out += ["| " + " | ".join(fmt(v) for v in r) + " |" for r in rows]
    return "\n".join(out)


def write_csv(path: str | Path, records: Sequence[dict[str, Any]]) -> None:
    """One row a record; tuple values are spread over columns name_0, name_1, ..."""
    flat = [_flatten(r) for r in records]
    keys = list(dict.fromkeys(k for r in flat for k in r))
    with outputs.writing(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(flat)


def write_json(path: str | Path, records: Sequence[dict[str, Any]], meta: dict[str, Any]) -> None:
    """Records and the settings that produced them (infinities as null)."""
    with outputs.writing(path, "w") as f:
        json.dump({"meta": meta, "records": _jsonable(list(records))}, f, indent=1)


def _flatten(r: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in r.items():
        if isinstance(v, (tuple, list)):
            for i, x in enumerate(v):
                out[f"{k}_{i}"] = x
        else:
            out[k] = v
    return out


def _jsonable(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    return v
