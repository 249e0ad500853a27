"""Reference trajectories: analytic, evaluated by the Rust core.

Each function returns a :class:`ddmr.Trajectory`; ``traj.sample(t)`` gives
``(x_r, y_r, θ_r, v_r, ω_r)``. Times in s, lengths in m, angles in rad.
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence

from ddmr._args import finite_tuple, flag
from ddmr._core import Trajectory

__all__ = ["circle", "constant", "figure_eight", "klancar_figure_eight", "lemniscate", "line"]


def constant(v: float, w: float, start: Sequence[float] = (0.0, 0.0, 0.0)) -> Trajectory:
    """Driven by constant ``(v_r, ω_r)`` from ``start = (x, y, θ)``.

    The paper's reference: an exact arc (a line when ``w == 0``).
    """
    return Trajectory.constant(v, w, finite_tuple("start", start, 3))


def line(speed: float, heading: float = 0.0, start: Sequence[float] = (0.0, 0.0)) -> Trajectory:
    """A straight line from ``start = (x, y)`` along ``heading`` at ``speed``."""
    return Trajectory.line(speed, heading, finite_tuple("start", start, 2))


def circle(
    radius: float,
    speed: float,
    center: Sequence[float] = (0.0, 0.0),
    phase: float = 0.0,
    clockwise: bool = False,
) -> Trajectory:
    """A circle about ``center`` from polar angle ``phase``; ``ω_r = ±speed/radius``."""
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
    single = isinstance(amplitude, numbers.Real) and not isinstance(amplitude, bool)
    amp = (amplitude, amplitude) if single else amplitude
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
