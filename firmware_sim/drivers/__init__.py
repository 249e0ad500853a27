"""The emulated drives behind one registry: a vendor's axis model, by name.

The :class:`~firmware_sim.emulator.Emulator` owns the bus, the clock, the
robot's physics and the frame faults (drop, delay); what a drive does with a
frame, and what it sends on its own, is the vendor's :class:`EmulatedAxis`,
made by its :class:`EmulatedDriver`. A vendor is one subpackage here
(``firmware_sim.drivers.<vendor>``) listed in :data:`EMULATED`, the
emulator's twin of the host's ``ddmr.can.drivers`` registry.
"""

from __future__ import annotations

import importlib
from typing import Any, Protocol

import can
import numpy as np

from firmware_sim.drive import VelocityLoop

__all__ = ["EMULATED", "EmulatedAxis", "EmulatedDriver", "get_emulated"]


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


#: name → "module:attribute" of the emulated driver; one line per vendor.
EMULATED: dict[str, str] = {
    "odrive": "firmware_sim.drivers.odrive:EMULATED",
}


def get_emulated(name: str = "odrive") -> EmulatedDriver:
    """The emulated driver registered as ``name``."""
    if name not in EMULATED:
        raise ValueError(f"driver must be one of {', '.join(sorted(EMULATED))}, got {name!r}")
    module, _, attr = EMULATED[name].partition(":")
    found: EmulatedDriver = getattr(importlib.import_module(module), attr)
    return found
