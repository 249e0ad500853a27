"""Reference trajectories, evaluated by the Rust core: analytic shapes, and
paths from data (:func:`sampled`, :func:`through_waypoints`, :func:`from_csv`).

Each function returns a :class:`ddmr.Trajectory`; ``traj.sample(t)`` gives
``(x_r, y_r, θ_r, v_r, ω_r)`` for a time, or an ``(n, 5)`` array for an
array of times. Times in s, lengths in m, angles in rad.
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ddmr import _core
from ddmr._args import finite_tuple, flag, positive, radians
from ddmr._core import Robot, Trajectory
from ddmr._typing import FloatArray

__all__ = [
    "circle",
    "constant",
    "figure_eight",
    "from_csv",
    "klancar_figure_eight",
    "lemniscate",
    "line",
    "sampled",
    "through_waypoints",
]


def constant(v: float, w: float, start: Sequence[float] = (0.0, 0.0, 0.0)) -> Trajectory:
    """Driven by constant ``(v_r, ω_r)`` from ``start = (x, y, θ)``.

    The paper's reference: an exact arc (a line when ``w == 0``).
    """
    s = finite_tuple("start", start, 3)
    radians("start[2] (heading)", s[2])
    return Trajectory.constant(v, w, s)


def line(speed: float, heading: float = 0.0, start: Sequence[float] = (0.0, 0.0)) -> Trajectory:
    """A straight line from ``start = (x, y)`` along ``heading`` at ``speed``."""
    radians("heading", heading)
    return Trajectory.line(speed, heading, finite_tuple("start", start, 2))


def circle(
    radius: float,
    speed: float,
    center: Sequence[float] = (0.0, 0.0),
    phase: float = 0.0,
    clockwise: bool = False,
) -> Trajectory:
    """A circle about ``center`` from polar angle ``phase`` (rad); ``ω_r = ±speed/radius``."""
    radians("phase", phase)
    center = finite_tuple("center", center, 2)
    return Trajectory.circle(radius, speed, center, phase, flag("clockwise", clockwise))


def figure_eight(
    period: float = 30.0,
    center: Sequence[float] = (1.1, 0.9),
    amplitude: float | Sequence[float] = 0.7,
) -> Trajectory:
    """Klančar's figure-eight: ``x = cx + ax·sin(Ωt)``, ``y = cy + ay·sin(2Ωt)``, Ω = 2π/period.

    The defaults are Klančar et al.'s benchmark, whose peak speed is
    0.33 m/s; a TurtleBot3 Burger (0.22 m/s) needs ``period >= 45``.
    """
    amp: object = amplitude
    if isinstance(amplitude, numbers.Real) and not isinstance(amplitude, bool):
        amp = (amplitude, amplitude)
    return Trajectory.figure_eight(
        finite_tuple("center", center, 2), finite_tuple("amplitude", amp, 2), period
    )


def klancar_figure_eight() -> Trajectory:
    """Klančar et al. (2017)'s benchmark figure-eight, start pose (1.1, 0.8, 0)."""
    return figure_eight()


def lemniscate(
    a: float = 1.0, period: float = 40.0, center: Sequence[float] = (0.0, 0.0)
) -> Trajectory:
    """A lemniscate of Gerono: ``x = cx + a·cos(Ωt)``, ``y = cy + a·sin(Ωt)·cos(Ωt)``."""
    return Trajectory.lemniscate(a, period, finite_tuple("center", center, 2))


def _column(name: str, value: ArrayLike, n: int | None = None) -> FloatArray:
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a 1-D array of numbers") from None
    if a.ndim != 1:
        raise ValueError(f"{name} must be a 1-D array of numbers, got shape {a.shape}")
    if n is not None and len(a) != n:
        raise ValueError(f"{name} must have as many samples as t ({n}), got {len(a)}")
    return np.ascontiguousarray(a)


