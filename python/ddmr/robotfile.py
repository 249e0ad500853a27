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
  drives, ``vel_limit`` (motor turn/s) and ``current_limit`` (A), both or
  neither (one Set_Limits frame carries both): without them a drive's own
  configuration is left alone;
- ``[controller]``: ``rate`` (Hz), ``law`` (a name of :data:`ddmr.laws.LAWS`)
  and that law's parameters, and ``max_start_error`` (m, optional): how far
  from the path's first position ``ddmr run`` may find the robot at start-up;

- ``[emulator]`` (optional): the emulated drives' velocity loop
  (:class:`firmware_sim.drive.DriveConfig`'s fields); without it they follow
  their command at once.

The presets :data:`PRESETS` ship with ddmr (TurtleBot3 Burger and Waffle Pi).
Command-line flags override single keys (:func:`load`'s ``overrides``); a
wrong flag value is reported under the flag's name, not the file's. The
format, key by key, is in ``docs/robots.md``.
"""

from __future__ import annotations

import math
import os
import stat
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from ddmr._core import Robot
from ddmr.laws import build_law

__all__ = ["DEFAULT", "PRESETS", "RobotFile", "WheelDrive", "load", "preset"]

#: Robots that ship with ddmr: name → file in ``ddmr/robots``.
PRESETS = {
    "turtlebot3-burger": "turtlebot3_burger.toml",
    "turtlebot3-waffle-pi": "turtlebot3_waffle_pi.toml",
}

#: The robot ``ddmr run`` and ``ddmr emulate`` drive without ``--robot``.
DEFAULT = "turtlebot3-burger"

#: Keys set from outside the file: dotted key (``"robot.wheel_radius"``,
#: ``"drives.left.node"``) → (the name to report it under, its value).
Overrides = Mapping[str, tuple[str, object]]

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
_MAY_BE_ZERO = {"vel_integrator_gain", "wheel_inertia"}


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
    vel_limit: float | None = None  #: motor rev/s, sent only when set (with current_limit)
    current_limit: float | None = None  #: A, sent only when set (with vel_limit)
    emulator: dict[str, float] = field(default_factory=dict)
    source: str = ""
    #: m: ``ddmr run`` refuses a start farther than this from the path's
    #: first position (None: :class:`~ddmr.can.runner.RunConfig`'s default)
    max_start_error: float | None = None

    @property
    def wheel_separation(self) -> float:
        return 2.0 * self.robot.half_track

    @property
    def directions(self) -> tuple[int, int]:
        """(right, left), the paper's wheel order."""
        return self.right.direction, self.left.direction

    def motor_speed_limit(self) -> float | None:
        """The motors' top speed (turn/s) the wheel limit implies through the gearbox."""
        w = self.robot.max_wheel_speed
        return None if w is None else w / math.tau * self.gear_ratio

    def law(self) -> Any:
        """The tracking law the file names, built for the file's loop rate."""
        return build_law(self.law_name, self.law_params, 1.0 / self.rate)

    def describe(self) -> list[str]:
        """What the file resolved to, a line each, limits at the wheel and at
        the motor in both units (``ddmr check`` prints it)."""
        r = self.robot
        tau = math.tau

        def speeds(wheel_rad_s: float) -> str:
            motor = wheel_rad_s / tau * self.gear_ratio
            return (
                f"{wheel_rad_s:.4g} rad/s at the wheel ({wheel_rad_s * r.wheel_radius:.4g} m/s), "
                f"{motor:.4g} rev/s at the motor ({motor * tau:.4g} rad/s)"
            )

        w = r.max_wheel_speed
        lines = [
            f"{self.name} ({self.source})",
            f"wheels: radius {r.wheel_radius:g} m, separation {self.wheel_separation:g} m",
            "wheel limit: " + ("none" if w is None else speeds(w)),
            f"gear: {self.gear_ratio:g} motor turns per wheel turn; encoders {self.encoder_cpr} "
            "counts per motor turn",
            f"left: node {self.left.node}, direction {self.left.direction:+d}; "
            f"right: node {self.right.node}, direction {self.right.direction:+d}",
        ]
        if self.vel_limit is None:
            lines.append("drive limits: not sent (the drives keep their own)")
        else:
            wheel = self.vel_limit / self.gear_ratio * tau
            lines.append(
                f"drive limits: vel_limit {self.vel_limit:g} rev/s at the motor "
                f"({wheel:.4g} rad/s at the wheel), current_limit {self.current_limit:g} A"
            )
        params = ", ".join(f"{k} = {v!r}" for k, v in self.law_params.items())
        lines.append(
            f"controller: {self.rate:g} Hz, law {self.law_name}"
            + (f" ({params})" if params else "")
            + f": {self.law()!r}"
        )
        if self.max_start_error is not None:
            lines.append(f"max_start_error: {self.max_start_error:g} m")
        if self.emulator:
            lines.append(
                "emulator: " + ", ".join(f"{k} = {v:g}" for k, v in sorted(self.emulator.items()))
            )
        return lines


class _Checker:
    def __init__(self, source: str, labels: Mapping[str, str]):
        self.source = source
        self.labels = labels  # dotted key -> flag name, for the overridden keys

    def fail(self, where: str, message: str, key: str = "") -> ValueError:
        """``message`` about ``key`` of table ``where``: under its flag's name if
        a flag set it (the message then starts with the flag), else the file's."""
        label = self.labels.get(f"{where}.{key}") if key else None
        if label is not None:
            return ValueError(f"{label}{message[len(key) :]}")
        return ValueError(f"{self.source}: [{where}] {message}")

    def number(
        self,
        where: str,
        table: dict[str, Any],
        key: str,
        allowed: str,
        ok: Callable[[float], bool],
        default: float | None = None,
    ) -> float | None:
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
            allowed = allowed.removesuffix(" (optional)")
            raise self.fail(where, f"{key} must be {allowed}, got {v!r}", key)
        return float(v)

    def required(
        self, where: str, table: dict[str, Any], key: str, allowed: str, ok: Callable[[float], bool]
    ) -> float:
        v = self.number(where, table, key, allowed, ok)
        assert v is not None  # number() raises for a missing required key
        return v


def _apply(data: dict[str, Any], overrides: Overrides) -> dict[str, Any]:
    """``data`` with the overridden keys set (tables copied, ``data`` untouched)."""
    out = {k: dict(v) if isinstance(v, dict) else v for k, v in data.items()}
    for dotted, (_, value) in overrides.items():
        *path, key = dotted.split(".")
        t = out
        for part in path:
            inner = t.get(part)
            t[part] = dict(inner) if isinstance(inner, dict) else {}
            t = t[part]
        t[key] = value
    return out


def _parse(data: dict[str, Any], source: str, overrides: Overrides | None = None) -> RobotFile:
    overrides = overrides or {}
    data = _apply(data, overrides)
    c = _Checker(source, {k: label for k, (label, _) in overrides.items()})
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
    r = c.required("robot", geo, "wheel_radius", "finite and > 0 m", lambda v: v > 0)
    sep = c.required("robot", geo, "wheel_separation", "finite and > 0 m", lambda v: v > 0)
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
    gear = (
        c.required("drives", drives, "gear_ratio", "finite and > 0", lambda v: v > 0)
        if ("gear_ratio" in drives)
        else 1.0
    )
    cpr = drives.get("encoder_cpr", 8192)
    if isinstance(cpr, bool) or not isinstance(cpr, int) or not 1 <= cpr <= 1 << 24:
        raise c.fail(
            "drives", f"encoder_cpr must be an integer in 1..={1 << 24}, got {cpr!r}", "encoder_cpr"
        )
    wheels: dict[str, WheelDrive] = {}
    for side, node in (("left", 0), ("right", 1)):
        w = drives.get(side, {"node": node, "direction": 1})
        if not isinstance(w, dict) or set(w) - {"node", "direction"}:
            raise c.fail("drives", f"{side} must be {{ node = N, direction = 1 or -1 }}, got {w!r}")
        n, d = w.get("node", node), w.get("direction", 1)
        if isinstance(n, bool) or not isinstance(n, int) or not 0 <= n <= 63:
            raise c.fail(
                "drives", f"{side}.node must be an integer in 0..=63, got {n!r}", f"{side}.node"
            )
        if isinstance(d, bool) or not isinstance(d, int) or d not in (1, -1):  # not -1.0
            raise c.fail(
                "drives", f"{side}.direction must be 1 or -1, got {d!r}", f"{side}.direction"
            )
        wheels[side] = WheelDrive(n, d)
    if wheels["left"].node == wheels["right"].node:
        n = wheels["left"].node
        if {"drives.left.node", "drives.right.node"} & set(c.labels):
            raise ValueError(f"right_node must be different from left_node, both are {n}")
        raise c.fail("drives", f"left.node and right.node must differ, both are {n}")
    vel_limit = c.number(
        "drives", drives, "vel_limit", "finite and > 0 rev/s (optional)", lambda v: v > 0
    )
    current_limit = c.number(
        "drives", drives, "current_limit", "finite and > 0 A (optional)", lambda v: v > 0
    )
    if (vel_limit is None) != (current_limit is None):
        given, missing = (
            ("vel_limit", "current_limit")
            if current_limit is None
            else ("current_limit", "vel_limit")
        )
        raise c.fail(
            "drives",
            f"{given} needs {missing} too: both go to the drives in one Set_Limits "
            "frame (give both, or neither to keep the drives' own)",
            given,
        )

    if vel_limit is not None and limit is not None:
        motor_top = limit / math.tau * gear  # rev/s at the motor
        if motor_top > vel_limit:
            raise c.fail(
                "drives",
                f"vel_limit {vel_limit:g} rev/s at the motor is below what max_wheel_speed "
                f"needs: {limit:g} rad/s at the wheel is {motor_top:.4g} rev/s at the motor "
                f"through gear_ratio {gear:g} (vel_limit allows {vel_limit / gear * math.tau:.4g} "
                "rad/s at the wheel); the drives would refuse the controller's fastest "
                "commands: raise vel_limit or lower max_wheel_speed",
                "vel_limit",
            )
    ctl = dict(data.get("controller", {}))
    rate = (
        c.required("controller", ctl, "rate", "in [1, 1000] Hz", lambda v: 1 <= v <= 1000)
        if ("rate" in ctl)
        else 100.0
    )
    ctl.pop("rate", None)
    max_start_error = c.number(
        "controller", ctl, "max_start_error", "finite and > 0 m (optional)", lambda v: v > 0
    )
    ctl.pop("max_start_error", None)
    law_name = ctl.pop("law", "scheduled")
    if not isinstance(law_name, str):
        raise c.fail("controller", f"law must be a name, got {law_name!r}")
    try:
        build_law(law_name, ctl, 1.0 / rate)
    except (TypeError, ValueError) as e:
        raise c.fail("controller", str(e)) from None

    emu = data.get("emulator", {})
    if set(emu) - _EMULATOR_KEYS:
        extra = ", ".join(sorted(set(emu) - _EMULATOR_KEYS))
        raise c.fail(
            "emulator", f"unknown key {extra} (known: {', '.join(sorted(_EMULATOR_KEYS))})"
        )
    for k, v in emu.items():
        # DriveConfig's own bounds, checked here too so that a bad table is
        # refused when the file loads, before any bus is open.
        low = ">= 0" if k in _MAY_BE_ZERO else "> 0"
        if (
            isinstance(v, bool)
            or not isinstance(v, (int, float))
            or not math.isfinite(v)
            or not (v >= 0 if k in _MAY_BE_ZERO else v > 0)
        ):
            raise c.fail("emulator", f"{k} must be finite and {low}, got {v!r}", k)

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
        max_start_error=max_start_error,
    )


#: The largest robot file read (bytes). The shipped ones are under 2 KiB; the
#: bound keeps ``--robot /dev/zero`` or a mistyped multi-gigabyte path from
#: being read into memory at all.
MAX_FILE_BYTES = 1 << 20


def _read(p: Path) -> str:
    """The text of robot file ``p``, refused before reading unless it is a
    regular file of at most :data:`MAX_FILE_BYTES`: a FIFO without a writer
    would block forever, a device (``/dev/zero``) never ends. Opened
    non-blocking and checked with ``fstat`` on the opened file, so that what
    is checked is what is read."""
    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as e:
        raise ValueError(f"cannot read robot file {str(p)!r}: {e.strerror or e}") from None
    with os.fdopen(fd, "rb") as f:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise ValueError(f"robot file {str(p)!r} is not a regular file")
        if st.st_size > MAX_FILE_BYTES:
            raise ValueError(
                f"robot file {str(p)!r} must be at most {MAX_FILE_BYTES} bytes, got {st.st_size}"
            )
        try:
            raw = f.read(MAX_FILE_BYTES + 1)
        except OSError as e:
            raise ValueError(f"cannot read robot file {str(p)!r}: {e.strerror or e}") from None
    if len(raw) > MAX_FILE_BYTES:  # grew since fstat
        raise ValueError(f"robot file {str(p)!r} must be at most {MAX_FILE_BYTES} bytes")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ValueError(f"{p.name}: not UTF-8 text ({e.reason} at byte {e.start})") from None


def _toml(text: str, source: str) -> dict[str, Any]:
    """``text`` parsed; every way tomllib fails is one line. Nesting deep
    enough to exhaust Python's stack (``a = [[[[...]]]]``) raises
    ``RecursionError`` in the parser, not ``TOMLDecodeError``."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{source}: not valid TOML: {e}") from None
    except ValueError as e:  # int() refusing more than sys.get_int_max_str_digits()
        raise ValueError(f"{source}: not a robot file: {e}") from None
    except RecursionError:
        raise ValueError(f"{source}: not a robot file: arrays or tables nested too deep") from None
    _check_numbers(data, source)
    return data


def _check_numbers(data: dict[str, Any], source: str) -> None:
    """Refuses an integer no float can hold (``wheel_radius = 1`` and 400
    zeros; TOML's integers are unbounded), naming its dotted key: every
    check after this one may then take any number as a float. A loop, not
    recursion: whatever nesting the parser accepted is walked."""
    todo: list[tuple[str, object]] = [(str(k), v) for k, v in data.items()]
    while todo:
        key, value = todo.pop()
        if isinstance(value, dict):
            todo += [(f"{key}.{k}", v) for k, v in value.items()]
        elif isinstance(value, list):
            todo += [(f"{key}[{i}]", v) for i, v in enumerate(value)]
        elif isinstance(value, int) and not isinstance(value, bool):
            try:
                float(value)
            except OverflowError:
                raise ValueError(
                    f"{source}: {key} must be a number a float can hold (|x| < 1.8e308), "
                    f"got an integer of {value.bit_length()} bits"
                ) from None


def load(path: str | Path, overrides: Overrides | None = None) -> RobotFile:
    """The robot file at ``path`` (or a preset's name), with ``overrides`` set
    over its keys; a ValueError says what is wrong, in one line."""
    if str(path).replace("_", "-") in PRESETS:
        return preset(str(path), overrides)
    p = Path(path)
    if not p.suffix and not p.exists():  # meant as a preset's name
        return preset(str(path), overrides)
    return _parse(_toml(_read(p), p.name), p.name, overrides)


def preset(name: str, overrides: Overrides | None = None) -> RobotFile:
    """A robot that ships with ddmr (:data:`PRESETS`)."""
    key = name.replace("_", "-")
    if key not in PRESETS:
        raise ValueError(f"robot preset must be one of {', '.join(PRESETS)}, got {name!r}")
    text = resources.files("ddmr.robots").joinpath(PRESETS[key]).read_text(encoding="utf-8")
    return _parse(_toml(text, key), key, overrides)
