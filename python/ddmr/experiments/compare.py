"""Every tracking law on the same references, limits and disturbances.

No single peer library puts the paper's law, Kanayama's, the RAMSETE law,
a generic pole placer and the LTV (LQR) unicycle law side by side under one simulator and one set of
metrics; this does, with one long table and a ranking per metric.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ddmr import laws as law_registry
from ddmr import trajectories
from ddmr._core import Gains, Law, Robot, Trajectory
from ddmr.experiments import extras
from ddmr.experiments.batch import Encoders, Run, run_batch
from ddmr.laws import Contender

BURGER = Robot.turtlebot3_burger()

#: Metrics ranked (smaller is better for all).
RANKED = (
    "rms_position",
    "max_position",
    "final_position",
    "itae_position",
    "rms_heading",
    "settling_position",
    "time_saturated",
    "peak_wheel_speed",
)

#: Initial offsets from the reference's start, in its frame: (behind/ahead
#: along its heading, to its left, heading offset).
OFFSETS = ((-0.10, 0.10, 0.30), (0.05, -0.15, -0.50))


#: The comparison's references: each one takes a Burger's wheels near or
#: past their limit (the setup text says how far, from the trajectory itself).
REFERENCES: dict[str, Callable[[], Trajectory]] = {
    "circle": lambda: trajectories.circle(1.0, 0.2),
    "figure-eight": trajectories.klancar_figure_eight,
    "lemniscate": lambda: trajectories.lemniscate(a=1.0, period=40.0),
}


def references() -> dict[str, Trajectory]:
    """The comparison's references, by name."""
    return {name: make() for name, make in REFERENCES.items()}


#: The laws compared: each kind's from its registry entry
#: (:meth:`ddmr.laws.Family.contenders`), in the core's order, with gains
#: from their authors' papers where given (the core's defaults otherwise).
CONTENDERS: tuple[Contender, ...] = tuple(
    c for family in law_registry.FAMILIES.values() for c in family.contenders()
)


def laws(reference: Trajectory) -> dict[str, Gains | Law]:
    """The laws of :data:`CONTENDERS` built for ``reference``, by name."""
    _, _, _, v0, _ = reference.sample(0.0)
    out: dict[str, Gains | Law] = {}
    for c in CONTENDERS:
        if not c.from_rest and v0 == 0:
            # A path that starts at rest: the error model at v_r = 0 is not
            # controllable, so no fixed K places eq. (17)'s poles there.
            warnings.warn(f"the {c.name!r} law needs v_r != 0 at t = 0; left out", stacklevel=2)
        elif c.needs is None or extras.installed(c.needs):
            out[c.name] = c.build(reference)
        else:
            warnings.warn(
                extras.missing(c.needs, f"the {c.name!r} law") + "; left out", stacklevel=2
            )
    return out


@dataclass(frozen=True)
class Condition:
    """One set of limits and disturbances the laws all run under."""

    name: str  #: with ``{robot}`` for the robot's short name (:meth:`title`)
    limits: bool
    radius_scale: float = 1.0  #: plant wheel radius / the controller's assumed radius
    encoders: Encoders | None = None  #: feedback through noisy encoders and odometry

    def title(self, robot: str = "Burger") -> str:
        """The condition's name for a robot called ``robot`` ("Burger limits")."""
        return self.name.format(robot=robot)


#: Encoder feedback: 8192 counts a turn, 2 counts of noise a reading.
NOISY_ENCODERS = Encoders(cpr=8192.0, noise_counts=2.0, seed=2017)

#: The disturbances come one at a time: together, odometry with a wrong
#: wheel radius drifts by 3 % of the distance driven, which no feedback on
#: the odometry can see, and that drift would hide everything else.
CONDITIONS = (
    Condition("unlimited", False),
    Condition("{robot} limits", True),
    Condition("{robot} + 3 % wheel radius", True, radius_scale=1.03),
    Condition("{robot} + encoder feedback", True, encoders=NOISY_ENCODERS),
)


