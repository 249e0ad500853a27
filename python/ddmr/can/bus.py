"""Opening the CAN bus: any interface python-can has (SocketCAN for real and
vcan buses, a USB adapter, python-can's ``virtual`` bus for in-process runs
and tests), chosen as python-can's own tools choose it."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import can

__all__ = [
    "DEFAULT_CHANNEL",
    "START",
    "VIRTUAL_IS_ONE_PROCESS",
    "BusOpenError",
    "bus_config",
    "interfaces",
    "open_bus",
]

#: The robot's default start pose (m, m, rad), shared by ``ddmr run`` and
#: ``ddmr emulate`` so that the two agree without arguments.
START = (1.1, 0.8, 0.0)


def interfaces() -> list[str]:
    """Every interface name python-can knows here (its own and its plugins'),
    as python-can's ``can.logger`` offers them: ddmr speaks CAN Simple over
    any of them (pcan, kvaser, slcan, gs_usb, vector, socketcand,
    udp_multicast, virtual, ...)."""
    import can

    return sorted(can.interfaces.VALID_INTERFACES)


#: The channel an interface gets when neither the command line nor
#: python-can's configuration names one (SocketCAN's first bus; for the
#: virtual bus, any name both ends agree on).
DEFAULT_CHANNEL = {"socketcan": "can0", "virtual": "can0"}

#: What a virtual bus cannot do, said where it matters.
VIRTUAL_IS_ONE_PROCESS = (
    "python-can's virtual bus lives inside one process, so a ddmr emulate in another "
    "terminal cannot be heard: use --emulate (the emulator in this process), "
    "--interface udp_multicast (both processes on one host), or a vcan bus"
)


class BusOpenError(OSError):
    """The bus could not be opened (no such interface, no CAN in this kernel)."""


def bus_config(
    interface: str | None, channel: str | None = None, bitrate: int | None = None
) -> dict[str, Any]:
    """The bus to open, as python-can resolves it: what is given here first,
    then python-can's own configuration (its config file, ``CAN_INTERFACE``,
    ``CAN_CHANNEL``, ``CAN_BITRATE``), as python-can's own tools do; with no
    interface anywhere, SocketCAN."""
    import can

    given = {"interface": interface, "channel": channel, "bitrate": bitrate}
    config = {k: v for k, v in given.items() if v is not None}
    if interface is not None and interface not in can.interfaces.VALID_INTERFACES:
        raise ValueError(
            f"interface must be one of python-can's: {', '.join(interfaces())}, got {interface!r}"
        )
    if bitrate is not None and not (isinstance(bitrate, int) and 0 < bitrate <= 8_000_000):
        raise ValueError(f"bitrate must be an integer in 1..=8000000 bit/s, got {bitrate!r}")
    try:
        resolved = dict(can.util.load_config(config=config))
    except can.CanInterfaceNotImplementedError as e:
        # No interface anywhere (python-can names it "None"): SocketCAN, as
        # before python-can's configuration was read. One its configuration
        # names but does not have is the user's mistake, said as such.
        if interface is not None or '"None"' not in str(e):
            raise ValueError(
                f"python-can's configuration (CAN_INTERFACE or its config file): {e}"
            ) from None
        resolved = dict(can.util.load_config(config={**config, "interface": "socketcan"}))
    if resolved.get("channel") in (None, ""):
        default = DEFAULT_CHANNEL.get(resolved["interface"])
        if default is not None:
            resolved["channel"] = default
        elif channel == "":
            raise ValueError("channel must be a non-empty name (e.g. can0, vcan0)")
    return resolved


def open_bus(
    interface: str | None,
    channel: str | None = None,
    trace: Path | None = None,
    *,
    bitrate: int | None = None,
    overwrite: bool = False,
    **kwargs: Any,
) -> can.BusABC:
    """A python-can bus (:func:`bus_config` says which); classic CAN with
    11-bit ids is all CAN Simple needs.

    With ``trace``, every frame sent and received is also written there
    (:class:`ddmr.can.trace.TracedBus`); an existing file only with ``overwrite``.
    """
    import can

    if trace is not None:
        from ddmr.can.trace import check_trace_path

        check_trace_path(trace, overwrite=overwrite)
    if channel == "":
        raise ValueError("channel must be a non-empty name (e.g. can0, vcan0)")
    config = bus_config(interface, channel, bitrate)
    name, where = config["interface"], config.get("channel")
    try:
        bus = can.Bus(**config, **kwargs)
    except (OSError, can.CanError, ImportError, ValueError) as e:
        hint = ""
        if name == "socketcan":
            hint = (
                f" (is {where} up? for a virtual bus: modprobe vcan; "
                f"ip link add dev {where} type vcan; ip link set up {where})"
            )
        # One line: some drivers put the vendor library's multi-line report here.
        text = " ".join(str(e).split())
        raise BusOpenError(f"cannot open {name} bus {where!r}: {text}{hint}") from e
    if trace is None:
        return bus
    from ddmr.can.trace import TracedBus

    try:
        return TracedBus(bus, trace, str(where))
    except (OSError, ValueError):
        bus.shutdown()
        raise
