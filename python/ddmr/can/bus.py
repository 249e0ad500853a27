"""Opening the CAN bus: SocketCAN for real (and vcan) buses, python-can's
``virtual`` bus for in-process runs and tests."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import can

__all__ = [
    "INTERFACES",
    "START",
    "BusOpenError",
    "add_bus_arguments",
    "add_robot_arguments",
    "open_bus",
]

#: The robot's default start pose (m, m, rad), shared by ``ddmr run`` and
#: ``ddmr emulate`` so that the two agree without arguments.
START = (1.1, 0.8, 0.0)

#: python-can interfaces ddmr supports.
INTERFACES = ("socketcan", "virtual")


class BusOpenError(OSError):
    """The bus could not be opened (no such interface, no CAN in this kernel)."""


def open_bus(interface: str, channel: str, trace: Path | None = None, **kwargs: Any) -> can.BusABC:
    """A python-can bus; classic CAN with 11-bit ids is all CAN Simple needs.

    With ``trace``, every frame sent and received is also written there
    (:class:`ddmr.can.trace.TracedBus`).
    """
    import can

    if trace is not None:
        from ddmr.can.trace import check_trace_path

        check_trace_path(trace)
    if interface not in INTERFACES:
        raise ValueError(f"interface must be one of {', '.join(INTERFACES)}, got {interface!r}")
    if not channel:
        raise ValueError("channel must be a non-empty name (e.g. can0, vcan0)")
    try:
        bus = can.Bus(interface=interface, channel=channel, **kwargs)
    except (OSError, can.CanError) as e:
        hint = ""
        if interface == "socketcan":
            hint = (
                f" (is {channel} up? for a virtual bus: modprobe vcan; "
                f"ip link add dev {channel} type vcan; ip link set up {channel})"
            )
        raise BusOpenError(f"cannot open {interface} bus {channel!r}: {e}{hint}") from e
    if trace is None:
        return bus
    from ddmr.can.trace import TracedBus

    try:
        return TracedBus(bus, trace, channel)
    except (OSError, ValueError):
        bus.shutdown()
        raise


def add_bus_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--interface",
        choices=INTERFACES,
        default="socketcan",
        help="python-can interface (socketcan)",
    )
    p.add_argument("--channel", default="can0", help="bus name, e.g. can0 or vcan0 (can0)")
    from ddmr.cli import output_file

    p.add_argument(
        "--trace",
        type=output_file,
        metavar="FILE",
        help="write every frame sent and received to FILE: .log (candump), .asc, .blf or .trc",
    )


def add_robot_arguments(
    p: argparse.ArgumentParser,
    start_help: str,
    default: tuple[float, float, float] | None = START,
) -> None:
    """The wheels' node ids and the start pose: both commands must agree on them.

    The node ids override the robot file's (:mod:`ddmr.can.robot_args`)."""
    p.add_argument(
        "--left-node", type=int, default=None, help="node id of the left wheel (the robot file's)"
    )
    p.add_argument(
        "--right-node", type=int, default=None, help="node id of the right wheel (the robot file's)"
    )
    p.add_argument(
        "--start",
        type=float,
        nargs=3,
        metavar=("X", "Y", "THETA"),
        default=default,
        help=f"{start_help} (m, m, rad)" + ("" if default is None else "; default %(default)s"),
    )
