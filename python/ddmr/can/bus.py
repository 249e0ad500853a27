"""Opening the CAN bus: SocketCAN for real (and vcan) buses, python-can's
``virtual`` bus for in-process runs and tests."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import can

__all__ = ["INTERFACES", "BusOpenError", "add_bus_arguments", "open_bus"]

#: python-can interfaces ddmr supports.
INTERFACES = ("socketcan", "virtual")


class BusOpenError(OSError):
    """The bus could not be opened (no such interface, no CAN in this kernel)."""


def open_bus(interface: str, channel: str, **kwargs: object) -> can.BusABC:
    """A python-can bus; classic CAN with 11-bit ids is all CAN Simple needs."""
    import can

    if interface not in INTERFACES:
        raise ValueError(f"interface must be one of {', '.join(INTERFACES)}, got {interface!r}")
    if not channel:
        raise ValueError("channel must be a non-empty name (e.g. can0, vcan0)")
    try:
        return can.Bus(interface=interface, channel=channel, **kwargs)
    except (OSError, can.CanError) as e:
        hint = ""
        if interface == "socketcan":
            hint = (
                f" (is {channel} up? for a virtual bus: modprobe vcan; "
                f"ip link add dev {channel} type vcan; ip link set up {channel})"
            )
        raise BusOpenError(f"cannot open {interface} bus {channel!r}: {e}{hint}") from e


def add_bus_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--interface",
        choices=INTERFACES,
        default="socketcan",
        help="python-can interface (socketcan)",
    )
    p.add_argument("--channel", default="can0", help="bus name, e.g. can0 or vcan0 (can0)")
