"""The words of ``ddmr compare``'s report, generated from what it compares.

Every figure in the setup text is read from the definitions in
:mod:`ddmr.experiments.compare` (references, contenders, conditions,
offsets) and from the registries' prose (:func:`ddmr.laws.describe`,
:func:`ddmr.trajectories.describe`), so a changed gain or reference cannot
leave the text behind. Peak speeds and wheel speeds are computed by the
core from the reference itself.
"""

from __future__ import annotations

import re
import textwrap

import numpy as np

from ddmr import laws, trajectories
from ddmr._core import Robot, Trajectory
from ddmr._prose import number
from ddmr.experiments import compare as cmp
from ddmr.primitives import body_to_wheels

#: Samples over one period of a reference, for its peak speeds.
PEAK_SAMPLES = 20_001


def _series(items: list[str]) -> str:
    """``a; b; and c``: a list of phrases that hold commas themselves."""
    return items[0] if len(items) == 1 else "; ".join(items[:-1]) + "; and " + items[-1]


def _peaks(ref: Trajectory, robot: Robot) -> tuple[float, float]:
    """Peak |v_r| (m/s) and peak wheel speed of ``robot`` (rad/s) over one period of ``ref``."""
    period = float(ref.params.get("period", 0.0)) or 2 * np.pi * float(ref.params["radius"]) / abs(
        float(ref.params["speed"])
    )
    rows = ref.sample(np.linspace(0.0, period, PEAK_SAMPLES))
    wheels = body_to_wheels(robot, rows[:, 3:5])
    return float(np.max(np.abs(rows[:, 3]))), float(np.max(np.abs(wheels)))


def _wheel_limit(robot: Robot) -> float:
    """The robot's wheel-speed limit (rad/s); the comparison's robot has one."""
    limit = robot.max_wheel_speed
    if limit is None:
        raise ValueError("the comparison's robot must have a wheel-speed limit")
    return limit


def reference_text(
    ref: Trajectory, robot: Robot = cmp.BURGER, name: str = "a TurtleBot3 Burger"
) -> str:
    """What ``ref`` is, its peak speed and how close it takes ``robot``'s
    wheels (``name``, as a phrase) to their limit."""
    v, wheel = _peaks(ref, robot)
    share = wheel / _wheel_limit(robot)
    return (
        f"{trajectories.describe(ref)}: peak {v:.2g} m/s, wheels at {share * 100:.0f} % of "
        f"{name}'s limit"
    )


def contender_text(c: laws.Contender, ref: Trajectory) -> str:
    """The words for a contender: its own, or its law's parameters'."""
    return c.how or laws.describe(c.build(ref))


def condition_text(cond: cmp.Condition, robot: Robot = cmp.BURGER, label: str = "Burger") -> str:
    """What a condition changes, from its fields (for ``robot``, called ``label``)."""
    if not cond.limits:
        return "no wheel limit"
    parts = [f"the {label}'s wheel limit ({number(round(_wheel_limit(robot), 2))} rad/s)"]
    if cond.radius_scale != 1.0:
        parts.append(
            f"with wheels {number(round((cond.radius_scale - 1) * 100, 6))} % larger than the "
            "controller assumes (feedback of the true pose)"
        )
    if cond.encoders is not None:
        e = cond.encoders
        parts.append(
            f"with the loop closed through the wheel encoders ({number(e.cpr)} counts a turn, "
            f"{number(e.noise_counts)} counts of Gaussian noise a reading, seeded) and the "
            "core's odometry instead of the true pose"
        )
    return " ".join(parts)


#: Spaces a line must not break at: around "=", before a unit, in "1 … n".
_KEEP = re.compile(r"(?<=\S) (?==)|(?<==) |(?<=\d) (?=(?:m/s|rad/s|mrad|mm|m|s)\b|%|…)|(?<=…) ")


def _bullet(text: str) -> str:
    """A markdown bullet wrapped at 76 columns, never between a number and its unit."""
    glued = _KEEP.sub("\u00a0", text)
    wrapped = textwrap.fill(
        glued, 76, initial_indent="- ", subsequent_indent="  ", break_on_hyphens=False
    )
    return wrapped.replace("\u00a0", " ")


def setup_markdown(
    robot: Robot = cmp.BURGER, label: str = "Burger", name: str = "a TurtleBot3 Burger"
) -> str:
    """The report's setup section (for ``robot``: ``label`` in the conditions'
    names, ``name`` as a phrase)."""
    refs = cmp.references()
    first = next(iter(refs.values()))
    offsets = ", ".join(number(o) for o in cmp.OFFSETS)
    floor = cmp.SETTLE_FLOOR
    bullets = [
        "References: " + _series([reference_text(r, robot, name) for r in refs.values()]) + ".",
        "Laws: " + _series([contender_text(c, first) for c in cmp.CONTENDERS]) + ".",
        "Conditions: "
        + _series([condition_text(c, robot, label) for c in cmp.CONDITIONS])
        + ". Every metric compares the true pose with the reference.",
        f"Initial offsets from the reference's start, in its frame (along, left, "
        f"heading): {offsets}.",
        f"Settling time: entry for good into max({number(cmp.SETTLE_FRAC * 100)} % of the "
        f"error's peak, {number(floor * 1e3)} mm) ({number(floor * 1e3)} mrad for the heading).",
        "Rankings: within each (reference, condition, offset) the laws are ranked "
        "1 … n; the number is the mean rank over all of them (lower is better).",
    ]
    return "\n".join(["## Setup", "", *(_bullet(b) for b in bullets)])
