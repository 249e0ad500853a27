"""Parameters of a run, read from the user's objects and rounded to one dtype.

The reference takes the same ``ddmr.Robot``, ``ddmr.Gains`` and
``ddmr.Trajectory`` objects as ``ddmr.simulate`` and reads only their stored
``f64`` parameters (``.kind``/``.params`` and the robot's getters): no core
arithmetic. For a float32 run the core casts each stored parameter with
``as f32`` (round to nearest even) and validates the result again; NumPy's
``np.float32(x)`` rounds the same way, field by field. Which range each
parameter must lie in is not repeated here: it is the core's description
of the kind (:mod:`ddmr.kinds`), checked in its order, which is the order
the core's constructors check in, and refused with the core's error fields. Derived values such as
Ω = 2π/period are computed later, in the dtype of the run, exactly where the
core computes them (inside ``Trajectory::sample``).

Any object with the same attributes works, so the reference also runs on
plain Python parameter records.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, SupportsFloat

import numpy as np

from ddmr import kinds
from ddmr._typing import FloatArray, Params, Values
from ddmr.errors import ParameterError

__all__ = [
    "BURGER",
    "GainParams",
    "LawParams",
    "RobotParams",
    "TrajectoryParams",
    "cast",
    "finite",
    "non_finite",
    "positive",
    "refuse",
    "stack_laws",
    "stack_robots",
]


def cast(value: float, t: type[np.floating[Any]]) -> np.floating[Any]:
    """A stored f64 rounded to the run's type ``t``, as Rust's ``as`` (nearest even).

    A value beyond f32's range becomes inf, as in Rust, and is then refused
    by validation rather than warned about.
    """
    with np.errstate(over="ignore"):
        rounded: np.floating[Any] = t(float(value))
    return rounded


def refuse(name: str, allowed: str, value: SupportsFloat) -> ParameterError:
    """The core's ``Error::invalid(name, allowed, value)``, as the binding raises it.

    The value is widened to a Python float, as the core widens it to f64, so
    that the fields of both sides' errors compare equal.
    """
    v = float(value)
    return ParameterError(f"{name} must be {allowed}, got {v!r}", name, allowed, v)


def non_finite(what: str, row: int | None = None) -> ParameterError:
    """The core's ``Error::NonFinite { what }`` as the binding raises it (for
    row ``row`` of a batch call, if given): no value is kept."""
    message = f"{what} is not finite (NaN or infinite)"
    if row is not None:
        message = f"row {row}: {message}"
    return ParameterError(message, what, "finite", None, row)


def positive(name: str, x: np.floating) -> np.floating:
    """The core's ``positive``: finite and > 0 in the run's dtype, or ParameterError."""
    if not (np.isfinite(x) and x > 0):
        raise refuse(name, "finite and > 0", x)
    return x


def finite(name: str, x: np.floating) -> np.floating:
    """The core's ``finite``: not NaN nor infinite in the run's dtype, or ParameterError."""
    if not np.isfinite(x):
        raise refuse(name, "finite", x)
    return x


def fraction(name: str, x: np.floating) -> np.floating:
    """The core's ``Allowed::Fraction``: in (0, 1] (a damping ratio ζ)."""
    if not (np.isfinite(x) and 0 < x <= 1):
        raise refuse(name, "in (0, 1]", x)
    return x


#: Each described range's check on one number in the run's dtype.
_RANGES: dict[str, Callable[[str, np.floating], np.floating]] = {
    "finite": finite,
    "positive": positive,
    "fraction": fraction,
}


