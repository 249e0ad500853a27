"""Tracking laws by name: how a robot file or a command line names a law and its parameters.

One table for every place that builds a law from text, so that a law added
to ``ddmr.controllers`` is added here once and is then available to robot
files (``[controller] law = ...``) and to the commands that read them.
Names use hyphens (``pole-placement``); underscores are accepted too.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from ddmr import controllers
from ddmr._core import Gains

__all__ = ["LAWS", "LawSpec", "build_law"]


@dataclass(frozen=True)
class LawSpec:
    """A law's constructor and what it is."""

    build: Callable[..., Any]
    summary: str

    @property
    def parameters(self) -> dict[str, Any]:
        """Parameter name → default (``inspect.Parameter.empty`` when required)."""
        return {n: p.default for n, p in inspect.signature(self.build).parameters.items()}


def _pole_placement(zeta: float, omega_n: float, v_min: float = 1e-3) -> Gains:
    return Gains.pole_placement(zeta, omega_n, v_min)


def _scheduled(zeta: float = 0.9, g: float = 85.0) -> Gains:
    return Gains.scheduled(zeta, g)


def _explicit(k1: float, k2: float, k3: float) -> Gains:
    return Gains.explicit(k1, k2, k3)


#: Every law ``build_law`` knows, by its command-line name.
LAWS: dict[str, LawSpec] = {
    "scheduled": LawSpec(_scheduled, "the paper's law, Klančar's scheduled gains (zeta, g)"),
    "pole-placement": LawSpec(_pole_placement, "the paper's law, eq. (17) gains (zeta, omega_n)"),
    "explicit": LawSpec(_explicit, "the paper's law with fixed gains k1, k2, k3"),
    "kanayama": LawSpec(controllers.kanayama, "Kanayama et al. (1990): kx, ky, kth"),
    "ramsete": LawSpec(controllers.ramsete, "RAMSETE (WPILib's form): b, zeta"),
    "matrix-gain": LawSpec(controllers.matrix_gain, "feed-forward plus K·e, K a 2×3 matrix"),
}


def build_law(name: str, params: Mapping[str, Any] | None = None) -> Any:
    """The law called ``name`` with ``params``; a ValueError names what is wrong."""
    key = name.replace("_", "-")
    if key not in LAWS:
        raise ValueError(f"law must be one of {', '.join(LAWS)}, got {name!r}")
    spec = LAWS[key]
    params = dict(params or {})
    known = spec.parameters
    unknown = sorted(set(params) - set(known))
    if unknown:
        raise ValueError(
            f"law {key!r} takes {', '.join(known) or 'no parameters'}, not {', '.join(unknown)}"
        )
    missing = [n for n, d in known.items() if d is inspect.Parameter.empty and n not in params]
    if missing:
        raise ValueError(f"law {key!r} needs {', '.join(missing)}")
    for n, v in params.items():
        if n != "k" and (isinstance(v, bool) or not isinstance(v, (int, float))):
            raise ValueError(f"{n} must be a number, got {v!r}")
    return spec.build(**params)
