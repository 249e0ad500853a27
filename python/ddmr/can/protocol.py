"""ODrive CAN Simple (firmware 0.6 layout) over python-can, through the core's codec.

Every byte is made and read by the Rust core (``ddmr_core::can``), the code
a firmware would run; this module only moves frames between it and
:class:`can.Message`. Values on the bus are rev and rev/s (f32); the rest of
ddmr works in rad and rad/s, and :func:`set_input_vel` converts at the bus.
"""

from __future__ import annotations

import enum
from pathlib import Path
from typing import Any, NamedTuple

import can

from ddmr import _core
from ddmr._core import CanCodecError

__all__ = [
    "DBC_PATH",
    "MESSAGES",
    "AxisError",
    "AxisState",
    "CanCodecError",
    "CmdId",
    "ControlMode",
    "Decoded",
    "InputMode",
    "ProcedureResult",
    "arbitration_id",
    "decode",
    "encode",
    "set_input_vel",
]

#: The DBC file describing the messages ddmr uses, for nodes 0 and 1.
DBC_PATH = Path(__file__).with_name("odrive_0.6.dbc")

#: name → (cmd_id, data length, requestable), from the core.
MESSAGES: dict[str, tuple[int, int, bool]] = {
    name: (cmd, n, req) for name, cmd, n, req in _core.can_messages()
}

CmdId = enum.IntEnum("CmdId", {name.upper(): cmd for name, (cmd, _, _) in MESSAGES.items()})
CmdId.__doc__ = "Command ids (the low 5 bits of an arbitration id)."


class AxisState(enum.IntEnum):
    """Axis states (the ones the emulator and controller use)."""

    UNDEFINED = 0
    IDLE = 1
    CLOSED_LOOP_CONTROL = 8


class ControlMode(enum.IntEnum):
    """Control modes of Set_Controller_Mode."""

    VOLTAGE = 0
    TORQUE = 1
    VELOCITY = 2
    POSITION = 3


class InputMode(enum.IntEnum):
    """Input modes of Set_Controller_Mode."""

    INACTIVE = 0
    PASSTHROUGH = 1
    VEL_RAMP = 2
    TRAP_TRAJ = 5


class ProcedureResult(enum.IntEnum):
    """Heartbeat's Procedure_Result."""

    SUCCESS = 0
    BUSY = 1
    CANCELLED = 2
    DISARMED = 3


class AxisError(enum.IntFlag):
    """Axis error bits (Heartbeat's Axis_Error, Get_Error's fields)."""

    NONE = 0
    INITIALIZING = 0x1
    DC_BUS_UNDER_VOLTAGE = 0x200
    CURRENT_LIMIT_VIOLATION = 0x1000
    VELOCITY_LIMIT_VIOLATION = 0x8000
    WATCHDOG_TIMER_EXPIRED = 0x01000000
    ESTOP_REQUESTED = 0x02000000
    SPINOUT_DETECTED = 0x04000000


class Decoded(NamedTuple):
    """A frame read by the codec."""

    node: int  #: node id (axis)
    name: str  #: message name, as in the DBC (``"Set_Input_Vel"``)
    is_request: bool  #: a remote (RTR) frame asking for ``name``
    fields: dict[str, Any]  #: the payload's fields (rev, rev/s, ints)


def arbitration_id(node: int, name: str) -> int:
    """``node << 5 | cmd_id`` for message ``name``."""
    if name not in MESSAGES:
        raise ValueError(f"name must be one of {', '.join(MESSAGES)}, got {name!r}")
    if not (isinstance(node, int) and 0 <= node <= 0x3F):
        raise ValueError(f"node must be an integer in 0..=63, got {node!r}")
    return node << 5 | MESSAGES[name][0]


def _message(wire: tuple[int, bytes, bool, int]) -> can.Message:
    arb, data, rtr, dlc = wire
    return can.Message(
        arbitration_id=arb, data=data, is_extended_id=False, is_remote_frame=rtr, dlc=dlc
    )


def encode(name: str, node: int, *, rtr: bool = False, **fields: Any) -> can.Message:
    """The frame of message ``name`` for axis ``node``.

    ``rtr=True`` makes the remote frame that requests ``name`` (Get_* messages
    and Heartbeat). Floats are rounded once to f32 (nearest-even).

    >>> encode("Set_Axis_State", 1, state=8).arbitration_id
    39
    """
    return _message(_core.can_encode(name, node, fields or None, rtr))


def set_input_vel(
    node: int, wheel_rad_s: float, torque_ff: float = 0.0, dtype: str = "float64"
) -> can.Message:
    """Set_Input_Vel for a wheel speed in rad/s (rev/s on the bus).

    The rad → rev division runs in ``dtype`` (the controller's scalar type),
    then one rounding to f32.
    """
    return _message(_core.can_set_input_vel(node, float(wheel_rad_s), float(torque_ff), dtype))


def decode(msg: can.Message) -> Decoded:
    """Reads a frame; raises :class:`CanCodecError` if it is not CAN Simple.

    Extended-id and error frames are refused, as are lengths that do not fit
    the command (see ``ddmr_core::can``).
    """
    if msg.is_error_frame:
        raise CanCodecError("error frames carry no CAN Simple message")
    if msg.is_extended_id:
        raise CanCodecError(f"CAN Simple uses 11-bit ids, got extended id {msg.arbitration_id:#x}")
    if msg.is_fd:
        raise CanCodecError("CAN Simple uses classic CAN frames, got a CAN FD frame")
    data = b"" if msg.is_remote_frame else bytes(msg.data[: msg.dlc])
    node, name, req, fields = _core.can_decode(msg.arbitration_id, data, msg.is_remote_frame)
    return Decoded(node, name, req, fields)