def offset_start(reference: Trajectory, offset: Sequence[float]) -> tuple[float, float, float]:
    """The reference's t = 0 pose moved by ``offset`` in its own frame."""
    x, y, th, _, _ = reference.sample(0.0)
    a, lat, dth = offset
    return (
        x + a * math.cos(th) - lat * math.sin(th),
        y + a * math.sin(th) + lat * math.cos(th),
        th + dth,
    )


def cases(
    refs: dict[str, Trajectory] | None = None, robot: Robot = BURGER, label: str = "Burger"
) -> list[dict[str, Any]]:
    """Every (reference, condition, offset, law) case with its Run (``refs``:
    other references than :func:`references`, e.g. a path file's; ``robot``,
    called ``label`` in the conditions' names: another robot than the Burger)."""
    out = []
    for ref_name, ref in (references() if refs is None else refs).items():
        for cond in CONDITIONS:
            limited = robot if cond.limits else robot.unlimited()
            plant = limited.with_wheel_radius(limited.wheel_radius * cond.radius_scale)
            for oi, off in enumerate(OFFSETS):
                q0 = offset_start(ref, off)
                for law_name, law in laws(ref).items():
                    out.append(
                        {
                            "reference": ref_name,
                            "condition": cond.title(label),
                            "offset": oi,
                            "law": law_name,
                            "run": Run(ref, law, limited, q0, plant, cond.encoders),
                        }
                    )
    return out


#: Settling band floor (m for position, rad for heading): below a millimetre
#: the encoder-feedback runs wander with the encoder noise, which is not a
#: failure to settle.
SETTLE_FLOOR = 1e-3
#: Settling band: this share of the error's peak (or the floor, if larger).
SETTLE_FRAC = 0.02


def run(
    duration: float = 60.0,
    dt: float = 0.01,
    progress: bool = False,
    refs: dict[str, Trajectory] | None = None,
    robot: Robot = BURGER,
    label: str = "Burger",
) -> list[dict[str, Any]]:
    """Runs the comparison (of :func:`cases`); one record a case."""
    cs = cases(refs, robot, label)
    table = run_batch(
        [c["run"] for c in cs],
        duration,
        dt,
        progress=progress,
        settle_frac=SETTLE_FRAC,
        settle_floor=SETTLE_FLOOR,
    )
    records = []
    for i, c in enumerate(cs):
        rec = {k: v for k, v in c.items() if k != "run"}
        for name, col in table.items():
            v = col[i]
            rec[name] = v.tolist() if hasattr(v, "tolist") else v
        records.append(rec)
    return records


def ranking(records: Sequence[dict[str, Any]], metric: str) -> list[tuple[str, float, float]]:
    """Laws ordered by their mean rank on ``metric`` over every scenario.

    A scenario is one (reference, condition, offset); within it the laws are
    ranked 1 (best) to n, ties sharing the mean rank. Returns (law, mean
    rank, median of the metric).
    """
    by_scenario: dict[tuple[str, str, float], list[tuple[str, float]]] = {}
    for r in records:
        key = (r["reference"], r["condition"], r["offset"])
        by_scenario.setdefault(key, []).append((r["law"], float(r[metric])))
    ranks: dict[str, list[float]] = {}
    values: dict[str, list[float]] = {}
    for entries in by_scenario.values():
        vals = np.array([v if not math.isnan(v) else math.inf for _, v in entries])
        order = _mean_ranks(vals)
        for (law, v), rk in zip(entries, order):
            ranks.setdefault(law, []).append(rk)
            values.setdefault(law, []).append(v)
    out = [(law, float(np.mean(rk)), float(np.median(values[law]))) for law, rk in ranks.items()]
    return sorted(out, key=lambda t: t[1])


def _mean_ranks(vals: NDArray[np.float64]) -> list[float]:
    ranks = []
    for v in vals:
        below = np.count_nonzero(vals < v)
        equal = np.count_nonzero(vals == v)
        ranks.append(float(below + (equal + 1) / 2))
    return ranks
