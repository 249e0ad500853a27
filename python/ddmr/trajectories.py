"""Reference trajectories: analytic, evaluated by the Rust core.

Each function returns a :class:`ddmr.Trajectory`; ``traj.sample(t)`` gives
``(x_r, y_r, θ_r, v_r, ω_r)``. Times in s, lengths in m, angles in rad.
"""

from __future__ import annotations

from collections.abc import Sequence

from ddmr._args import finite_tuple, radians
from ddmr._core import Trajectory

__all__ = ["circle", "constant", "figure_eight", "klancar_figure_eight", "lemniscate", "line"]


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
    return Trajectory.circle(radius, speed, finite_tuple("center", center, 2), phase, clockwise)


def figure_eight(
    period: float = 30.0,
    center: Sequence[float] = (1.1, 0.9),
    amplitude: float | Sequence[float] = 0.7,
) -> Trajectory:
    """Klančar's figure-eight: ``x = cx + ax·sin(Ωt)``, ``y = cy + ay·sin(2Ωt)``, Ω = 2π/period.

    The defaults are Klančar et al.'s benchmark, whose peak speed is
    0.33 m/s; a TurtleBot3 Burger (0.22 m/s) needs ``period >= 45``.
    """
    amp = (amplitude, amplitude) if isinstance(amplitude, (int, float)) else amplitude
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