def sampled(
    t: ArrayLike,
    x: ArrayLike,
    y: ArrayLike,
    theta: ArrayLike | None = None,
    v: ArrayLike | None = None,
    w: ArrayLike | None = None,
) -> Trajectory:
    """A reference from samples, as a planner or a recorded run gives them.

    Args:
        t: sample times (s), strictly increasing, at least 2.
        x, y: positions (m).
        theta: headings (rad); unwrapped here. Default: the direction of
            the velocity (central differences of x, y).
        v: feed-forward speed (m/s). Default: the velocity's component along
            the heading, by central differences (one-sided at the ends).
        w: feed-forward turn rate (rad/s). Default: dθ/dt, likewise.

    Between samples every channel is linear in t (exactly the sample at a
    sample time). Before ``t[0]`` the reference waits at the first pose
    with v = ω = 0; after ``t[-1]`` it stands at the last pose with
    v = ω = 0 (the path is over: the robot comes to rest there).
    """
    tc = _column("t", t)
    n = len(tc)
    xc, yc = _column("x", x, n), _column("y", y, n)
    th = None if theta is None else _column("theta", theta, n)
    vc = None if v is None else _column("v", v, n)
    wc = None if w is None else _column("w", w, n)
    if th is None or vc is None or wc is None or theta is not None:
        d = _core.sampled_derive(tc, xc, yc, th, vc is None, wc is None, "float64")
        th = d["theta"]
        vc = d["v"] if vc is None else vc
        wc = d["w"] if wc is None else wc
    return _core.sampled_path(tc, xc, yc, th, vc, wc)


def through_waypoints(
    points: ArrayLike,
    max_speed: float,
    max_accel: float,
    robot: Robot | None = None,
    *,
    spacing: float = 0.01,
    wheel_fraction: float = 0.8,
) -> Trajectory:
    """A smooth, timed path through waypoints that the robot's wheels allow.

    A natural cubic spline through ``points`` ((m, 2), m ≥ 2, in m) over
    chord length, sampled every ``spacing`` m (about), with a speed profile
    from rest to rest: at most ``max_speed`` (m/s), accelerating and braking
    at most ``max_accel`` (m/s²), and slow enough in curves that both
    wheels stay within ``wheel_fraction`` of ``robot.max_wheel_speed`` (the
    rest is left to feedback). ``robot`` defaults to a TurtleBot3 Burger.
    The result is a :func:`sampled` reference whose θ, v_r and ω_r = v_r·κ
    are the spline's own.
    """
    robot = Robot.turtlebot3_burger() if robot is None else robot
    try:
        pts = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError("points must be an (m, 2) array of numbers") from None
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
        raise ValueError(f"points must be an (m, 2) array with m >= 2, got shape {pts.shape}")
    spacing = positive("spacing", spacing)
    if not np.all(np.isfinite(pts)):
        raise ValueError("points must be finite")
    length = float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))
    samples = max(3, math.ceil(length / spacing) + 1)
    if samples > MAX_PATH_SAMPLES:
        raise ValueError(
            f"spacing must give at most {MAX_PATH_SAMPLES} samples, got {samples} "
            f"({length:.6g} m every {spacing} m)"
        )
    d = _core.plan_waypoints(
        np.ascontiguousarray(pts[:, 0]),
        np.ascontiguousarray(pts[:, 1]),
        robot,
        float(max_speed),
        float(max_accel),
        float(wheel_fraction),
        samples,
        "float64",
    )
    return _core.sampled_path(d["t"], d["x"], d["y"], d["theta"], d["v"], d["w"])


#: Upper bound on a planned path's samples (16 MB of float64 columns a million).
MAX_PATH_SAMPLES = 10_000_000


def from_csv(path: str | os.PathLike[str]) -> Trajectory:
    """A :func:`sampled` reference from a CSV file with a header row:
    columns ``t, x, y`` and optionally ``theta, v, w`` (s, m, m, rad, m/s, rad/s)."""
    try:
        # names=True: a structured array, one field per header column.
        data: np.ndarray[Any, np.dtype[np.void]] = np.genfromtxt(
            path, delimiter=",", names=True, dtype=np.float64
        )
    except (OSError, ValueError) as e:
        raise ValueError(f"trajectory file {os.fspath(path)!r}: {e}") from None
    names = data.dtype.names or ()
    missing = [c for c in ("t", "x", "y") if c not in names]
    if missing:
        raise ValueError(
            f"trajectory file {os.fspath(path)!r} needs columns t, x, y[, theta, v, w]; "
            f"missing {', '.join(missing)}"
        )
    data = np.atleast_1d(data)
    opt = {c: data[c] for c in ("theta", "v", "w") if c in names}
    return sampled(data["t"], data["x"], data["y"], **opt)