def described(family: kinds.Family, kind: str, p: Params, dtype: type[np.floating[Any]]) -> Params:
    """The parameters ``p`` of ``kind`` (a ``.params`` dict) as the core's
    ``cast`` leaves them: each number rounded to ``dtype`` and checked against
    the range the core describes, in the described order (a pair's or
    triple's components as ``name.x``, ``name.y``, ``name.theta``); a gain
    form as its :class:`GainParams`, an LTV table as its grid and gains."""
    out: Params = {}
    for d in kinds.params(family, kind):
        if d.shape == "gain_table":
            out.update(_ltv_table(p, dtype))
            continue
        v = p[d.name]
        if d.shape == "gains":
            out[d.name] = GainParams.of(v, dtype)
        elif d.shape == "flag":
            out[d.name] = bool(v)
        else:
            check = _RANGES[d.allowed]
            if d.shape == "scalar":
                out[d.name] = check(d.name, cast(v, dtype))
            elif d.shape == "matrix":
                out[d.name] = tuple(tuple(check(d.name, cast(x, dtype)) for x in row) for row in v)
            else:  # a pair or a triple
                names = kinds.COMPONENTS[d.shape]
                out[d.name] = tuple(
                    check(f"{d.name}.{c}", cast(x, dtype)) for c, x in zip(names, v)
                )
    return out


@dataclass(frozen=True)
class RobotParams:
    """Wheel radius r, half-track b and the optional wheel-speed limit (rad/s)."""

    wheel_radius: Values
    half_track: Values
    max_wheel_speed: Values | None

    @classmethod
    def of(cls, robot: Any, dtype: type[np.floating[Any]]) -> RobotParams:
        """Reads a ``ddmr.Robot`` (or look-alike), cast and validated as ``Robot::cast``."""
        w = robot.max_wheel_speed
        return cls(
            positive("wheel_radius", cast(robot.wheel_radius, dtype)),
            positive("half_track", cast(robot.half_track, dtype)),
            None if w is None else positive("max_wheel_speed", cast(w, dtype)),
        )


@dataclass(frozen=True)
class _Burger:
    """``Robot::turtlebot3_burger``'s stored f64 values, computed here in Python.

    0.22/0.033 is one IEEE division, the same in Python as in Rust.
    """

    wheel_radius: float = 0.033
    half_track: float = 0.080
    max_wheel_speed: float | None = 0.22 / 0.033


#: The default robot of ``ddmr.simulate``, without asking the core.
BURGER = _Burger()


@dataclass(frozen=True)
class GainParams:
    """A gain form (``'explicit'``, ``'pole_placement'``, ``'scheduled'``) and its values."""

    kind: str
    values: Params

    @classmethod
    def of(cls, gains: Any, dtype: type[np.floating[Any]]) -> GainParams:
        """Reads a ``ddmr.Gains``, cast and validated as ``Gains::cast``."""
        return cls(gains.kind, described("gains", gains.kind, gains.params, dtype))


@dataclass(frozen=True)
class LawParams:
    """A tracking law (``'linear'``, ``'kanayama'``, ``'ramsete'``, ``'matrix_gain'``, ``'ltv'``).

    ``gains`` holds the linear law's gain form; ``values`` the other laws'
    parameters (``K`` as ((K00, K01, K02), (K10, K11, K12))).
    """

    kind: str
    values: Params
    gains: GainParams | None = None

    @classmethod
    def of(cls, law: Any, dtype: type[np.floating[Any]]) -> LawParams:
        """Reads a ``ddmr.Gains`` (the linear law) or a ``ddmr.Law``, as ``Law::cast``."""
        if law.kind in kinds.kinds("gains"):  # a Gains object: the paper's law
            return cls("linear", {}, GainParams.of(law, dtype))
        v = described("law", law.kind, law.params, dtype)
        if law.kind == "linear":
            return cls("linear", {}, v["gains"])
        return cls(law.kind, v)


def _ltv_table(p: Params, dtype: type[np.floating[Any]]) -> Params:
    """``GainTable::cast``: each stored value rounded and validated again."""

    def axis(prefix: str) -> tuple[np.floating[Any], np.floating[Any], int]:
        start = finite(f"{prefix}_start", cast(p[f"{prefix}_start"], dtype))
        step = cast(p[f"{prefix}_step"], dtype)
        n = int(p[f"{prefix}_nodes"])
        if n > 1:
            positive(f"{prefix}_step", step)
        return (start, step, n)

    k: FloatArray = np.array(
        [[[cast(x, dtype) for x in row] for row in m] for m in p["K"]], dtype=dtype
    )
    if not np.all(np.isfinite(k)):
        raise refuse("K", "finite", k[~np.isfinite(k)][0])
    return {"v": axis("v"), "w": axis("w"), "K": k.reshape(-1, 2, 3)}


