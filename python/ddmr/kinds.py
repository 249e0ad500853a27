"""Every kind of law, gain form and trajectory, as the core describes it.

The core states, for each kind, its parameters' names (the constructor's
arguments), shapes, allowed ranges and defaults (``ddmr_core::descriptor``);
the binding hands that over once as plain data (``_core.describe()``). This
module is its Python face, and the one table the package derives from: the
constructors of :mod:`ddmr.controllers` and :mod:`ddmr.trajectories`, the
command line's law names and parameters (:mod:`ddmr.laws`), the NumPy
reference's validation (:mod:`ddmr.reference.params`) and the tests'
strategies. A kind the core gains appears here without a line of Python.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

from ddmr import _core

__all__ = ["FAMILIES", "Param", "constructor", "draw", "kinds", "params"]

#: The three described families, by the name ``_core.describe()`` gives them.
Family = Literal["gains", "law", "trajectory"]
FAMILIES: tuple[Family, ...] = ("gains", "law", "trajectory")

#: Component names of a pair's and a triple's errors (``center.x``), as the core's.
COMPONENTS = {"pair": ("x", "y"), "triple": ("x", "y", "theta")}


@dataclass(frozen=True)
class Param:
    """One parameter of a kind, as the core describes it.

    ``shape`` is ``"scalar"``, ``"pair"``, ``"triple"``, ``"flag"``,
    ``"matrix"``, ``"gains"`` or ``"gain_table"``; ``allowed`` the range's
    name (``"finite"``, ``"positive"``, ``"fraction"``, ...) and ``words`` the
    range as a ``ParameterError``'s ``allowed`` says it; ``default`` is None
    when the kind has none (a pair or triple as a tuple).
    """

    name: str
    shape: str
    allowed: str
    words: str
    default: Any = None

    @property
    def required(self) -> bool:
        """Whether a caller must give it (it has no default)."""
        return self.default is None


_DESCRIPTION: dict[str, dict[str, tuple[Param, ...]]] = {
    family: {kind: tuple(Param(**p) for p in ps) for kind, ps in by_kind.items()}
    for family, by_kind in _core.describe().items()
}


def kinds(family: Family) -> tuple[str, ...]:
    """The family's kinds, in the core's order."""
    return tuple(_DESCRIPTION[family])


def params(family: Family, kind: str) -> tuple[Param, ...]:
    """The parameters of ``kind``, in the constructor's argument order."""
    return _DESCRIPTION[family][kind]


_MAKERS: dict[Family, Callable[..., Any]] = {
    "gains": _core.Gains.make,
    "law": _core.Law.make,
    "trajectory": _core.Trajectory.make,
}


def constructor(
    family: Family,
    kind: str,
    doc: str,
    prepare: Callable[[dict[str, Any]], None] | None = None,
    check: Callable[[Any], None] | None = None,
    order: tuple[str, ...] | None = None,
) -> Callable[..., Any]:
    """A function building ``kind`` from its parameters, positionally or by
    name, with the core's defaults: ``Law.make(kind, ...)`` with the
    signature the description gives (shown by ``help()`` and ``inspect``).

    ``prepare`` may rewrite the given arguments first (a convenience such as
    one number for a pair); ``check`` sees the value built (a warning about
    degrees). ``order`` keeps a published function's argument order where
    it differs from the core's (the names are the core's either way).
    Validation is the core's.
    """
    empty = inspect.Parameter.empty
    described = [p for p in params(family, kind) if p.shape != "gain_table"]
    if order is not None:
        assert sorted(order) == sorted(p.name for p in described), (kind, order)
        described.sort(key=lambda p: order.index(p.name))
    sig = inspect.Signature(
        [
            inspect.Parameter(
                p.name,
                inspect.Parameter.POSITIONAL_OR_KEYWORD,
                default=empty if p.default is None else p.default,
            )
            for p in described
        ]
    )
    make = _MAKERS[family]

    def build(*args: Any, **kwargs: Any) -> Any:
        try:
            bound = sig.bind(*args, **kwargs)
        except TypeError as e:
            raise TypeError(f"{kind}(): {e}") from None
        given = dict(bound.arguments)
        if prepare is not None:
            prepare(given)
        value = make(kind, **given)
        if check is not None:
            check(value)
        return value

    build.__name__ = build.__qualname__ = kind
    # Named by the module that binds it (``ddmr.trajectories.circle``), so
    # that it pickles by reference as a function written there would.
    caller = inspect.currentframe()
    if caller is not None and caller.f_back is not None:
        build.__module__ = caller.f_back.f_globals.get("__name__", __name__)
    build.__doc__ = doc
    build.__signature__ = sig  # type: ignore[attr-defined]
    return build


#: Where :func:`draw` takes each range's numbers from: sizes a robot meets.
_UNIFORM = {"finite": (-5.0, 5.0), "positive": (0.1, 10.0), "fraction": (0.05, 1.0)}


def draw(family: Family, kind: str, rng: Any) -> Any:
    """A random value of ``kind`` from a NumPy generator: each parameter
    drawn by its shape and range (a gain form as a random form), for a kind
    whose registry entry gives no generator of its own."""
    values: dict[str, Any] = {}
    for p in params(family, kind):
        if p.shape == "flag":
            values[p.name] = bool(rng.random() < 0.5)
        elif p.shape == "gains":
            forms = kinds("gains")
            values[p.name] = draw("gains", forms[int(rng.integers(len(forms)))], rng)
        elif p.shape == "gain_table":
            raise ValueError(f"{kind}: a gain table has no random draw; give the entry one")
        else:
            lo, hi = _UNIFORM[p.allowed]
            n = {"scalar": None, "pair": 2, "triple": 3, "matrix": (2, 3)}[p.shape]
            x = rng.uniform(lo, hi, n)
            values[p.name] = float(x) if n is None else x.tolist()
    return _MAKERS[family](kind, **values)
