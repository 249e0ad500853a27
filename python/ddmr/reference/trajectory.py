"""Reference trajectories, mirroring ``Trajectory::sample`` arm by arm.

Every trajectory is analytic in t, so a whole run's reference can be sampled
at once on an array of times. Parameters are the stored ones
(:class:`~ddmr.reference.params.TrajectoryParams`); derived values such as
Ω = 2π/period are computed here, in the run's dtype, as the core does.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np

from ddmr._typing import FloatArray, Params
from ddmr.reference import math, sampled
from ddmr.reference.params import TrajectoryParams, floats
from ddmr.reference.vectors import Pose, RefPoint

__all__ = [
    "circle",
    "constant",
    "cycle",
    "figure_eight",
    "from_derivatives",
    "lemniscate",
    "sample",
    "sample_clock",
    "sinc",
    "twin",
]

_F = TypeVar("_F", bound=Callable[..., Any])


#: The kinds whose twin takes the described parameters by name,
#: ``f(**params, t=t)``, named as their kind (looked up at call time, so a
#: test may replace one), with each one's ``Trajectory::cycle`` on the
#: float64 parameters (None: it never repeats).
_BY_KIND: dict[str, Callable[[Params], Any]] = {}


def twin(cycle: Callable[[Params], Any]) -> Callable[[_F], _F]:
    """Marks a function as the twin of the kind it is named after, whose
    ``Trajectory::cycle`` is ``cycle`` of its float64 parameters."""

    def mark(f: _F) -> _F:
        _BY_KIND[f.__name__] = cycle
        return f

    return mark


def sinc(a: FloatArray) -> FloatArray:
    """sin(a)/a with sinc(0) = 1: the chord factor of an arc (``math::sinc``)."""
    return math.sinc(a)


def from_derivatives(
    x: FloatArray, y: FloatArray, dx: FloatArray, dy: FloatArray, ddx: FloatArray, ddy: FloatArray
) -> RefPoint:
    """Heading and speeds of a planar curve: θ = atan2(ẏ, ẋ), v = sqrt(ẋ·ẋ + ẏ·ẏ),
    ω = (ẋ·ÿ − ẏ·ẍ)/(ẋ·ẋ + ẏ·ẏ)."""
    v2 = dx * dx + dy * dy
    return RefPoint(Pose(x, y, math.atan2(dy, dx)), math.sqrt(v2), (dx * ddy - dy * ddx) / v2)


def _full(value: np.floating, t: FloatArray) -> FloatArray:
    return np.full(np.shape(t), value, dtype=np.result_type(value))


def constant(
    x0: np.floating,
    y0: np.floating,
    theta0: np.floating,
    v: np.floating,
    w: np.floating,
    t: FloatArray,
) -> RefPoint:
    """Constant (v_r, ω_r) from (x0, y0, θ0): the exact arc.

    The chord v·t·sinc(ωt/2) along the mean heading θ0 + ωt/2, well
    conditioned as ω → 0 (unlike (v/ω)·sin): half = (ω·t)·½,
    dist = (v·t)·sinc(half), mid = θ0 + half.
    """
    c = math.consts(t)
    half = w * t * c.HALF
    dist = v * t * sinc(half)
    mid = theta0 + half
    pose = Pose(x0 + dist * math.cos(mid), y0 + dist * math.sin(mid), theta0 + w * t)
    return RefPoint(pose, _full(v, t), _full(w, t))


def circle(
    cx: np.floating,
    cy: np.floating,
    radius: np.floating,
    speed: np.floating,
    phase: np.floating,
    dir: np.floating,
    t: FloatArray,
) -> RefPoint:
    """A circle at constant speed: rate = (dir·speed)/radius, φ = phase + rate·t,
    pose (cx + radius·cos φ, cy + radius·sin φ, φ + dir·(π·½))."""
    c = math.consts(t)
    rate = dir * speed / radius
    phi = phase + rate * t
    pose = Pose(
        cx + radius * math.cos(phi), cy + radius * math.sin(phi), phi + dir * (c.PI * c.HALF)
    )
    return RefPoint(pose, _full(speed, t), _full(rate, t))


def figure_eight(
    cx: np.floating,
    cy: np.floating,
    ax: np.floating,
    ay: np.floating,
    period: np.floating,
    t: FloatArray,
) -> RefPoint:
    """Klančar's figure-eight, x = cx + ax·sin(Ωt), y = cy + ay·sin(2Ωt), Ω = 2π/period.

    Derivatives with the core's grouping: ẋ = (ax·Ω)·cos, ẏ = (ay·2Ω)·cos 2Ωt,
    ẍ = −(((ax·Ω)·Ω)·sin), ÿ = −(((ay·2Ω)·2Ω)·sin 2Ωt); 2Ωt is (Ω·t)·2.
    """
    c = math.consts(t)
    omega = c.TAU / period
    ph = omega * t
    ph2 = ph * c.TWO
    w2 = omega * c.TWO
    s1, c1 = math.sin(ph), math.cos(ph)
    s2, c2 = math.sin(ph2), math.cos(ph2)
    return from_derivatives(
        cx + ax * s1,
        cy + ay * s2,
        ax * omega * c1,
        ay * w2 * c2,
        -(ax * omega * omega * s1),
        -(ay * w2 * w2 * s2),
    )


def lemniscate(
    cx: np.floating, cy: np.floating, a: np.floating, period: np.floating, t: FloatArray
) -> RefPoint:
    """Lemniscate of Gerono, x = cx + a·cos(Ωt), y = cy + a·sin(Ωt)·cos(Ωt).

    With aw = a·Ω and aww = aw·Ω: ẋ = −(aw·s), ẏ = aw·(c·c − s·s),
    ẍ = −(aww·c), ÿ = −((aww·4)·(s·c)); y uses (a·s)·c.
    """
    k = math.consts(t)
    omega = k.TAU / period
    ph = omega * t
    s, c = math.sin(ph), math.cos(ph)
    aw = a * omega
    aww = aw * omega
    return from_derivatives(
        cx + a * c,
        cy + a * s * c,
        -(aw * s),
        aw * (c * c - s * s),
        -(aww * c),
        -(aww * k.FOUR * (s * c)),
    )


def sample(traj: TrajectoryParams, t: FloatArray) -> RefPoint:
    """The reference of ``traj`` at times ``t`` (any shape), by the arm of its kind.

    Each arm takes the described parameters apart into the fields the core's
    variant stores (``center`` into cx, cy; ``clockwise`` into dir = ∓1).
    """
    t = np.asarray(t)
    if traj.kind == "sampled":
        if any(np.result_type(v) != t.dtype for v in traj.values.values()):
            raise TypeError("trajectory parameters and t must share one dtype")
        return sampled.sample(traj.values, t)
    if any(np.result_type(v) != t.dtype for v in floats(traj.values)):
        raise TypeError("trajectory parameters and t must share one dtype")
    p = traj.values
    if traj.kind == "constant":
        (x0, y0, theta0) = p["start"]
        return constant(x0, y0, theta0, p["v"], p["w"], t=t)
    if traj.kind == "circle":
        one = t.dtype.type(1.0)
        (cx, cy), direction = p["center"], -one if p["clockwise"] else one
        return circle(cx, cy, p["radius"], p["speed"], p["phase"], direction, t=t)
    if traj.kind == "figure_eight":
        (cx, cy), (ax, ay) = p["center"], p["amplitude"]
        return figure_eight(cx, cy, ax, ay, p["period"], t=t)
    if traj.kind == "lemniscate":
        (cx, cy) = p["center"]
        return lemniscate(cx, cy, p["a"], p["period"], t=t)
    if traj.kind in _BY_KIND:
        f: Callable[..., RefPoint] = globals()[traj.kind]
        return f(**p, t=t)
    raise ValueError(f"unknown trajectory kind {traj.kind!r}")


def cycle(traj: TrajectoryParams) -> np.float64 | None:
    """``Trajectory::cycle``: the time after which the reference repeats, in
    float64 from the stored parameters (widened exactly): 2π/|ω| for an arc,
    (2π·radius)/|speed| for a circle, the period otherwise; None for a line
    and for a sampled path (``Reference::sample_clock``'s default: no wrap)."""
    if traj.kind == "sampled":
        return None
    v: Params = {
        k: x
        if isinstance(x, bool)
        else tuple(map(np.float64, x))
        if isinstance(x, tuple)
        else np.float64(x)
        for k, x in traj.values.items()
    }
    tau = np.float64(2 * np.pi)
    with np.errstate(divide="ignore", over="ignore"):
        if traj.kind == "constant":
            p = tau / np.abs(v["w"])
        elif traj.kind == "circle":
            p = tau * v["radius"] / np.abs(v["speed"])
        elif traj.kind in ("figure_eight", "lemniscate"):
            p = v["period"]
        elif traj.kind in _BY_KIND:
            p = _BY_KIND[traj.kind](v)
            if p is None:
                return None
        else:
            raise ValueError(f"unknown trajectory kind {traj.kind!r}")
    return p if np.isfinite(p) else None


def sample_clock(traj: TrajectoryParams, t: FloatArray) -> RefPoint:
    """``Trajectory::sample_clock``: the reference at float64 clock times
    ``t`` (k·Ts), each first reduced modulo :func:`cycle` (``fmod``, exact in
    both implementations), then rounded once to the parameters' dtype."""
    t = np.asarray(t, dtype=np.float64)
    if traj.kind == "sampled":
        return sampled.sample_clock(traj.values, t)
    p = cycle(traj)
    if p is not None:
        t = np.fmod(t, p)
    return sample(traj, t.astype(traj.dtype))
