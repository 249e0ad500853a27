"""Tracking laws by name: the one table every text-to-law path goes through.

A robot file (``[controller] law = ...``) and the command line
(``--law NAME[:key=value,...]``, :mod:`ddmr.lawspec`) both build laws here,
so a law added to :mod:`ddmr.controllers` is added once, in :data:`LAWS`,
and is then available to both. Names are spelled with hyphens
(``pole-placement``); underscores are accepted too. Omitted parameters take
the defaults of :mod:`ddmr.controllers` and :class:`ddmr.Gains`; the LTV law
is discretised for the loop's own period.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from ddmr import _core, controllers
from ddmr._core import Gains, Law

__all__ = ["LAWS", "LawSpec", "build_law", "law_name"]


@dataclass(frozen=True)
class LawSpec:
    """How a law is built from named parameters and the loop period."""

    parameters: tuple[str, ...]
    build: Callable[[dict[str, Any], float], Gains | Law]
    summary: str
    required: tuple[str, ...] = ()


def _ltv(p: dict[str, Any], dt: float) -> Law:
    q = (p.pop("q_x", 0.0625), p.pop("q_y", 0.125), p.pop("q_theta", 2.0))
    r = (p.pop("r_v", 1.0), p.pop("r_w", 2.0))
    return controllers.ltv(q, r, dt=dt, **p)


#: Every law by its name.
LAWS: dict[str, LawSpec] = {
    "scheduled": LawSpec(
        ("zeta", "g"),
        lambda p, dt: Gains.scheduled(p.get("zeta", 0.9), p.get("g", 85.0)),
        "the paper's law, Klančar's scheduled gains",
    ),
    "pole-placement": LawSpec(
        ("zeta", "omega_n", "v_min"),
        lambda p, dt: Gains.pole_placement(
            p.get("zeta", 0.6), p.get("omega_n", 2.0), p.get("v_min", 1e-3)
        ),
        "the paper's law, eq. (17) gains",
    ),
    "explicit": LawSpec(
        ("k1", "k2", "k3"),
        lambda p, dt: Gains.explicit(p.get("k1", 2.4), p.get("k2", 0.8), p.get("k3", 2.4)),
        "the paper's law with fixed gains",
    ),
    "kanayama": LawSpec(
        ("kx", "ky", "kth"), lambda p, dt: controllers.kanayama(**p), "Kanayama et al. (1990)"
    ),
    "ramsete": LawSpec(("b", "zeta"), lambda p, dt: controllers.ramsete(**p), "RAMSETE"),
    "matrix-gain": LawSpec(
        ("K",), lambda p, dt: controllers.matrix_gain(p["K"]), "feed-forward plus K·e", ("K",)
    ),
    "ltv": LawSpec(
        ("q_x", "q_y", "q_theta", "r_v", "r_w", "v_max", "v_step", "w_max", "w_nodes"),
        _ltv,
        "the LTV unicycle law (LQR gains scheduled on the reference speeds)",
    ),
}


def law_name(name: str) -> str:
    """``name`` in the table's spelling, or a ValueError listing the laws."""
    key = name.strip().replace("_", "-")
    if key not in LAWS:
        raise ValueError(f"law must be one of {', '.join(LAWS)}, got {name!r}")
    return key


def build_law(
    name: str, params: Mapping[str, Any] | None = None, dt: float = _core.DEFAULT_TS
) -> Gains | Law:
    """The law called ``name`` with ``params``, for a loop of period ``dt`` s.

    A ValueError names the law or the parameter and what is allowed.
    """
    key = law_name(name)
    spec = LAWS[key]
    params = dict(params or {})
    unknown = sorted(set(params) - set(spec.parameters))
    if unknown:
        takes = ", ".join(spec.parameters)
        raise ValueError(f"law {key!r} takes {takes}, not {', '.join(unknown)}")
    missing = [n for n in spec.required if n not in params]
    if missing:
        raise ValueError(f"law {key!r} needs {', '.join(missing)}")
    for n, v in params.items():
        if n != "K" and (isinstance(v, bool) or not isinstance(v, (int, float))):
            raise ValueError(f"{n} must be a number, got {v!r}")
    return spec.build(params, dt)
