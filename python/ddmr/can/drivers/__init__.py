"""Motor drivers behind one seam: what the host's wheel loop needs from a drive.

The runner, the axis bus and the supervisor speak to a drive only through a
:class:`MotorDriver`: the frame that commands a motor speed, what a received
frame says (:data:`Report`, protocol-neutral), the frames that configure, arm
and disarm an axis, and how often a healthy drive reports. A vendor is one
subpackage here (``ddmr.can.drivers.<vendor>``, its frames through the
core's codec ``ddmr_core::drivers::<vendor>``) and one row of
:data:`DRIVERS`, which also names the vendor's emulator; a vendor's own
package adds its row through the ``ddmr.drivers`` entry point instead.
Nothing outside the vendor's subpackages knows its frames.

Units: the seam speaks the motor's turns and turn/s (the gearbox is the host's
concern, :mod:`ddmr.can.gearing`); a driver converts to its bus units itself.

Names resolve on first use (:func:`get_driver`), so that choosing a driver
imports only that driver.
"""

from __future__ import annotations

import enum
import importlib
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import can

if TYPE_CHECKING:
    from ddmr.can.axis import Axis

__all__ = [
    "DRIVERS",
    "ENTRY_POINTS",
    "Backend",
    "DriveFault",
    "Encoder",
    "FrameError",
    "MotorDriver",
    "Other",
    "Report",
    "Status",
    "VelocityInput",
    "backends",
    "emulator",
    "get_driver",
]


class FrameError(ValueError):
    """A received frame the driver cannot read (malformed, or not its protocol)."""


class VelocityInput(enum.Enum):
    """How a drive follows a new velocity command."""

    PASSTHROUGH = "passthrough"  #: at once
    VEL_RAMP = "vel-ramp"  #: ramped at the drive's configured rate


@dataclass(frozen=True)
class Encoder:
    """A position and velocity estimate of axis ``node`` (motor turns, turn/s)."""

    node: int
    pos: float
    vel: float


@dataclass(frozen=True)
class Status:
    """A drive's health report (its heartbeat)."""

    node: int
    state: int  #: the vendor's state number (for messages; see :meth:`MotorDriver.state_name`)
    armed: bool  #: in closed-loop velocity control
    idle: bool  #: disarmed, motor unpowered
    faults: int  #: the vendor's error bits; 0 when healthy


@dataclass(frozen=True)
class DriveFault:
    """A drive's answer to an error query (its active errors, why it disarmed)."""

    node: int
    active: int
    reason: int


@dataclass(frozen=True)
class Other:
    """A valid frame of axis ``node`` that carries no feedback (a command, a request)."""

    node: int


#: What one received frame says.
Report = Encoder | Status | DriveFault | Other


class MotorDriver(Protocol):
    """What the host's wheel loop needs from a motor driver's protocol."""

    #: The registry's name (``ddmr run --driver NAME``).
    name: str
    #: How often a healthy drive sends its status, and its encoder estimate (s):
    #: the supervisor's heartbeat timeout and stale-tick count are judged against these.
    status_period: float
    encoder_period: float

    @property
    def axis_type(self) -> type[Axis]:
        """The class of the host's axes: :class:`~ddmr.can.axis.Axis`, or a
        subclass that adds the vendor's own commands (read-only, so that a
        driver may name its subclass)."""
        ...

    def check_node(self, name: str, node: object) -> int:
        """``node`` if it is a valid axis address; else ValueError naming ``name`` and the range."""
        ...

    def velocity_command(self, node: int, motor_turns_s: float) -> can.Message:
        """The frame that sets axis ``node``'s motor speed (turn/s)."""
        ...

    def read(self, msg: can.Message) -> Report:
        """What ``msg`` says; raises :class:`FrameError` if it is not this protocol's."""
        ...

    def configure(
        self, node: int, mode: VelocityInput, limits: tuple[float, float] | None
    ) -> Sequence[can.Message]:
        """Frames that put axis ``node`` in velocity control (``limits``: motor
        turn/s and A, or None to keep the drive's own), idempotent, in order."""
        ...

    def arm(self, node: int, retry: bool) -> Sequence[can.Message]:
        """Frames that request closed loop (``retry``: after a failed attempt)."""
        ...

    def disarm(self, node: int) -> Sequence[can.Message]:
        """Frames that drop axis ``node`` out of closed loop (after a zero command)."""
        ...

    def status_request(self, node: int) -> can.Message | None:
        """A frame asking for a status now, or None if the drive cannot be asked."""
        ...

    def describe_faults(self, faults: int) -> str:
        """The vendor's names of ``faults`` bits (for messages)."""
        ...

    def state_name(self, state: int) -> str:
        """The vendor's name of ``state`` (for messages)."""
        ...


@dataclass(frozen=True)
class Backend:
    """A motor driver and its emulator, each a ``"module:attribute"`` reference
    loaded on first use (python-can's ``BACKENDS`` rows are the model).

    ``driver`` is the host's :class:`MotorDriver`; ``emulator`` the emulated
    drive of the same protocol (``firmware_sim.drivers.EmulatedDriver``:
    what ``ddmr emulate`` and ``ddmr run --emulate`` start), or None when
    there is none.
    """

    driver: str
    emulator: str | None = None


#: The built-in drivers, name → :class:`Backend`: one row per vendor. The
#: one place ddmr names the emulator's package, loaded only to emulate.
DRIVERS: dict[str, Backend] = {
    "odrive": Backend("ddmr.can.drivers.odrive:DRIVER", "firmware_sim.drivers.odrive:EMULATED"),
}

#: The entry-point group through which another package adds a driver:
#: ``NAME = "package.module:BACKEND"``, a :class:`Backend`.
ENTRY_POINTS = "ddmr.drivers"


def backends() -> dict[str, Backend]:
    """Every driver: the built-in ones, then those installed by entry point
    (a built-in name is not replaced)."""
    from importlib import metadata

    found = dict(DRIVERS)
    for ep in sorted(metadata.entry_points(group=ENTRY_POINTS), key=lambda e: e.name):
        if ep.name not in found:
            found[ep.name] = ep.load()
    return found


def _backend(name: str) -> Backend:
    known = backends()
    if name not in known:
        raise ValueError(f"driver must be one of {', '.join(sorted(known))}, got {name!r}")
    return known[name]


def _load(ref: str) -> Any:
    module, _, attr = ref.partition(":")
    return getattr(importlib.import_module(module), attr)


def get_driver(driver: str | MotorDriver = "odrive") -> MotorDriver:
    """The driver registered as ``driver`` (or ``driver`` itself, if one)."""
    if not isinstance(driver, str):
        return driver
    found: MotorDriver = _load(_backend(driver).driver)
    return found


def emulator(name: str = "odrive") -> Any:
    """The emulated drive of driver ``name`` (an ``EmulatedDriver``).

    Raises ``ValueError`` naming the driver when it has none, or when its
    package is not installed (a source tree on ``sys.path`` without
    ``firmware_sim``).
    """
    ref = _backend(name).emulator
    if ref is None:
        raise ValueError(f"driver {name!r} has no emulator")
    try:
        return _load(ref)
    except ModuleNotFoundError as e:
        raise ValueError(f"the emulator of driver {name!r} is not installed ({e})") from None
