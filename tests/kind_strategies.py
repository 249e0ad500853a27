"""Hypothesis strategies for every kind of gain form, law and trajectory,
derived from the core's description (:mod:`ddmr.kinds`).

A kind the core gains is drawn here without a line of test code: each
parameter is drawn by its shape and allowed range, then the kind is built
by ``Family.make``. Test code, not shipped in the wheel.
"""

from __future__ import annotations

from typing import Any

from hypothesis import strategies as st

from ddmr import _core, kinds

__all__ = ["GAIN_FORMS", "LAWS", "TRAJECTORIES", "strategy"]

#: Numbers by allowed range. Laws and gain forms also draw huge and tiny
#: positive values, which may fail validation once rounded to float32 (both
#: implementations must refuse them alike); trajectories keep to sizes whose
#: float32 rounding still describes a path.
_NUMBERS: dict[str, dict[str, Any]] = {
    "trajectory": {
        "finite": st.floats(-100, 100),
        "positive": st.floats(1e-2, 1e3),
    },
    "law": {
        "finite": st.floats(-1e3, 1e3),
        "positive": st.floats(1e-3, 1e3) | st.floats(min_value=1e-300, max_value=1e300),
        "fraction": st.floats(1e-3, 1.0),
    },
}
_NUMBERS["gains"] = _NUMBERS["law"]


def _table() -> Any:
    """An LTV gain table's keys: a random grid (at most 64 nodes) of random
    finite gains (parity checks the interpolation, not a Riccati solution)."""

    @st.composite
    def table(draw: Any) -> dict[str, Any]:
        nv = draw(st.integers(1, 16))
        nw = draw(st.integers(1, 64 // nv))
        entry = st.floats(-1e3, 1e3)
        k = draw(st.lists(entry, min_size=6 * nv * nw, max_size=6 * nv * nw))
        mats = [[k[6 * i : 6 * i + 3], k[6 * i + 3 : 6 * i + 6]] for i in range(nv * nw)]
        return {
            "v_start": draw(st.floats(-2, 0)),
            "v_step": draw(st.floats(1e-3, 1.0)),
            "v_nodes": nv,
            "w_start": draw(st.floats(-4, 0)),
            "w_step": draw(st.floats(1e-2, 2.0)),
            "w_nodes": nw,
            "K": mats,
        }

    return table()


def _param(family: kinds.Family, p: kinds.Param) -> Any:
    if p.shape == "flag":
        return st.booleans()
    if p.shape == "gains":
        return st.one_of(*GAIN_FORMS.values())
    number = _NUMBERS[family][p.allowed]
    if p.shape == "scalar":
        return number
    if p.shape == "pair":
        return st.tuples(number, number)
    if p.shape == "triple":
        return st.tuples(number, number, number)
    if p.shape == "matrix":
        return st.tuples(st.tuples(number, number, number), st.tuples(number, number, number))
    raise AssertionError(f"no strategy for a {p.shape} parameter ({p.name})")


_MAKE = {"gains": _core.Gains.make, "law": _core.Law.make, "trajectory": _core.Trajectory.make}


def strategy(family: kinds.Family, kind: str) -> Any:
    """Values of ``kind``, each parameter drawn by its shape and range."""
    ps = kinds.params(family, kind)
    table = [p for p in ps if p.shape == "gain_table"]
    draws = st.fixed_dictionaries({p.name: _param(family, p) for p in ps if not table})
    if table:
        draws = _table()
    return draws.map(lambda p: _MAKE[family](kind, **p))


def _line() -> Any:
    """A line (a constant arc with ω = 0 exactly, by its own constructor)."""
    return st.builds(
        _core.Trajectory.line,
        st.floats(-5, 5),
        st.floats(-10, 10),
        st.tuples(*[st.floats(-100, 100)] * 2),
    )


def _sampled() -> Any:
    """A path from samples (not a described kind: its columns are data)."""
    import numpy as np

    @st.composite
    def path(draw: Any) -> Any:
        m = draw(st.integers(2, 40))
        dt = draw(st.lists(st.floats(1e-3, 1.0), min_size=m, max_size=m))

        def col(lo: float, hi: float) -> Any:
            return np.array(draw(st.lists(st.floats(lo, hi), min_size=m, max_size=m)))

        t = np.cumsum(dt) + draw(st.floats(-10, 10))
        return _core.sampled_path(
            t, col(-10, 10), col(-10, 10), col(-20, 20), col(-1, 1), col(-2, 2)
        )

    return path()


#: Every gain form, by kind.
GAIN_FORMS: dict[str, Any] = {k: strategy("gains", k) for k in kinds.kinds("gains")}
#: Every kind of law, by kind; the linear law as a Law of any gain form, or the Gains itself.
LAWS: dict[str, Any] = {k: strategy("law", k) for k in kinds.kinds("law")}
LAWS["linear"] = LAWS["linear"] | st.one_of(*GAIN_FORMS.values())
#: Every kind of trajectory, by kind (the constant arc with lines among it).
TRAJECTORIES: dict[str, Any] = {k: strategy("trajectory", k) for k in kinds.kinds("trajectory")}
TRAJECTORIES["constant"] = TRAJECTORIES["constant"] | _line()
TRAJECTORIES["sampled"] = _sampled()
