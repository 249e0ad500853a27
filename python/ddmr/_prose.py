"""Words for a law or a trajectory from its own parameters, so that text
describing an instance (``ddmr compare``'s setup) cannot drift from it."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any


def number(x: Any) -> str:
    """``x`` (a number or a tuple of them) in the shortest form that reads back."""
    if isinstance(x, (tuple, list)):
        return "(" + ", ".join(number(v) for v in x) + ")"
    return f"{x:g}"


def phrase(title: str, symbols: Mapping[str, tuple[str, str]], params: Mapping[str, Any]) -> str:
    """``title (sym = value unit, ...)`` for the parameters ``symbols`` names."""
    parts = [
        f"{sym} = {number(params[name])}{' ' + unit if unit else ''}"
        for name, (sym, unit) in symbols.items()
    ]
    return f"{title} ({', '.join(parts)})" if parts else title
