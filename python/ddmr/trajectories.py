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
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ddmr import _core, kinds, pathfile
from ddmr._args import finite_tuple, positive, radians
from ddmr._core import Robot, Trajectory
from ddmr._prose import phrase
from ddmr._typing import FloatArray

__all__ = [
    "FAMILIES",
    "Family",
    "circle",
    "constant",
    "describe",
    "figure_eight",
    "from_csv",
    "is_path_file",
    "klancar_figure_eight",
    "lemniscate",
    "line",
    "random_walk",
    "sampled",
    "through_waypoints",
    "to_csv",
]


def _heading_in_radians(traj: Trajectory) -> None:
    radians("start[2] (heading)", traj.params["start"][2], stacklevel=4)


def _phase_in_radians(traj: Trajectory) -> None:
    radians("phase", traj.params["phase"], stacklevel=4)


def _amplitude_pair(given: dict[str, Any]) -> None:
    a = given.get("amplitude")
    if isinstance(a, numbers.Real) and not isinstance(a, bool):
        given["amplitude"] = (a, a)


#: ``constant(v, w, start=(0, 0, 0))``: driven by constant ``(v_r, ω_r)`` from
#: ``start = (x, y, θ)``, the paper's reference.
constant: Callable[..., Trajectory] = kinds.constructor(
    "trajectory",
    "constant",
    """constant(v, w, start=(0.0, 0.0, 0.0)) -> Trajectory

    Driven by constant ``(v_r, ω_r)`` (m/s, rad/s) from ``start = (x, y, θ)``.

    The paper's reference: an exact arc (a line when ``w == 0``).
    """,
    check=_heading_in_radians,
)


def line(speed: float, heading: float = 0.0, start: Sequence[float] = (0.0, 0.0)) -> Trajectory:
    """A straight line from ``start = (x, y)`` along ``heading`` at ``speed``."""
    radians("heading", heading)
    return Trajectory.line(speed, heading, finite_tuple("start", start, 2))


#: A circle about ``center`` from polar angle ``phase``.
circle: Callable[..., Trajectory] = kinds.constructor(
    "trajectory",
    "circle",
    """circle(radius, speed, center=(0.0, 0.0), phase=0.0, clockwise=False) -> Trajectory

    A circle of ``radius`` (m, > 0) about ``center`` at ``speed`` (m/s) from
    polar angle ``phase`` (rad); ``ω_r = ±speed/radius``.
    """,
    check=_phase_in_radians,
)

#: Klančar's figure-eight.
figure_eight: Callable[..., Trajectory] = kinds.constructor(
    "trajectory",
    "figure_eight",
    """figure_eight(period=30.0, center=(1.1, 0.9), amplitude=(0.7, 0.7)) -> Trajectory

    Klančar's figure-eight: ``x = cx + ax·sin(Ωt)``, ``y = cy + ay·sin(2Ωt)``,
    Ω = 2π/period; ``amplitude`` (m, > 0) one number for both half-extents
    or a pair.

    The defaults (the core's) are Klančar et al.'s benchmark, whose peak
    speed is 0.33 m/s; a TurtleBot3 Burger (0.22 m/s) needs ``period >= 45``.
    """,
    prepare=_amplitude_pair,
    order=("period", "center", "amplitude"),  # the period first, as published
)


def klancar_figure_eight() -> Trajectory:
    """Klančar et al. (2017)'s benchmark figure-eight, start pose (1.1, 0.8, 0)."""
    return figure_eight()


#: A lemniscate of Gerono.
lemniscate: Callable[..., Trajectory] = kinds.constructor(
    "trajectory",
    "lemniscate",
    """lemniscate(a=1.0, period=40.0, center=(0.0, 0.0)) -> Trajectory

    A lemniscate of Gerono: ``x = cx + a·cos(Ωt)``, ``y = cy + a·sin(Ωt)·cos(Ωt)``,
    half-width ``a`` (m, > 0), ``period`` (s, > 0).
    """,
)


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


