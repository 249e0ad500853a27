"""Named reference trajectories for ``ddmr run``, sized for a TurtleBot3 Burger.

Each starts near :data:`START`, where ``ddmr emulate`` puts the robot by
default, so that the two commands work together without extra arguments.
"""

from __future__ import annotations

import math

from ddmr import trajectories
from ddmr._core import Trajectory
from ddmr.can.bus import START as _START

__all__ = ["PRESETS", "START", "preset"]

#: The robot's default start pose (m, m, rad): Klančar's figure-eight start.
START = _START

#: name → (what it is, default period or None).
PRESETS = {
    "figure-eight": ("Klančar's figure-eight about (1.1, 0.9), half-extents 0.7 m", 60.0),
    "lemniscate": ("lemniscate of Gerono through (1.1, 0.8), half-width 0.7 m", 60.0),
    "circle": ("circle of radius 0.5 m from (1.1, 0.8), 0.1 m/s", None),
    "line": ("straight line from (1.1, 0.8) along +x, 0.1 m/s", None),
}


def preset(name: str, period: float | None = None) -> Trajectory:
    """The trajectory called ``name``; ``period`` (s) for the periodic ones."""
    if name not in PRESETS:
        raise ValueError(f"trajectory must be one of {', '.join(PRESETS)}, got {name!r}")
    default = PRESETS[name][1]
    if period is not None and default is None:
        raise ValueError(f"period applies to periodic trajectories only, not {name!r}")
    p = default if period is None else period
    if p is not None and not (math.isfinite(p) and p > 0):
        raise ValueError(f"period must be finite and > 0 s, got {period!r}")
    if name == "figure-eight":
        assert p is not None  # every periodic preset has a default period
        return trajectories.figure_eight(period=p, center=(1.1, 0.9), amplitude=0.7)
    if name == "lemniscate":
        assert p is not None
        return trajectories.lemniscate(a=0.7, period=p, center=(0.4, 0.8))
    if name == "circle":
        return trajectories.circle(0.5, 0.1, center=(1.1, 1.3), phase=-math.pi / 2)
    return trajectories.line(0.1, 0.0, start=(1.1, 0.8))
