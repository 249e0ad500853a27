"""Options ``ddmr run`` and ``ddmr emulate`` share: the bus, the robot, the priority.

The two commands take the same robot so that the controller and the
emulated drives agree on it: one robot file (:mod:`ddmr.robotfile`; without
``--robot``, the TurtleBot3 Burger preset) and the flags below, each of
which overrides one key of the file. Every value goes through the robot
file's own checks; a wrong flag is reported under its argument's name
(``wheel_radius must be finite and > 0 m, got 0.0``).
"""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

from ddmr.commands.flags import output_file, positive_int

if TYPE_CHECKING:
    import can

    from ddmr.robotfile import RobotFile

__all__ = [
    "add_bus_options",
    "add_dynamics_option",
    "add_realtime_option",
    "add_robot_options",
    "load_robot",
    "open_command_bus",
    "use_realtime",
]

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


def add_bus_options(p: argparse.ArgumentParser) -> None:
    """``--interface``, ``--channel``, ``--bitrate``, ``--trace``: python-can's
    own choice where they are left out (:func:`ddmr.can.bus.bus_config`)."""
    from ddmr.can import bus

    p.add_argument(
        "--interface",
        choices=bus.interfaces(),
        default=None,
        metavar="NAME",
        help="any python-can interface: " + ", ".join(bus.interfaces()) + " (default: "
        "python-can's configuration, CAN_INTERFACE or its config file, else socketcan). "
        "virtual is one process's bus: "
        "use it with --emulate, or udp_multicast for two processes",
    )
    p.add_argument(
        "--channel",
        default=None,
        help="bus name, e.g. can0, vcan0, PCAN_USBBUS1, /dev/ttyACM0 (default: python-can's "
        "configuration, CAN_CHANNEL, else can0 for socketcan and virtual)",
    )
    p.add_argument(
        "--bitrate",
        type=positive_int,
        default=None,
        metavar="BIT/S",
        help="for interfaces that set the bus's rate, e.g. 500000 (default: python-can's "
        "configuration, CAN_BITRATE; SocketCAN's rate is set with ip link)",
    )
    p.add_argument(
        "--trace",
        type=output_file,
        metavar="FILE",
        help="write every frame sent and received to FILE: .log (candump), .asc, .blf or .trc",
    )


def open_command_bus(args: argparse.Namespace) -> can.BusABC:
    """The bus :func:`add_bus_options` named, traced to ``--trace`` (an
    existing trace replaced only with the command's ``--overwrite``)."""
    from ddmr.can.bus import open_bus

    return open_bus(
        args.interface,
        args.channel,
        trace=args.trace,
        bitrate=args.bitrate,
        overwrite=args.overwrite,
    )


def _direction(text: str) -> int:
    if text.strip() in ("1", "+1"):
        return 1
    if text.strip() == "-1":
        return -1
    raise argparse.ArgumentTypeError(f"must be 1 or -1, got {text!r}")


def add_robot_options(p: argparse.ArgumentParser, run: bool = False) -> None:
    """``--robot`` and the flags over its keys both commands share; with
    ``run``, also ``--rate``, ``--vel-limit`` and ``--current-limit``, which
    ``ddmr run`` sends or uses (the emulator configures its own)."""
    from ddmr.robotfile import DEFAULT, PRESETS

    g = p.add_argument_group("robot (flags override the robot file; see docs/robots.md)")
    g.add_argument(
        "--robot",
        metavar="FILE|PRESET",
        default=None,
        help=f"a robot file (.toml) or a preset: {', '.join(PRESETS)} (default: {DEFAULT})",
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
        g.add_argument(
            f"--{side}-node", type=int, default=None, help=f"node id of the {side} wheel"
        )
    if run:
        g.add_argument("--rate", type=float, default=None, help="control loop rate, Hz")
        g.add_argument(
            "--vel-limit",
            type=float,
            default=None,
            help="drives' vel_limit, motor rev/s, sent with --current-limit (else none is sent)",
        )
        g.add_argument(
            "--current-limit",
            type=float,
            default=None,
            help="drives' current limit, A, sent with --vel-limit (else none is sent)",
        )
        from ddmr.can.runner import MAX_START_ERROR

        g.add_argument(
            "--max-start-error",
            type=float,
            default=None,
            metavar="M",
            help="refuse to arm when the start is farther than M m from the path's first "
            f"position (default: {MAX_START_ERROR:g}); a larger M to drive the robot there",
        )


def add_dynamics_option(p: argparse.ArgumentParser) -> None:
    """Whether the emulated drives run the vendor's velocity loop."""
    p.add_argument(
        "--drive-dynamics",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="emulated drives with ODrive's velocity loop, torque limit and inertia "
        "(default: on if the robot file has an [emulator] table)",
    )


def load_robot(args: argparse.Namespace, run: bool = False) -> RobotFile:
    """The robot ``args`` name, with every flag given set over the file's keys."""
    from ddmr.robotfile import DEFAULT, load

    keys = {**_KEYS, **(_RUN_KEYS if run else {})}
    overrides: dict[str, tuple[str, object]] = {
        key: (dest, getattr(args, dest))
        for dest, key in keys.items()
        if getattr(args, dest, None) is not None
    }
    return load(args.robot if args.robot is not None else DEFAULT, overrides)


def add_realtime_option(p: argparse.ArgumentParser) -> None:
    from ddmr.can.realtime import PRIORITY

    p.add_argument(
        "--realtime",
        action="store_true",
        help=f"run under SCHED_FIFO priority {PRIORITY} (needs privilege; "
        "one line and normal priority where not permitted)",
    )


def use_realtime(args: argparse.Namespace, prog: str) -> bool:
    """``--realtime``: asks for the priority; one line on stderr if refused."""
    if not getattr(args, "realtime", False):
        return False
    from ddmr.can.realtime import request_realtime

    why = request_realtime()
    if why is None:
        return True
    print(
        f"{prog}: --realtime: SCHED_FIFO {why}; running at normal priority",
        file=sys.stderr,
        flush=True,
    )
    return False