#: :func:`through_waypoints`' default acceleration: the top speed reached in
#: this many seconds (s). One second is gentle for a small robot (a Burger's
#: 0.22 m/s in 1 s is 0.022 g) and still leaves the path's timing to its turns.
ACCEL_TIME = 1.0


def through_waypoints(
    points: ArrayLike,
    max_speed: float | None = None,
    max_accel: float | None = None,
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
    rest is left to feedback). The result is a :func:`sampled` reference
    whose θ, v_r and ω_r = v_r·κ are the spline's own.

    ``robot`` is required: its wheels bound the profile, and no robot is
    assumed for the user. ``max_speed`` defaults to ``wheel_fraction`` of
    the robot's top speed (``max_wheel_speed × wheel_radius``; a robot
    without a wheel limit needs it given), ``max_accel`` to that speed
    reached in :data:`ACCEL_TIME`.
    """
    if robot is None:
        raise ValueError(
            "robot is required: its wheel limits shape the path's speed profile "
            "(e.g. robot=ddmr.Robot.turtlebot3_burger())"
        )
    if max_speed is None:
        if robot.max_wheel_speed is None:
            raise ValueError(
                "max_speed is required for a robot without max_wheel_speed (m/s, finite and > 0)"
            )
        top = robot.max_wheel_speed * robot.wheel_radius
        max_speed = float(wheel_fraction) * top
    if max_accel is None:
        max_accel = float(max_speed) / ACCEL_TIME
    try:
        pts = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError("points must be an (m, 2) array of numbers") from None
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
        raise ValueError(f"points must be an (m, 2) array with m >= 2, got shape {pts.shape}")
    spacing = positive("spacing", spacing)
    if not np.all(np.isfinite(pts)):
        raise ValueError("points must be finite")
    _check_no_turning_back(pts)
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


def _check_no_turning_back(pts: FloatArray) -> None:
    """Refuses waypoints that go there and back along one line (``a → b → a``,
    or on to any point behind ``b``): the spline through them stops and
    reverses at ``b``, where the path has no heading and its curvature is
    infinite, so no wheel speeds follow it. Named by their indices, as the
    ``points`` array numbers them."""
    a, b = np.diff(pts, axis=0)[:-1], np.diff(pts, axis=0)[1:]
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    dot = np.sum(a * b, axis=1)
    scale = np.hypot(*a.T) * np.hypot(*b.T)
    back = np.flatnonzero((dot < 0) & (np.abs(cross) <= 1e-9 * scale))
    if len(back):
        i = int(back[0]) + 1
        p = ", ".join(f"{j} {tuple(float(c) for c in pts[j])}" for j in (i - 1, i, i + 1))
        raise ValueError(
            f"points must not turn back along their own line: points {p} go there and "
            f"back, and the path has no heading at point {i} (add a point beside the line "
            "to turn around on, or split the path there)"
        )


#: Upper bound on a planned path's samples (16 MB of float64 columns a million).
MAX_PATH_SAMPLES = 10_000_000


def is_path_file(text: str) -> bool:
    """Whether ``--trajectory TEXT`` names a path file rather than a preset:
    it ends in ``.csv`` (any case) or is an existing file. ``ddmr run`` and
    ``ddmr sweep`` both decide by this, so a file is never taken for a name."""
    return text.lower().endswith(".csv") or os.path.isfile(text)


def from_csv(
    path: str | os.PathLike[str],
    robot: Robot | None = None,
    *,
    max_speed: float | None = None,
    max_accel: float | None = None,
) -> Trajectory:
    """The path in the CSV file ``path`` (:mod:`ddmr.pathfile` says what it may hold).

    A timed path (``t, x, y[, theta, v, w]``) is a :func:`sampled`
    reference. Waypoints (``x, y`` only) are planned by
    :func:`through_waypoints` with ``robot``'s wheel limits (required for
    them) and ``max_speed``, ``max_accel`` (default: as that function's).
    """
    table = pathfile.read(path)
    cols = table.columns
    if table.timed:
        opt = {c: cols[c] for c in ("theta", "v", "w") if c in cols}
        return sampled(cols["t"], cols["x"], cols["y"], **opt)
    if robot is None:
        raise ValueError(
            f"trajectory file {os.fspath(path)!r} holds waypoints (x, y without t): planning "
            "them into a timed path needs the robot whose wheel limits it must keep (robot=)"
        )
    points = np.column_stack([cols["x"], cols["y"]])
    return through_waypoints(points, max_speed, max_accel, robot)


def to_csv(
    traj: Trajectory,
    path: str | os.PathLike[str],
    *,
    dt: float | None = None,
    duration: float | None = None,
    overwrite: bool = False,
) -> None:
    """``traj`` as a timed path file (``t, x, y, theta, v, w``) that
    :func:`from_csv` reads back to the same reference.

    A path from data (kind ``sampled``) is written sample for sample, every
    bit kept. An analytic one is sampled every ``dt`` s from 0 to
    ``duration`` s (both required for it); between its samples the file's
    reference is linear, so choose ``dt`` small against the path's turns.
    The file is complete or absent; an existing one needs ``overwrite``.

    (A function rather than a ``Trajectory.to_csv`` method: ``Trajectory``
    is the core's class, and the core does no I/O.)
    """
    if traj.kind == "sampled":
        if dt is not None or duration is not None:
            raise ValueError("dt and duration apply to analytic trajectories, not to a sampled one")
        cols = {c: np.asarray(traj.params[c]) for c in pathfile.CSV_COLUMNS}
    else:
        if dt is None or duration is None:
            raise ValueError(f"a {traj.kind} trajectory needs dt and duration (s) to be sampled")
        step, length = positive("dt", dt), positive("duration", duration)
        n = math.floor(length / step + 1e-9) + 1
        if n < 2 or n > MAX_PATH_SAMPLES:
            raise ValueError(f"duration / dt must give 2..={MAX_PATH_SAMPLES} samples, got {n}")
        t = np.arange(n) * step
        rows = traj.sample(t)
        cols = {"t": t, **{c: rows[:, i] for i, c in enumerate(pathfile.CSV_COLUMNS[1:])}}
    pathfile.write(cols, path, overwrite=overwrite)


# --- one entry per kind of the core: instances for parity, tests and prose --------------
#
# The binding lists the kinds (``_core.trajectory_kinds()``);
# ``tests/core/test_registries.py`` fails when one of them has no entry here.

Pose = tuple[float, float, float]


@dataclass(frozen=True)
class Family:
    """How to get trajectories of one kind, and how to say what one is.

    ``standard`` names the parity matrix's instances, each with a start pose
    that leaves something to correct (empty: random cases only); ``generator``
    draws one from a NumPy generator (None: each parameter drawn by its
    described range, :func:`ddmr.kinds.draw`); ``title`` and ``symbols`` (parameter →
    symbol, unit) give :func:`describe` its words. (The tests' hypothesis
    strategies are derived from the core's description, in ``tests/``.)
    """

    kind: str
    title: str
    standard: Callable[[], dict[str, tuple[Trajectory, Pose]]]
    generator: Callable[[np.random.Generator], Trajectory] | None = None
    symbols: Mapping[str, tuple[str, str]] = field(default_factory=dict)

    def random(self, rng: np.random.Generator) -> Trajectory:
        """A random instance: the entry's generator's, or drawn by the core's description."""
        if self.generator is not None:
            return self.generator(rng)
        t: Trajectory = kinds.draw("trajectory", self.kind, rng)
        return t


def _u(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(rng.uniform(lo, hi))


def _xy(rng: np.random.Generator) -> tuple[float, float]:
    return (_u(rng, -5, 5), _u(rng, -5, 5))


# Headings and phases beyond ±2π on purpose (the core must wrap them): the
# random instances use the binding's constructors, which do not warn about
# degrees as the functions above do.


def _random_constant(rng: np.random.Generator) -> Trajectory:
    if rng.random() < 0.5:  # a line: ω = 0 exactly
        return Trajectory.line(_u(rng, -1, 1), _u(rng, -4, 4), _xy(rng))
    return Trajectory.make(
        "constant", v=_u(rng, -1, 1), w=_u(rng, -2, 2), start=(*_xy(rng), _u(rng, -10, 10))
    )


def random_walk(rng: np.random.Generator, m: int) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Times and positions of a wandering robot (some repeated positions: standing still)."""
    t = np.cumsum(rng.uniform(0.01, 0.5, m)) + rng.uniform(-10, 10)
    steps = rng.normal(0.0, 0.2, (m, 2))
    steps[rng.random(m) < 0.1] = 0.0
    xy = np.cumsum(steps, axis=0) + rng.uniform(-5, 5, 2)
    return t, xy[:, 0], xy[:, 1]


def _random_sampled(rng: np.random.Generator) -> Trajectory:
    """A sampled path with random columns (θ wandering beyond ±π)."""
    m = int(rng.integers(2, 60))
    t, x, y = random_walk(rng, m)
    th = np.cumsum(rng.uniform(-1.0, 1.0, m)) + rng.uniform(-10, 10)
    return _core.sampled_path(t, x, y, th, rng.uniform(-1, 1, m), rng.uniform(-2, 2, m))


#: Every kind of ``ddmr.Trajectory``, by ``Trajectory.kind``.
FAMILIES: dict[str, Family] = {
    # The arc is the paper's scenario (v_r = 0.01 m/s: large pole-placement
    # k2, saturation); the line is driven in reverse (sign(v_r) = −1).
    "constant": Family(
        "constant",
        "a constant-(v_r, ω_r) arc",
        lambda: {
            "arc": (constant(0.01, 0.02, start=(0.0, 0.0, 0.0)), (0.0, 0.0, 0.78)),
            "line": (line(-0.15, heading=0.3, start=(0.5, -0.2)), (0.0, 0.0, 0.0)),
        },
        _random_constant,
        {"v": ("v_r", "m/s"), "w": ("ω_r", "rad/s")},
    ),
    # Clockwise, starting almost backwards (|e3| near π).
    "circle": Family(
        "circle",
        "a circle",
        lambda: {"circle": (circle(1.0, 0.2, center=(0.0, 0.0), clockwise=True), (1.2, 0.1, 1.7))},
        lambda rng: Trajectory.make(
            "circle",
            radius=_u(rng, 0.1, 5),
            speed=_u(rng, -1, 1),
            center=_xy(rng),
            phase=_u(rng, -4, 4),
            clockwise=bool(rng.random() < 0.5),
        ),
        {"radius": ("r", "m"), "speed": ("v", "m/s")},
    ),
    # Klančar's, faster than a Burger's wheels (saturation).
    "figure_eight": Family(
        "figure_eight",
        "Klančar's figure-eight",
        lambda: {"figure_eight": (figure_eight(period=30.0), (1.1, 0.8, 0.0))},
        lambda rng: figure_eight(_u(rng, 5, 100), _xy(rng), (_u(rng, 0.1, 3), _u(rng, 0.1, 3))),
        {"amplitude": ("half-extents", "m"), "period": ("period", "s")},
    ),
    "lemniscate": Family(
        "lemniscate",
        "a lemniscate of Gerono",
        lambda: {"lemniscate": (lemniscate(1.0, period=40.0), (0.9, 0.1, 2.0))},
        lambda rng: lemniscate(_u(rng, 0.1, 3), _u(rng, 5, 100), _xy(rng)),
        {"a": ("a", "m"), "period": ("period", "s")},
    ),
    # Not in the parity matrix (whose runs the QEMU firmware repeats from
    # generated code, which holds no sample buffers); random paths instead.
    "sampled": Family("sampled", "a path from samples", dict, _random_sampled),
}


def describe(traj: Trajectory) -> str:
    """``title (sym = value unit, ...)``: what ``traj`` is, from its own parameters."""
    family = FAMILIES[traj.kind]
    return phrase(family.title, family.symbols, traj.params)
