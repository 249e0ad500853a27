"""The standard matrix of whole runs: every trajectory × every law on a TurtleBot3 Burger."""

from __future__ import annotations

from typing import Any

import ddmr
from ddmr.reference.sim import Run


def standard_gains() -> dict[str, Any]:
    """One of each gain form, at values of the paper and of Klančar et al."""
    return {
        "explicit": ddmr.Gains.explicit(2.4, 0.8, 2.4),
        "pole_placement": ddmr.Gains.pole_placement(0.6, 2.0),
        "scheduled": ddmr.Gains.scheduled(0.9, 85.0),
    }


#: The matrix gain of the standard runs: every entry non-zero, so that each
#: product and both sums of a row of K·e show in the bits.
STANDARD_K = ((1.5, 0.3, -0.2), (0.1, 4.0, 2.5))


def standard_laws() -> dict[str, Any]:
    """The three gain forms of the paper's law, then every other law of the core."""
    c = ddmr.controllers
    return {
        **standard_gains(),
        "kanayama": c.kanayama(10.0, 64.0, 16.0),
        "ramsete": c.ramsete(2.0, 0.7),
        "matrix_gain": c.matrix_gain(STANDARD_K),
    }


def standard_trajectories() -> dict[str, tuple[Any, tuple[float, float, float]]]:
    """Every trajectory, each with a start pose that leaves something to correct.

    The arc is the paper's scenario (v_r = 0.01 m/s: large pole-placement k2,
    saturation); the line is driven in reverse (sign(v_r) = −1); the circle
    is clockwise and starts facing almost backwards (|e3| near π); the
    figure-eight is Klančar's, faster than a Burger's wheels (saturation).
    """
    t = ddmr.trajectories
    return {
        "arc": (t.constant(0.01, 0.02, start=(0.0, 0.0, 0.0)), (0.0, 0.0, 0.78)),
        "line": (t.line(-0.15, heading=0.3, start=(0.5, -0.2)), (0.0, 0.0, 0.0)),
        "circle": (t.circle(1.0, 0.2, center=(0.0, 0.0), clockwise=True), (1.2, 0.1, 1.7)),
        "figure_eight": (t.figure_eight(period=30.0), (1.1, 0.8, 0.0)),
        "lemniscate": (t.lemniscate(1.0, period=40.0), (0.9, 0.1, 2.0)),
    }


def standard_runs(duration: float = 600.0, dt: float = 0.01) -> list[tuple[str, Run]]:
    """Every trajectory × every law (3 gain forms + 3 other laws) on a TurtleBot3 Burger.

    Half the runs drive a plant with a 1.5 % larger wheel radius than the
    controller assumes, so the error never settles to exactly zero and the
    plant's own wheel conversion is exercised.
    """
    burger = ddmr.Robot.turtlebot3_burger()
    mismatch = burger.with_wheel_radius(burger.wheel_radius * 1.015)
    out = []
    i = 0
    for tname, (traj, q0) in standard_trajectories().items():
        for gname, gains in standard_laws().items():
            plant = mismatch if i % 2 else None
            out.append((f"{tname}/{gname}", Run(traj, gains, burger, q0, duration, dt, plant)))
            i += 1
    return out
