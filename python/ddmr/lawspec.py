"""A tracking law from one command-line word: ``NAME[:key=value,...]``.

One flag (``--law``) carries any law with its parameters, so that each
command needs no per-law flags: ``scheduled:zeta=0.9,g=85``,
``pole_placement:zeta=0.6,omega_n=2``, ``explicit:k1=2.4,k2=0.8,k3=2.4``,
``kanayama:kx=10,ky=64,kth=16``, ``ramsete:b=2,zeta=0.7``,
``ltv:q_x=0.0625,q_y=0.125,q_theta=2,r_v=1,r_w=2,v_max=0.3``. Omitted
parameters take the defaults of :mod:`ddmr.controllers` and
:class:`ddmr.Gains`; the LTV law is discretised for the loop's own period.
"""

from __future__ import annotations

import math
from typing import Any, Callable

from ddmr import controllers
from ddmr._core import Gains, Law

__all__ = ["LAWS", "parse_law"]


def _ltv(p: dict[str, float], dt: float) -> Law:
    q = (p.pop("q_x", 0.0625), p.pop("q_y", 0.125), p.pop("q_theta", 2.0))
    r = (p.pop("r_v", 1.0), p.pop("r_w", 2.0))
    return controllers.ltv(q, r, dt=dt, **p)


#: name → (parameters it takes, how to build it from them and the loop period).
LAWS: dict[str, tuple[tuple[str, ...], Callable[[dict[str, float], float], Any]]] = {
    "scheduled": (
        ("zeta", "g"),
        lambda p, dt: Gains.scheduled(p.get("zeta", 0.9), p.get("g", 85.0)),
    ),
    "pole_placement": (
        ("zeta", "omega_n", "v_min"),
        lambda p, dt: Gains.pole_placement(
            p.get("zeta", 0.6), p.get("omega_n", 2.0), p.get("v_min", 1e-3)
        ),
    ),
    "explicit": (
        ("k1", "k2", "k3"),
        lambda p, dt: Gains.explicit(p.get("k1", 2.4), p.get("k2", 0.8), p.get("k3", 2.4)),
    ),
    "kanayama": (("kx", "ky", "kth"), lambda p, dt: controllers.kanayama(**p)),
    "ramsete": (("b", "zeta"), lambda p, dt: controllers.ramsete(**p)),
    "ltv": (("q_x", "q_y", "q_theta", "r_v", "r_w", "v_max", "v_step", "w_max", "w_nodes"), _ltv),
}


def parse_law(spec: str, dt: float) -> Any:
    """The law ``spec`` names (``NAME[:key=value,...]``), for a loop of period ``dt`` s.

    Raises ValueError naming the law or parameter and what is allowed.
    """
    name, _, rest = spec.partition(":")
    name = name.strip().replace("-", "_")
    if name not in LAWS:
        raise ValueError(f"law must be one of {', '.join(LAWS)}, got {spec!r}")
    allowed, build = LAWS[name]
    params: dict[str, float] = {}
    for item in filter(None, (s.strip() for s in rest.split(","))):
        key, eq, value = item.partition("=")
        key = key.strip()
        if not eq or key not in allowed:
            raise ValueError(f"{name} takes {', '.join(allowed)} (as key=value), got {item!r}")
        try:
            x = float(value)
        except ValueError:
            raise ValueError(f"{name}: {key} must be a number, got {value.strip()!r}") from None
        if not math.isfinite(x):
            raise ValueError(f"{name}: {key} must be finite, got {value.strip()!r}")
        params[key] = int(x) if key == "w_nodes" and x.is_integer() else x
    return build(params, dt)
