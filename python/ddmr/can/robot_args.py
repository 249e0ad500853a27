"""The robot on the command line: ``--robot FILE|PRESET`` and the flags over it.

``ddmr run`` and ``ddmr emulate`` take the same robot, so that the
controller and the emulated drives agree on it: one robot file
(:mod:`ddmr.robotfile`; without ``--robot``, the TurtleBot3 Burger preset)
and the flags below, each of which overrides one key of the file. Every
value goes through the robot file's own checks; a wrong flag is reported
under its argument's name (``wheel_radius must be finite and > 0 m, got 0.0``).
"""

from __future__ import annotations

import argparse

from ddmr.robotfile import DEFAULT, PRESETS, RobotFile, load

__all__ = ["add_dynamics_argument", "add_robot_file_arguments", "load_robot"]

#: flag's dest → the robot file's dotted key it overrides.
_KEYS = {
    "wheel_radius": "robot.wheel_radius",
    "wheel_separation": "robot.wheel_separation",
    "max_wheel_speed": "robot.max_wheel_speed",
    "gear_ratio": "drives.gear_ratio",
    "left_direction": "drives.left.direction",
    "right_direction": "drives.right.direction",
    "left_node": "drives.left.node",
    "right_node": "drives.right.node",
}
#: ``ddmr run`` only: the emulator has no loop rate, and its drives' limits
#: are their own configuration, not something sent (``ddmr emulate --vel-limit``).
_RUN_KEYS = {
    "rate": "controller.rate",
    "vel_limit": "drives.vel_limit",
    "current_limit": "drives.current_limit",
    "max_start_error": "controller.max_start_error",
}


def _direction(text: str) -> int:
    if text.strip() in ("1", "+1"):
        return 1
    if text.strip() == "-1":
        return -1
    raise argparse.ArgumentTypeError(f"must be 1 or -1, got {text!r}")


def add_robot_file_arguments(p: argparse.ArgumentParser) -> None:
    """``--robot`` and the geometry and drive flags both commands share."""
    g = p.add_argument_group("robot (flags override the robot file; see docs/robots.md)")
    g.add_argument(
        "--robot",
        metavar="FILE|PRESET",
        default=None,
        help=f"a robot file (.toml) or a preset: {', '.join(PRESETS)} (default {DEFAULT})",
    )
    g.add_argument("--wheel-radius", type=float, default=None, help="m")
    g.add_argument(
        "--wheel-separation",
        type=float,
        default=None,
        help="m, the full distance between the wheels (the paper's b is half of it)",
    )
    g.add_argument("--max-wheel-speed", type=float, default=None, help="rad/s at the wheel")
    g.add_argument("--gear-ratio", type=float, default=None, help="motor turns per wheel turn")
    for side in ("left", "right"):
        g.add_argument(
            f"--{side}-direction",
            type=_direction,
            default=None,
            metavar="{1,-1}",
            help=f"-1 if the {side} motor is mounted mirrored (a positive turn drives it back)",
        )


def add_dynamics_argument(p: argparse.ArgumentParser) -> None:
    """Whether the emulated drives run ODrive's velocity loop (firmware_sim.drive)."""
    p.add_argument(
        "--drive-dynamics",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="emulated drives with ODrive's velocity loop, torque limit and inertia "
        "(default: on if the robot file has an [emulator] table)",
    )


def load_robot(args: argparse.Namespace, run: bool = False) -> RobotFile:
    """The robot ``args`` name, with every flag given set over the file's keys.

    ``run``: also ``--rate``, ``--vel-limit`` and ``--current-limit``, which
    ``ddmr run`` sends or uses and the emulator configures for itself.
    """
    keys = {**_KEYS, **(_RUN_KEYS if run else {})}
    overrides: dict[str, tuple[str, object]] = {
        key: (dest, getattr(args, dest))
        for dest, key in keys.items()
        if getattr(args, dest, None) is not None
    }
    return load(args.robot if args.robot is not None else DEFAULT, overrides)
