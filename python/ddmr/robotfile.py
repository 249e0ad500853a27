"""Robot files: one differential-drive robot and its two drives, in TOML.

``ddmr run --robot FILE`` and ``ddmr emulate --robot FILE`` read the same
file, so the controller and the emulated drives agree on the robot. A file
has these tables (see ``examples/geared_robot.toml``; every key is checked,
and an unknown one is an error, so a typo cannot pass silently):

- ``[robot]``: ``wheel_radius`` (m), ``wheel_separation`` (m, the full
  distance between the wheels, as ROS's diff_drive_controller and WPILib
  name it; the paper's b is half of it) and ``max_wheel_speed`` (rad/s at
  the wheel; leave it out for no limit);
- ``[drives]``: ``gear_ratio`` (motor turns per wheel turn), ``encoder_cpr``
  (counts per motor turn), ``left`` and ``right`` as ``{ node = N, direction
  = ±1 }`` (−1 for a motor mounted mirrored), and the limits to send to the
  drives, ``vel_limit`` (motor turn/s) and ``current_limit`` (A), each only
  if given: a drive's own configuration is left alone otherwise;
- ``[controller]``: ``rate`` (Hz), ``law`` (a name of :data:`ddmr.laws.LAWS`)
  and that law's parameters;
- ``[emulator]`` (optional): the emulated drives' velocity loop
  (:class:`firmware_sim.drive.DriveConfig`'s fields); without it they follow
  their command at once.

The presets :data:`PRESETS` ship with ddmr (TurtleBot3 Burger and Waffle Pi).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from ddmr._core import Robot
from ddmr.laws import build_law

if sys.version_info >= (3, 11):
    import tomllib
else:  # the same parser, before it joined the standard library
    import tomli as tomllib

__all__ = ["PRESETS", "RobotFile", "WheelDrive", "load", "preset"]

#: Robots that ship with ddmr: name → file in ``ddmr/robots``.
PRESETS = {
    "turtlebot3-burger": "turtlebot3_burger.toml",
    "turtlebot3-waffle-pi": "turtlebot3_waffle_pi.toml",
}

_TABLES = {
    "robot": {"wheel_radius", "wheel_separation", "max_wheel_speed"},
    "drives": {"gear_ratio", "encoder_cpr", "left", "right", "vel_limit", "current_limit"},
    "controller": None,  # rate, law, and the law's own parameters
    "emulator": None,  # DriveConfig's fields, checked there
}
_EMULATOR_KEYS = {
    "vel_gain", "vel_integrator_gain", "current_limit", "torque_constant",
    "rotor_inertia", "wheel_inertia",
}  # fmt: skip


@dataclass(frozen=True)
class WheelDrive:
    """One wheel's drive: its CAN node id and which way its motor turns the wheel."""

    node: int
    direction: int  #: +1, or −1 where the motor is mounted mirrored


@dataclass(frozen=True)
class RobotFile:
    """A robot file, checked."""

    name: str
    robot: Robot
    gear_ratio: float
    encoder_cpr: int
    left: WheelDrive
    right: WheelDrive
    rate: float
    law_name: str
    law_params: dict[str, Any]
    vel_limit: float | None = None  #: motor turn/s, sent only when set
    current_limit: float | None = None  #: A, sent only when set
    emulator: dict[str, float] = field(default_factory=dict)
    source: str = ""

    @property
    def wheel_separation(self) -> float:
        return 2.0 * self.robot.half_track

    def law(self) -> Any:
        """The tracking law the file names, built."""
        return build_law(self.law_name, self.law_params)


class _Checker:
    def __init__(self, source: str):
        self.source = source

    def fail(self, where: str, message: str) -> ValueError:
        return ValueError(f"{self.source}: [{where}] {message}")

    def number(self, where: str, table: dict, key: str, allowed: str, ok, default=None):
        if key not in table:
            if default is not None or allowed.endswith("(optional)"):
                return default
            raise self.fail(where, f"{key} is missing ({allowed})")
        v = table[key]
        if (
            isinstance(v, bool)
            or not isinstance(v, (int, float))
            or not math.isfinite(v)
            or not ok(v)
        ):
            raise self.fail(where, f"{key} must be {allowed}, got {v!r}")
        return float(v)