def stack_laws(laws: list[LawParams]) -> LawParams:
    """Laws of one kind and dtype as one record of ``(B,)`` arrays, for a batch.

    The linear and LTV laws' gains are not stacked: a run samples them over
    its time grid (see :mod:`ddmr.reference.sim`).
    """
    kind = laws[0].kind
    if any(law.kind != kind for law in laws):
        raise ValueError("a batch steps laws of one kind")
    if kind in ("linear", "ltv"):
        return LawParams(kind, {})
    if kind == "matrix_gain":
        k = tuple(
            tuple(np.array([law.values["K"][i][j] for law in laws]) for j in range(3))
            for i in range(2)
        )
        return LawParams(kind, {"K": k})
    keys = laws[0].values
    return LawParams(kind, {key: np.array([law.values[key] for law in laws]) for key in keys})


@dataclass(frozen=True)
class TrajectoryParams:
    """A trajectory kind and its stored values, in the order ``Trajectory`` holds them."""

    kind: str
    values: Params

    @classmethod
    def of(cls, traj: Any, dtype: type[np.floating[Any]]) -> TrajectoryParams:
        """Reads a ``ddmr.Trajectory``, cast and validated as ``Trajectory::cast``.

        The values are the described parameters (``center`` a pair, ...),
        as :mod:`ddmr.reference.trajectory` reads them; a sampled path's
        are its columns.
        """
        if traj.kind == "sampled":
            return cls("sampled", _sampled_columns(traj.params, dtype))
        return cls(traj.kind, described("trajectory", traj.kind, traj.params, dtype))

    @property
    def dtype(self) -> np.dtype[Any]:
        """The run's dtype, which every number of the values has."""
        return np.result_type(*floats(self.values))


def floats(values: Params) -> list[Any]:
    """The numbers among ``values`` (a pair's or triple's components; not
    the flags), to check or read their dtype."""
    out: list[Any] = []
    for v in values.values():
        if isinstance(v, tuple):
            out.extend(v)
        elif not isinstance(v, bool):
            out.append(v)
    return out


def _sampled_columns(p: Params, dtype: type[np.floating[Any]]) -> dict[str, FloatArray]:
    """``Sampled::new`` on the stored columns rounded to ``dtype``: at least 2
    samples, every value finite, t strictly increasing."""
    with np.errstate(over="ignore"):
        cols: dict[str, FloatArray] = {
            k: np.asarray(p[k], dtype=np.float64).astype(dtype) for k in SAMPLED_COLUMNS
        }
    t = cols["t"]
    if len(t) < 2:
        raise refuse("t", "at least 2 samples", len(t))
    for k in SAMPLED_COLUMNS:
        bad = ~np.isfinite(cols[k])
        if bad.any():
            raise refuse(k, "finite at every sample", cols[k][bad][0])
        if k == "t":
            up = ~(t[1:] > t[:-1])
            if up.any():
                raise refuse("t", "strictly increasing (no repeated times)", t[1:][up][0])
    return cols


#: The columns of a sampled path, in the core's order.
SAMPLED_COLUMNS = ("t", "x", "y", "theta", "v", "w")


def stack_robots(robots: list[RobotParams]) -> RobotParams:
    """Robots of one dtype as one record of ``(B,)`` arrays, for a batch of runs.

    An unlimited robot's limit becomes +inf: ``m > inf`` is false for every
    m, so :func:`~ddmr.reference.saturation.saturate` then never scales, as
    the core's ``None`` branch.
    """
    t = robots[0].wheel_radius.dtype
    inf = t.type(np.inf)
    limits = [inf if r.max_wheel_speed is None else r.max_wheel_speed for r in robots]
    return RobotParams(
        np.array([r.wheel_radius for r in robots], dtype=t),
        np.array([r.half_track for r in robots], dtype=t),
        None if all(r.max_wheel_speed is None for r in robots) else np.array(limits, dtype=t),
    )
