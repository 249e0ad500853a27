"""The emulated drives behind one registry: a vendor's axis model, by name.

The :class:`~firmware_sim.emulator.Emulator` owns the bus, the clock, the
robot's physics and the frame faults (drop, delay); what a drive does with a
frame, and what it sends on its own, is the vendor's :class:`EmulatedAxis`,
made by its :class:`EmulatedDriver`. A vendor is one subpackage here
(``firmware_sim.drivers.<vendor>``), found through the one driver registry,
``ddmr.can.drivers``, whose row for the vendor names both its host driver
and this emulated one.
"""

from __future__ import annotations

from typing import Any, Protocol

import can
import numpy as np

from firmware_sim.drive import VelocityLoop

__all__ = ["EmulatedAxis", "EmulatedDriver", "get_emulated"]


class EmulatedAxis(Protocol):
    """One emulated axis as the emulator's tick and frame loop use it (motor turns, turn/s)."""

    node: int
    vel: float  #: the shaft's speed (turn/s)
    pos: float  #: the shaft's position (turns)
    vel_setpoint: float  #: what the velocity loop follows (turn/s)
    current_limit: float  #: A
    loop: VelocityLoop | None  #: the motor's dynamics, or None: the shaft follows the setpoint

    @property
    def armed(self) -> bool: ...

    def command(self, t: float, dt: float) -> None:
        """The tick's state machine (watchdog, setpoint) at sim time ``t``."""
        ...

    def moved(self, vel: float, turns: float, t: float) -> None:
        """The tick's motion, as the core's drive train integrated it."""
        ...

    def on_message(self, decoded: Any, t: float) -> list[can.Message]:
        """Applies a frame read by :meth:`EmulatedDriver.route`; the replies to send."""
        ...

    def heartbeat(self) -> can.Message:
        """The cyclic status frame."""
        ...

    def encoder_estimates(self) -> can.Message:
        """The cyclic encoder frame."""
        ...

    def log_state(self) -> tuple[int, int]:
        """(state, error bits), for the ground-truth log."""
        ...


class EmulatedDriver(Protocol):
    """A vendor's emulated drive: its axes, and how a frame finds its axis."""

    name: str
    #: the axis settings' dataclass (``EmulatorConfig.axis``; its fields
    #: are ``make_config``'s keywords)
    config_type: type[Any]

    def check_node(self, name: str, node: object) -> int:
        """``node`` if a valid address; else ValueError naming ``name`` and the range."""
        ...

    def axis(self, node: int, config: Any, rng: np.random.Generator) -> EmulatedAxis: ...

    def route(self, msg: can.Message) -> tuple[int, Any]:
        """(node, decoded frame); raises ValueError for a frame not of this protocol."""
        ...

    def start(self, bus: can.BusABC, *, start: Any, robot: Any, dynamics: bool | None) -> Any:
        """Two emulated axes of this vendor and robot ``robot`` (a
        ``ddmr.robotfile.RobotFile``) answering on ``bus`` from a thread
        (``ddmr run --emulate``): an object with ``.pose`` and ``.stop()``."""
        ...


def get_emulated(name: str = "odrive") -> EmulatedDriver:
    """The emulated driver of the driver registered as ``name`` (``ddmr.can.drivers``)."""
    from ddmr.can.drivers import emulator

    if not isinstance(name, str):
        raise ValueError(f"driver must be a driver's name, got {name!r}")
    found: EmulatedDriver = emulator(name)
    return found
