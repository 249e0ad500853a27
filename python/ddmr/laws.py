"""Tracking laws by name: the one table every text-to-law path goes through.

A robot file (``[controller] law = ...``) and the command line
(``--law NAME[:key=value,...]``, :mod:`ddmr.lawspec`) both build laws here.
:data:`LAWS` is derived from the core's description of its kinds
(:mod:`ddmr.kinds`): a law the core gains is available to both without a
line here. Names are the core's kinds spelled with hyphens
(``pole-placement``); underscores are accepted too. Omitted parameters take
the core's defaults; the LTV law is built from its LQR weights and
discretised for the loop's own period.

:data:`FAMILIES` (and :data:`GAIN_FORMS` for the paper's law) has one entry
per kind of law the core has: its standard instances for the parity matrix,
a random generator and the words for an instance.
``tests/core/test_registries.py`` asks the core for its kinds and fails on one
without an entry.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ddmr import _core, controllers, kinds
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


def _described(family: kinds.Family, kind: str, summary: str) -> LawSpec:
    """A kind's entry from the core's description: its parameters, which of
    them have no default, and ``Family.make`` to build it (a 2×3 matrix is
    read as :func:`ddmr.controllers.matrix_gain` reads it)."""
    ps = kinds.params(family, kind)
    make = Gains.make if family == "gains" else Law.make
    matrices = [p.name for p in ps if p.shape == "matrix"]

    def build(p: dict[str, Any], dt: float) -> Gains | Law:
        for name in matrices:
            if name in p:
                p[name] = controllers.matrix_rows(name, p[name])
        return make(kind, **p)

    required = tuple(p.name for p in ps if p.required)
    return LawSpec(tuple(p.name for p in ps), build, summary, required)


def _cli(kind: str) -> str:
    return kind.replace("_", "-")


#: The command line's default law leads every list of laws (its messages and
#: help); the other kinds follow in the core's order.
_DEFAULT_FIRST = ("scheduled", "pole_placement")

#: What each name is, in a few words for ``--help``; a kind without one is
#: named by its words in :data:`FAMILIES`.
_SUMMARIES = {
    "scheduled": "the paper's law, Klančar's scheduled gains",
    "pole_placement": "the paper's law, eq. (17) gains",
    "explicit": "the paper's law with fixed gains",
    "kanayama": "Kanayama et al. (1990)",
    "ramsete": "RAMSETE",
    "matrix_gain": "feed-forward plus K·e",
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
# ``tests/core/test_registries.py`` fails when one of them has no entry here. Each
# entry gives the parity matrix its standard instances, ``ddmr parity`` its
# random ones, and ``ddmr compare`` the words for an instance (from its own
# ``params``, so prose cannot drift).


@dataclass(frozen=True)
class Contender:
    """A law of ``ddmr compare``: its name, how it is built for a reference,
    the optional module it needs, and (where its parameters do not say how
    it was made) the words for it; otherwise the words are read from the
    law's own parameters (:func:`describe`)."""

    name: str
    build: Callable[[_core.Trajectory], Any]
    needs: str | None = None
    how: str | None = None
    #: False for a law that needs v_r != 0 at t = 0 to be built at all.
    from_rest: bool = True


@dataclass(frozen=True)
class Family:
    """How to get instances of one kind, and how to say what an instance is.

    ``standard`` names the instances of the parity matrix (empty: the kind
    is checked by random cases only); ``generator`` draws one from a NumPy
    generator (None: each parameter drawn by its described range,
    :func:`ddmr.kinds.draw`); ``title`` and ``symbols`` (parameter → symbol,
    unit) give :func:`describe` its words. (The tests' hypothesis strategies are
    derived from the core's description, in ``tests/``.) ``compare`` lists
    the kind's laws in ``ddmr compare``; None: one, the kind's defaults
    (``Law.make(kind)``) under its title, so that a new kind is compared
    without an entry of its own.
    """

    kind: str
    title: str
    standard: Callable[[], dict[str, Any]]
    generator: Callable[[np.random.Generator], Any] | None = None
    symbols: Mapping[str, tuple[str, str]] = field(default_factory=dict)
    compare: tuple[Contender, ...] | None = None

    def contenders(self) -> tuple[Contender, ...]:
        """The kind's laws in ``ddmr compare`` (see ``compare``)."""
        if self.compare is not None:
            return self.compare
        kind = self.kind
        return (Contender(self.title, lambda ref: Law.make(kind)),)

    def random(self, rng: np.random.Generator) -> Any:
        """A random instance: the entry's generator's, or drawn by the core's description."""
        if self.generator is not None:
            return self.generator(rng)
        family: kinds.Family = "gains" if self.kind in kinds.kinds("gains") else "law"
        return kinds.draw(family, self.kind, rng)


def _uniform(rng: np.random.Generator, lo: float, hi: float, n: int | None = None) -> Any:
    return rng.uniform(lo, hi) if n is None else [float(x) for x in rng.uniform(lo, hi, n)]


#: The matrix gain of the standard runs: every entry non-zero, so that each
#: product and both sums of a row of K·e show in the bits.
STANDARD_K = ((1.5, 0.3, -0.2), (0.1, 4.0, 2.5))

_Z = ("ζ", "")

