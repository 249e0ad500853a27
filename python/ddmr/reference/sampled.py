"""References from data, mirroring ``ddmr_core::sampled``.

Linear interpolation in t between samples (segment i is the last with
t_i ≤ t, NumPy's ``searchsorted(side="right") − 1`` as the core's binary
search); before the first sample the first pose with v = ω = 0, after the
last the last pose with v = ω = 0. :func:`derive` fills in θ, v, ω from
positions by central differences, in the core's order.
"""

from __future__ import annotations

import numpy as np

from ddmr._typing import FloatArray
from ddmr.reference import math
from ddmr.reference.tracking import wrap_angle
from ddmr.reference.vectors import Pose, RefPoint

__all__ = ["derive", "sample", "sample_clock", "slope"]


def sample(cols: dict[str, FloatArray], t: FloatArray) -> RefPoint:
    """``Sampled::sample`` at times ``t`` (any shape); ``cols`` has t, x, y, theta, v, w."""
    t = np.asarray(t)
    return _at(cols, t, cols["t"], math.consts(t))


def sample_clock(cols: dict[str, FloatArray], t: FloatArray) -> RefPoint:
    """``Sampled::sample_clock`` at float64 clock times ``t``: segment and
    fraction in float64 (the sample times widened exactly), the fraction
    rounded once to the columns' dtype."""
    t = np.asarray(t, dtype=np.float64)
    return _at(cols, t, cols["t"].astype(np.float64), math.consts(cols["x"]))


def _at(cols: dict[str, FloatArray], t: FloatArray, ts: FloatArray, c: math.Consts) -> RefPoint:
    """The rule of ``Sampled::sample`` with times ``t`` against sample times
    ``ts`` (of t's dtype); the fraction is cast to the columns' dtype."""
    n = len(ts)
    before = ~(t >= ts[0])
    after = t > ts[n - 1]
    at_end = t == ts[n - 1]
    i = np.clip(np.searchsorted(ts, t, side="right") - 1, 0, n - 2)
    inside = ~(before | after | at_end)
    with np.errstate(invalid="ignore", divide="ignore"):  # outside: replaced by zero
        raw = (t - ts[i]) / (ts[i + 1] - ts[i])
    f = np.where(inside, raw.astype(cols["x"].dtype), c.ZERO)

    def channel(name: str, still: bool) -> FloatArray:
        a = cols[name]
        lerp = a[i] + (a[i + 1] - a[i]) * f
        first = c.ZERO if still else a[0]
        last_still = c.ZERO if still else a[n - 1]
        out = np.where(before, first, lerp)
        out = np.where(after, last_still, out)
        return np.where(at_end, a[n - 1], out)

    pose = Pose(channel("x", False), channel("y", False), channel("theta", False))
    return RefPoint(pose, channel("v", True), channel("w", True))


def slope(t: FloatArray, c: FloatArray) -> FloatArray:
    """(c_b − c_a)/(t_b − t_a): (a, b) = (i−1, i+1) inside, (0, 1) and (n−2, n−1) at the ends."""
    n = len(t)
    i = np.arange(n)
    a = np.clip(i - 1, 0, n - 2)
    b = np.clip(i + 1, 1, n - 1)
    return (c[b] - c[a]) / (t[b] - t[a])


def derive(
    t: FloatArray,
    x: FloatArray,
    y: FloatArray,
    theta: FloatArray | None,
    need_v: bool,
    need_w: bool,
) -> dict[str, FloatArray]:
    """``sampled::derive``: θ (unwrapped; the velocity's direction when None), v, ω."""
    c = math.consts(t)
    dx, dy = slope(t, x), slope(t, y)
    if theta is None:
        moving = ~((dx == c.ZERO) & (dy == c.ZERO))
        raw = math.atan2(dy, dx)
        # The previous heading where the robot stands still (0 before it first moves).
        idx = np.maximum.accumulate(np.where(moving, np.arange(len(t)), -1))
        theta = np.where(idx >= 0, raw[np.maximum(idx, 0)], c.ZERO)
    th = np.array(theta, dtype=t.dtype)
    for i in range(1, len(th)):
        th[i] = th[i - 1] + wrap_angle(np.asarray(th[i] - th[i - 1]))
    out = {"theta": th}
    if need_v:
        out["v"] = math.cos(th) * dx + math.sin(th) * dy
    if need_w:
        out["w"] = slope(t, th)
    return out
