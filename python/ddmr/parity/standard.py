"""The standard matrix of whole runs: every trajectory × every law on a TurtleBot3 Burger.

Both axes come from the registries (:data:`ddmr.laws.FAMILIES`,
:data:`ddmr.trajectories.FAMILIES`): a kind joins the matrix by giving its
entry standard instances, and the QEMU firmware's copy of the matrix is
generated from the same data (:mod:`ddmr.parity.firmware`).
"""

from __future__ import annotations

from typing import Any

import ddmr
from ddmr import laws, trajectories
from ddmr.laws import STANDARD_K
from ddmr.reference.sim import Run

__all__ = [
    "STANDARD_K",
    "standard_gains",
    "standard_laws",
    "standard_runs",
    "standard_trajectories",
]


def standard_gains() -> dict[str, Any]:
    """One of each gain form, at values of the paper and of Klančar et al."""
    return {k: v for f in laws.GAIN_FORMS.values() for k, v in f.standard().items()}


def standard_laws() -> dict[str, Any]:
    """The standard instances of every kind of law, in the core's order (the
    three gain forms of the paper's law first)."""
    return {k: v for f in laws.FAMILIES.values() for k, v in f.standard().items()}


def standard_trajectories() -> dict[str, tuple[Any, tuple[float, float, float]]]:
    """The standard instances of every kind of trajectory, each with a start
    pose that leaves something to correct."""
    return {k: v for f in trajectories.FAMILIES.values() for k, v in f.standard().items()}


#: The odd runs' plant wheel radius over the controller's.
MISMATCH = 1.015


def standard_runs(duration: float = 600.0, dt: float = 0.01) -> list[tuple[str, Run]]:
    """Every standard trajectory × every standard law on a TurtleBot3 Burger.

    Half the runs drive a plant with a 1.5 % larger wheel radius than the
    controller assumes, so the error never settles to exactly zero and the
    plant's own wheel conversion is exercised.
    """
    burger = ddmr.Robot.turtlebot3_burger()
    mismatch = burger.with_wheel_radius(burger.wheel_radius * MISMATCH)
    out = []
    i = 0
    for tname, (traj, q0) in standard_trajectories().items():
        for gname, gains in standard_laws().items():
            plant = mismatch if i % 2 else None
            out.append((f"{tname}/{gname}", Run(traj, gains, burger, q0, duration, dt, plant)))
            i += 1
    return out
