"""A timed path through waypoints, mirroring ``ddmr_core::waypoints::plan``.

Natural cubic spline over chord length (Thomas algorithm), evaluated at
evenly spaced parameters, a speed cap from ``max_speed`` and the wheel limit
at each sample's curvature, forward and backward acceleration passes, and
time from Δt = 2Δℓ/(v_{j−1} + v_j). The recurrences run sample by sample as
in the core; the rest is elementwise.
"""

from __future__ import annotations

import numpy as np

from ddmr._typing import FloatArray
from ddmr.reference import math
from ddmr.reference.params import RobotParams, refuse
from ddmr.reference.tracking import wrap_angle

__all__ = ["plan", "second_derivatives"]


def second_derivatives(s: FloatArray, p: FloatArray) -> FloatArray:
    """Natural-spline M (M_0 = M_{m−1} = 0), forward sweep then back substitution."""
    n = len(s)
    t = s.dtype.type
    six, two = t(6.0), t(2.0)
    m = np.zeros(n, dtype=s.dtype)
    c = np.zeros(n, dtype=s.dtype)
    if n < 3:
        return m
    for i in range(1, n - 1):
        h0 = s[i] - s[i - 1]
        h1 = s[i + 1] - s[i]
        rhs = six * ((p[i + 1] - p[i]) / h1 - (p[i] - p[i - 1]) / h0)
        diag = two * (h0 + h1) - h0 * c[i - 1]
        c[i] = h1 / diag
        m[i] = (rhs - h0 * m[i - 1]) / diag
    for i in range(n - 2, 0, -1):
        m[i] = m[i] - c[i] * m[i + 1]
    return m


def _eval(
    s: FloatArray, p: FloatArray, m: FloatArray, i: FloatArray, sigma: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    t = s.dtype.type
    six, two = t(6.0), t(2.0)
    h = s[i + 1] - s[i]
    a = s[i + 1] - sigma
    u = sigma - s[i]
    ca = p[i] / h - m[i] * h / six
    cb = p[i + 1] / h - m[i + 1] * h / six
    val = (m[i] * (a * a * a) + m[i + 1] * (u * u * u)) / (six * h) + ca * a + cb * u
    d1 = (m[i + 1] * (u * u) - m[i] * (a * a)) / (two * h) + (cb - ca)
    d2 = (m[i] * a + m[i + 1] * u) / h
    return val, d1, d2


def plan(
    px: FloatArray,
    py: FloatArray,
    robot: RobotParams,
    max_speed: np.floating,
    max_accel: np.floating,
    wheel_fraction: np.floating,
    samples: int,
) -> dict[str, FloatArray]:
    """``waypoints::plan`` on waypoints (px, py): columns t, x, y, theta, v, w."""
    dt = px.dtype
    t = dt.type
    c = math.consts(px)
    m = len(px)
    if m < 2:
        raise refuse("points", "at least 2 waypoints", m)
    if not (np.isfinite(max_speed) and max_speed > 0):
        raise refuse("max_speed", "finite and > 0", max_speed)
    if not (np.isfinite(max_accel) and max_accel > 0):
        raise refuse("max_accel", "finite and > 0", max_accel)
    if not (np.isfinite(wheel_fraction) and 0 < wheel_fraction <= 1):
        raise refuse("wheel_fraction", "in (0, 1]", wheel_fraction)
    n = samples
    if n < 3:
        raise refuse("samples", "at least 3", n)
    if not (np.all(np.isfinite(px)) and np.all(np.isfinite(py))):
        both = np.concatenate([px, py])
        raise refuse("points", "finite", both[~np.isfinite(both)][0])
    s = np.zeros(m, dtype=dt)
    for i in range(1, m):
        ddx = px[i] - px[i - 1]
        ddy = py[i] - py[i - 1]
        d = np.sqrt(ddx * ddx + ddy * ddy)
        if not d > 0:
            raise refuse("points", "distinct consecutive waypoints", i)
        s[i] = s[i - 1] + d
    mx = second_derivatives(s, px)
    my = second_derivatives(s, py)

    total = s[m - 1]
    last = t(n - 1)
    j = np.arange(n)
    sigma = np.where(j == n - 1, total, total * j.astype(dt) / last)
    seg = np.clip(np.searchsorted(s, sigma, side="left") - 1, 0, m - 2)
    x, dx, ddx = _eval(s, px, mx, seg, sigma)
    y, dy, ddy = _eval(s, py, my, seg, sigma)
    speed2 = dx * dx + dy * dy
    kappa = (dx * ddy - dy * ddx) / (speed2 * np.sqrt(speed2))
    heading = math.atan2(dy, dx)
    theta = np.array(heading, dtype=dt)
    for k in range(1, n):
        theta[k] = theta[k - 1] + wrap_angle(np.asarray(heading[k] - theta[k - 1]))
    cap = np.full(n, max_speed, dtype=dt)
    if robot.max_wheel_speed is not None:
        wcap = (
            wheel_fraction
            * robot.max_wheel_speed
            * robot.wheel_radius
            / (c.ONE + robot.half_track * np.abs(kappa))
        )
        cap = np.where(wcap < cap, wcap, cap)
    dl = np.zeros(n, dtype=dt)
    dl[1:] = np.sqrt((x[1:] - x[:-1]) * (x[1:] - x[:-1]) + (y[1:] - y[:-1]) * (y[1:] - y[:-1]))
    two_a = c.TWO * max_accel
    v = cap.copy()
    v[0] = c.ZERO
    for k in range(1, n):
        reach = np.sqrt(v[k - 1] * v[k - 1] + two_a * dl[k])
        if reach < v[k]:
            v[k] = reach
    v[n - 1] = c.ZERO
    for k in range(n - 2, -1, -1):
        reach = np.sqrt(v[k + 1] * v[k + 1] + two_a * dl[k + 1])
        if reach < v[k]:
            v[k] = reach
    tt = np.zeros(n, dtype=dt)
    for k in range(1, n):
        tt[k] = tt[k - 1] + c.TWO * dl[k] / (v[k - 1] + v[k])
    return {"t": tt, "x": x, "y": y, "theta": theta, "v": v, "w": v * kappa}
