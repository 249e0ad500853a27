"""Tracking laws by name: the one table every text-to-law path goes through.

A robot file (``[controller] law = ...``) and the command line
(``--law NAME[:key=value,...]``, :mod:`ddmr.lawspec`) both build laws here,
so a law added to :mod:`ddmr.controllers` is added once, in :data:`LAWS`,
and is then available to both. Names are spelled with hyphens
(``pole-placement``); underscores are accepted too. Omitted parameters take
the defaults of :mod:`ddmr.controllers` and :class:`ddmr.Gains`; the LTV law
is discretised for the loop's own period.

Below the name table, :data:`FAMILIES` (and :data:`GAIN_FORMS` for the
paper's law) has one entry per kind of law the core has: its standard
instances for the parity matrix, a random generator, a hypothesis strategy
and the words for an instance. ``tests/test_registries.py`` asks the core
for its kinds and fails on one without an entry.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ddmr import _core, controllers
from ddmr._core import Gains, Law
from ddmr._prose import phrase

__all__ = [
    "FAMILIES",
    "GAIN_FORMS",
    "LAWS",
    "STANDARD_K",
    "Family",
    "LawSpec",
    "build_law",
    "describe",
    "kind_of",
    "law_name",
]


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


# --- one entry per kind of the core: instances for parity, tests and prose --------------
#
# The core lists its kinds (``_core.law_kinds()``, ``_core.gain_kinds()``);
# ``tests/test_registries.py`` fails when one of them has no entry here. Each
# entry gives the parity matrix its standard instances, ``ddmr parity`` its
# random ones, the tests a hypothesis strategy, and ``ddmr compare`` the
# words for an instance (from its own ``params``, so prose cannot drift).


@dataclass(frozen=True)
class Family:
    """How to get instances of one kind, and how to say what an instance is.

    ``standard`` names the instances of the parity matrix (empty: the kind
    is checked by random cases only); ``random`` draws one from a NumPy
    generator; ``strategy`` builds a hypothesis strategy (hypothesis, a test
    dependency, is imported only when it is called); ``title`` and
    ``symbols`` (parameter → symbol, unit) give :func:`describe` its words.
    """

    kind: str
    title: str
    standard: Callable[[], dict[str, Any]]
    random: Callable[[np.random.Generator], Any]
    strategy: Callable[[], Any]
    symbols: Mapping[str, tuple[str, str]] = field(default_factory=dict)


def _uniform(rng: np.random.Generator, lo: float, hi: float, n: int | None = None) -> Any:
    return rng.uniform(lo, hi) if n is None else [float(x) for x in rng.uniform(lo, hi, n)]


def _st() -> Any:
    from hypothesis import strategies as st  # a test dependency (ddmr[dev])

    return st


def _positive() -> Any:
    # Ordinary gains, and huge or tiny ones that may fail validation in f32.
    st = _st()
    return st.floats(1e-3, 1e3) | st.floats(min_value=1e-300, max_value=1e300)


def _damping() -> Any:
    return _st().floats(1e-3, 1.0)


#: The matrix gain of the standard runs: every entry non-zero, so that each
#: product and both sums of a row of K·e show in the bits.
STANDARD_K = ((1.5, 0.3, -0.2), (0.1, 4.0, 2.5))

_Z = ("ζ", "")

#: The paper's gain forms, by ``Gains.kind``.
GAIN_FORMS: dict[str, Family] = {
    "explicit": Family(
        "explicit",
        "the paper's law with fixed gains",
        lambda: {"explicit": Gains.explicit(2.4, 0.8, 2.4)},
        lambda rng: Gains.explicit(*_uniform(rng, 0.01, 50.0, 3)),
        lambda: _st().builds(Gains.explicit, *[_st().floats(1e-3, 1e3)] * 3),
        {"k1": ("k1", ""), "k2": ("k2", ""), "k3": ("k3", "")},
    ),
    "pole_placement": Family(
        "pole_placement",
        "the paper's law with eq. (17) gains",
        lambda: {"pole_placement": Gains.pole_placement(0.6, 2.0)},
        lambda rng: Gains.pole_placement(
            float(rng.uniform(0.05, 1.0)),
            float(rng.uniform(0.1, 10.0)),
            float(rng.uniform(1e-6, 0.1)),
        ),
        lambda: _st().builds(
            Gains.pole_placement, _damping(), _st().floats(1e-3, 1e3), _st().floats(1e-9, 1.0)
        ),
        {"zeta": _Z, "omega_n": ("ω_n", "")},
    ),
    "scheduled": Family(
        "scheduled",
        "the paper's law with Klančar's scheduled gains",
        lambda: {"scheduled": Gains.scheduled(0.9, 85.0)},
        lambda rng: Gains.scheduled(float(rng.uniform(0.05, 1.0)), float(rng.uniform(0.1, 200.0))),
        lambda: _st().builds(Gains.scheduled, _damping(), _positive()),
        {"zeta": _Z, "g": ("g", "")},
    ),
}


def _random_gains(rng: np.random.Generator) -> Any:
    form = list(GAIN_FORMS.values())[int(rng.integers(len(GAIN_FORMS)))]
    return form.random(rng)


def _random_ltv(rng: np.random.Generator) -> Any:
    """An LTV law over a random grid with random finite gains.

    Parity checks the interpolation's arithmetic, which does not care
    whether K solves a Riccati equation: random gains reach wider values
    than any design would.
    """
    nv = int(rng.integers(1, 17))
    nw = int(rng.integers(1, 64 // nv + 1))
    k = rng.uniform(-20.0, 20.0, (nv * nw, 2, 3)).tolist()
    v0, w0 = float(rng.uniform(-1.0, 0.0)), float(rng.uniform(-2.0, 0.0))
    dv, dw = float(rng.uniform(0.005, 0.2)), float(rng.uniform(0.05, 1.0))
    return _core.law_ltv(v0, dv, nv, w0, dw, nw, k)


def _ltv_strategy() -> Any:
    from hypothesis import strategies as st  # typed here: st.composite decorates

    @st.composite
    def table(draw: Any) -> Any:
        nv = draw(st.integers(1, 16))
        nw = draw(st.integers(1, 64 // nv))
        entry = st.floats(-1e3, 1e3)
        k = draw(st.lists(entry, min_size=6 * nv * nw, max_size=6 * nv * nw))
        mats = [[k[6 * i : 6 * i + 3], k[6 * i + 3 : 6 * i + 6]] for i in range(nv * nw)]
        v0, w0 = draw(st.floats(-2, 0)), draw(st.floats(-4, 0))
        dv, dw = draw(st.floats(1e-3, 1.0)), draw(st.floats(1e-2, 2.0))
        return _core.law_ltv(v0, dv, nv, w0, dw, nw, mats)

    return table()


def _matrices() -> Any:
    st = _st()
    return st.lists(st.floats(-1e3, 1e3), min_size=6, max_size=6).map(lambda k: [k[:3], k[3:]])


#: Every kind of ``ddmr.Law``, by ``Law.kind``; a ``Gains`` is the linear law.
FAMILIES: dict[str, Family] = {
    "linear": Family(
        "linear",
        "the paper's law",
        lambda: {k: v for f in GAIN_FORMS.values() for k, v in f.standard().items()},
        _random_gains,
        lambda: _st().one_of(*(f.strategy() for f in GAIN_FORMS.values())),
    ),
    "kanayama": Family(
        "kanayama",
        "Kanayama et al.",
        lambda: {"kanayama": controllers.kanayama(10.0, 64.0, 16.0)},
        lambda rng: controllers.kanayama(*_uniform(rng, 0.1, 100.0, 3)),
        lambda: _st().builds(
            controllers.kanayama, _st().floats(1e-3, 1e3), _st().floats(1e-3, 1e3), _positive()
        ),
        {"kx": ("Kx", ""), "ky": ("Ky", ""), "kth": ("Kθ", "")},
    ),
    "ramsete": Family(
        "ramsete",
        "RAMSETE",
        lambda: {"ramsete": controllers.ramsete(2.0, 0.7)},
        lambda rng: controllers.ramsete(
            float(rng.uniform(0.1, 50.0)), float(rng.uniform(0.05, 1.0))
        ),
        lambda: _st().builds(controllers.ramsete, _positive(), _damping()),
        {"b": ("b", ""), "zeta": _Z},
    ),
    "matrix_gain": Family(
        "matrix_gain",
        "the paper's law with a fixed 2×3 K",
        lambda: {"matrix_gain": controllers.matrix_gain(STANDARD_K)},
        lambda rng: controllers.matrix_gain(rng.uniform(-10.0, 10.0, (2, 3))),
        lambda: _st().builds(controllers.matrix_gain, _matrices()),
    ),
    # Not in the parity matrix: random tables check the interpolation's
    # arithmetic; the table's design (the core's Riccati solution) has its
    # own parity test against ddmr.reference.lqr (tests/test_lqr.py).
    "ltv": Family(
        "ltv",
        "the LTV unicycle law",
        dict,
        _random_ltv,
        _ltv_strategy,
    ),
}


def kind_of(law: Any) -> str:
    """The core's kind of ``law``: a ``Gains`` is the paper's (linear) law."""
    return "linear" if isinstance(law, Gains) else str(law.kind)


def describe(law: Any) -> str:
    """What ``law`` is, in words, from its own parameters (``Gains`` by its form)."""
    if isinstance(law, Gains):
        family = GAIN_FORMS[law.kind]
    elif law.kind == "linear":
        return describe(law.params["gains"])
    else:
        family = FAMILIES[law.kind]
    return phrase(family.title, family.symbols, law.params)