#: The paper's gain forms, by ``Gains.kind``.
GAIN_FORMS: dict[str, Family] = {
    "explicit": Family(
        "explicit",
        "the paper's law with fixed gains",
        lambda: {"explicit": Gains.make("explicit")},
        lambda rng: Gains.explicit(*_uniform(rng, 0.01, 50.0, 3)),
        {"k1": ("k1", ""), "k2": ("k2", ""), "k3": ("k3", "")},
    ),
    "pole_placement": Family(
        "pole_placement",
        "the paper's law with eq. (17) gains",
        lambda: {"pole_placement": Gains.make("pole_placement")},
        lambda rng: Gains.pole_placement(
            float(rng.uniform(0.05, 1.0)),
            float(rng.uniform(0.1, 10.0)),
            float(rng.uniform(1e-6, 0.1)),
        ),
        {"zeta": _Z, "omega_n": ("ω_n", "")},
    ),
    "scheduled": Family(
        "scheduled",
        "the paper's law with Klančar's scheduled gains",
        lambda: {"scheduled": Gains.make("scheduled")},
        lambda rng: Gains.scheduled(float(rng.uniform(0.05, 1.0)), float(rng.uniform(0.1, 200.0))),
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
    return Law.make(
        "ltv", v_start=v0, v_step=dv, v_nodes=nv, w_start=w0, w_step=dw, w_nodes=nw, K=k
    )


def _placed(reference: _core.Trajectory) -> Law:
    _, _, _, v0, w0 = reference.sample(0.0)
    return controllers.placed(0.7, 2.0, v0, w0)


#: Every kind of ``ddmr.Law``, by ``Law.kind``; a ``Gains`` is the linear law.
FAMILIES: dict[str, Family] = {
    "linear": Family(
        "linear",
        "the paper's law",
        lambda: {k: v for f in GAIN_FORMS.values() for k, v in f.standard().items()},
        _random_gains,
        compare=(
            Contender("paper, eq. (17)", lambda ref: Gains.pole_placement(0.7, 2.0)),
            Contender("paper, scheduled", lambda ref: Gains.make("scheduled")),
        ),
    ),
    "kanayama": Family(
        "kanayama",
        "Kanayama et al.",
        lambda: {"kanayama": controllers.kanayama()},
        lambda rng: controllers.kanayama(*_uniform(rng, 0.1, 100.0, 3)),
        {"kx": ("Kx", ""), "ky": ("Ky", ""), "kth": ("Kθ", "")},
        compare=(Contender("Kanayama", lambda ref: controllers.kanayama()),),
    ),
    "ramsete": Family(
        "ramsete",
        "RAMSETE",
        lambda: {"ramsete": controllers.ramsete()},
        lambda rng: controllers.ramsete(
            float(rng.uniform(0.1, 50.0)), float(rng.uniform(0.05, 1.0))
        ),
        {"b": ("b", ""), "zeta": _Z},
    ),
    "matrix_gain": Family(
        "matrix_gain",
        "the paper's law with a fixed 2×3 K",
        lambda: {"matrix_gain": controllers.matrix_gain(STANDARD_K)},
        lambda rng: controllers.matrix_gain(rng.uniform(-10.0, 10.0, (2, 3))),
        # A cross-check of eq. (17), not a law anyone runs on a robot; left
        # out (with a warning) without python-control.
        compare=(
            Contender(
                "placed K",
                _placed,
                "control",
                "the paper's law with a 2×3 K from python-control's `place` at the "
                "reference's initial (v_r, ω_r)",
                from_rest=False,
            ),
        ),
    ),
    # Not in the parity matrix: random tables check the interpolation's
    # arithmetic; the table's design (the core's Riccati solution) has its
    # own parity test against ddmr.reference.lqr (tests/core/test_lqr.py).
    "ltv": Family(
        "ltv",
        "the LTV unicycle law",
        dict,
        _random_ltv,
        # The gains come from the core's own Riccati solver, so it always
        # runs; the grid covers Klančar's 0.33 m/s peak.
        compare=(
            Contender(
                "LTV (LQR)",
                lambda ref: controllers.ltv(v_max=0.4),
                None,
                "the LTV unicycle law (LQR gains scheduled on v_r, WPILib's Q and R)",
            ),
        ),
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


def _laws() -> dict[str, LawSpec]:
    gain_forms = sorted(
        kinds.kinds("gains"),
        key=lambda k: _DEFAULT_FIRST.index(k) if k in _DEFAULT_FIRST else len(_DEFAULT_FIRST),
    )
    out = {
        _cli(k): _described("gains", k, _SUMMARIES.get(k, GAIN_FORMS[k].title)) for k in gain_forms
    }
    for k in kinds.kinds("law"):
        if k == "linear":  # the paper's law is named by its gain forms
            continue
        if k == "ltv":  # from its LQR weights, for the loop's period
            out["ltv"] = LawSpec(
                ("q_x", "q_y", "q_theta", "r_v", "r_w", "v_max", "v_step", "w_max", "w_nodes"),
                _ltv,
                "the LTV unicycle law (LQR gains scheduled on the reference speeds)",
            )
        else:
            out[_cli(k)] = _described("law", k, _SUMMARIES.get(k, FAMILIES[k].title))
    return out


#: Every law by its name: each kind of the core (the paper's law by its gain
#: forms), with the parameters and defaults the core describes.
LAWS: dict[str, LawSpec] = _laws()
