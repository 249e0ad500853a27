"""Opening the CAN bus: SocketCAN for real (and vcan) buses, python-can's
``virtual`` bus for in-process runs and tests."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import can

__all__ = [
    "INTERFACES",
    "START",
    "BusOpenError",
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
