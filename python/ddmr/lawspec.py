"""A tracking law from one command-line word: ``NAME[:key=value,...]``.

One flag (``--law``) carries any law with its parameters, so that each
command needs no per-law flags: ``scheduled:zeta=0.9,g=85``,
``pole-placement:zeta=0.6,omega_n=2``, ``explicit:k1=2.4,k2=0.8,k3=2.4``,
``kanayama:kx=10,ky=64,kth=16``, ``ramsete:b=2,zeta=0.7``,
``ltv:q_x=0.0625,q_y=0.125,q_theta=2,r_v=1,r_w=2,v_max=0.3``. Omitted
parameters take the defaults of :mod:`ddmr.controllers` and
:class:`ddmr.Gains`; the LTV law is discretised for the loop's own period.
"""

from __future__ import annotations

import math
from typing import Any

from ddmr.laws import LAWS, build_law, law_name

__all__ = ["LAWS", "parse_law"]


def parse_law(spec: str, dt: float) -> Any:
    """The law ``spec`` names (``NAME[:key=value,...]``), for a loop of period ``dt`` s.

    Raises ValueError naming the law or parameter and what is allowed.
    """
    name, _, rest = spec.partition(":")
    name = law_name(name)
    allowed = LAWS[name].parameters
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
    return build_law(name, params, dt)