def _parse(data: dict[str, Any], source: str) -> RobotFile:
    c = _Checker(source)
    unknown = sorted(set(data) - set(_TABLES) - {"name"})
    if unknown:
        raise ValueError(f"{source}: unknown table or key {', '.join(unknown)}")
    name = data.get("name", Path(source).stem)
    if not isinstance(name, str):
        raise ValueError(f"{source}: name must be a string, got {name!r}")
    for table, keys in _TABLES.items():
        t = data.get(table, {})
        if not isinstance(t, dict):
            raise ValueError(f"{source}: {table} must be a table")
        if keys is not None and set(t) - keys:
            extra = ", ".join(sorted(set(t) - keys))
            raise c.fail(table, f"unknown key {extra} (known: {', '.join(sorted(keys))})")

    geo = data.get("robot", {})
    r = c.number("robot", geo, "wheel_radius", "finite and > 0 m", lambda v: v > 0)
    sep = c.number("robot", geo, "wheel_separation", "finite and > 0 m", lambda v: v > 0)
    limit = c.number(
        "robot", geo, "max_wheel_speed", "finite and > 0 rad/s (optional)", lambda v: v > 0
    )
    if r > sep:
        raise c.fail(
            "robot", f"wheel_radius {r} m is larger than wheel_separation {sep} m: "
            "wheel_separation is the full distance between the wheels, not half of it"
        )  # fmt: skip
    robot = Robot(r, sep / 2.0, limit)

    drives = data.get("drives", {})
    gear = c.number("drives", drives, "gear_ratio", "finite and > 0", lambda v: v > 0, 1.0)
    cpr = drives.get("encoder_cpr", 8192)
    if isinstance(cpr, bool) or not isinstance(cpr, int) or not 1 <= cpr <= 1 << 24:
        raise c.fail("drives", f"encoder_cpr must be an integer in 1..={1 << 24}, got {cpr!r}")
    wheels = {}
    for side, node in (("left", 0), ("right", 1)):
        w = drives.get(side, {"node": node, "direction": 1})
        if not isinstance(w, dict) or set(w) - {"node", "direction"}:
            raise c.fail("drives", f"{side} must be {{ node = N, direction = 1 or -1 }}, got {w!r}")
        n, d = w.get("node", node), w.get("direction", 1)
        if isinstance(n, bool) or not isinstance(n, int) or not 0 <= n <= 63:
            raise c.fail("drives", f"{side}.node must be an integer in 0..=63, got {n!r}")
        if d not in (1, -1) or isinstance(d, bool):
            raise c.fail("drives", f"{side}.direction must be 1 or -1, got {d!r}")
        wheels[side] = WheelDrive(n, d)
    if wheels["left"].node == wheels["right"].node:
        raise c.fail(
            "drives", f"left.node and right.node must differ, both are {wheels['left'].node}"
        )
    vel_limit = c.number(
        "drives", drives, "vel_limit", "finite and > 0 turn/s (optional)", lambda v: v > 0
    )
    current_limit = c.number(
        "drives", drives, "current_limit", "finite and > 0 A (optional)", lambda v: v > 0
    )

    ctl = dict(data.get("controller", {}))
    rate = c.number("controller", ctl, "rate", "in [1, 1000] Hz", lambda v: 1 <= v <= 1000, 100.0)
    ctl.pop("rate", None)
    law_name = ctl.pop("law", "scheduled")
    if not isinstance(law_name, str):
        raise c.fail("controller", f"law must be a name, got {law_name!r}")
    try:
        build_law(law_name, ctl)
    except (TypeError, ValueError) as e:
        raise c.fail("controller", str(e)) from None

    emu = data.get("emulator", {})
    if set(emu) - _EMULATOR_KEYS:
        extra = ", ".join(sorted(set(emu) - _EMULATOR_KEYS))
        raise c.fail(
            "emulator", f"unknown key {extra} (known: {', '.join(sorted(_EMULATOR_KEYS))})"
        )
    for k, v in emu.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
            raise c.fail("emulator", f"{k} must be a finite number >= 0, got {v!r}")

    return RobotFile(
        name=name,
        robot=robot,
        gear_ratio=gear,
        encoder_cpr=cpr,
        left=wheels["left"],
        right=wheels["right"],
        rate=rate,
        law_name=law_name.replace("_", "-"),
        law_params=ctl,
        vel_limit=vel_limit,
        current_limit=current_limit,
        emulator={k: float(v) for k, v in emu.items()},
        source=source,
    )


def load(path: str | Path) -> RobotFile:
    """The robot file at ``path`` (or a preset's name); a ValueError says what is wrong."""
    if str(path) in PRESETS:
        return preset(str(path))
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as e:
        raise ValueError(f"cannot read robot file {str(p)!r}: {e.strerror or e}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{p.name}: not valid TOML: {e}") from None
    return _parse(data, p.name)


def preset(name: str) -> RobotFile:
    """A robot that ships with ddmr (:data:`PRESETS`)."""
    key = name.replace("_", "-")
    if key not in PRESETS:
        raise ValueError(f"robot preset must be one of {', '.join(PRESETS)}, got {name!r}")
    text = resources.files("ddmr.robots").joinpath(PRESETS[key]).read_text(encoding="utf-8")
    return _parse(tomllib.loads(text), key)
