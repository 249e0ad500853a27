"""ODrive CAN Simple (firmware 0.6 layout) over python-can, through the core's codec.

Every byte is made and read by the Rust core (``ddmr_core::drivers::odrive``),
the code a firmware would run; this module only moves frames between it and
:class:`can.Message`. It speaks every message of ODrive's 0.6 DBC. Values on
the bus are rev and rev/s (f32); the rest of ddmr works in rad and rad/s, and
:func:`set_input_vel` converts at the bus.

The enums are ODrive's (names and values of ``odrive.enums``, firmware 0.6),
taken from the core's tables; :class:`AxisError` prints unknown bits in hex.
"""

from __future__ import annotations

import enum
from pathlib import Path
from typing import Any, NamedTuple

import can

from ddmr import _core
from ddmr._args import dtype_name
from ddmr._core import CanCodecError

__all__ = [
    "DBC_PATH",
    "LAYOUT",
    "MESSAGES",
    "AxisError",
    "AxisState",
    "CanCodecError",
    "CmdId",
    "ControlMode",
    "Decoded",
    "InputMode",
    "ODriveError",
    "ProcedureResult",
    "RebootAction",
    "arbitration_id",
    "dbc_database",
    "decode",
    "encode",
    "set_input_vel",
]

#: The DBC file describing every message for nodes 0..63 (made by :func:`dbc_database`).
DBC_PATH = Path(__file__).with_name("odrive_0.6.dbc")

#: name → (cmd_id, data length, requestable), from the core.
MESSAGES: dict[str, tuple[int, int, bool]] = {
    name: (cmd, n, req) for name, cmd, n, req in _core.can_messages()
}


class SignalLayout(NamedTuple):
    """Where one field sits on the wire (the core's table, as in a DBC)."""

    field: str  #: ddmr's field name (``encode``'s keyword)
    signal: str  #: the signal's name in ODrive's DBC
    start: int  #: first bit, little-endian numbering
    length: int  #: bits
    is_signed: bool
    is_float: bool
    scale: float
    unit: str


#: name → (fewest data bytes accepted, signals), from the core.
LAYOUT: dict[str, tuple[int, tuple[SignalLayout, ...]]] = {
    name: (min_len, tuple(SignalLayout(*row) for row in rows))
    for name, min_len, rows in _core.can_layout()
}

CmdId = enum.IntEnum(  # type: ignore[misc]
    "CmdId", {name.upper(): cmd for name, (cmd, _, _) in MESSAGES.items()}, module=__name__
)
CmdId.__doc__ = "Command ids (the low 5 bits of an arbitration id)."


class _HexFlag(enum.IntFlag):
    """An IntFlag whose unknown bits print in hex: ``WATCHDOG_TIMER_EXPIRED|0x80``.

    Why: Python prints an IntFlag with bits it has no name for as a bare
    number (``<AxisError: 32>``), which hides which bits a drive reported.
    """

    def _describe(self) -> str:
        value = int(self)
        names = []
        rest = value
        for m in type(self).__members__.values():
            v = int(m)
            if v and v & (v - 1) == 0 and value & v:
                names.append(m.name or hex(v))
                rest &= ~v
        if rest:
            names.append(hex(rest))
        return "|".join(names) or "NONE"

    def __repr__(self) -> str:
        return f"<{type(self).__name__}: {self._describe()}>"

    def __str__(self) -> str:
        return self._describe()


_TABLES = {name: (flags, members) for name, flags, members in _core.can_enums()}

#: Short names ddmr used before it took ODrive's: kept as aliases.
_ALIASES = {
    "ControlMode": [
        ("VOLTAGE", 0),
        ("TORQUE", 1),
        ("VELOCITY", 2),
        ("POSITION", 3),
    ]
}


def _enum(name: str, doc: str, public: str | None = None) -> Any:
    flags, members = _TABLES[name]
    # Typed as Any: mypy cannot follow the functional API with a variable base.
    base: Any = _HexFlag if flags else enum.IntEnum
    e = base(public or name, [*members, *_ALIASES.get(name, [])], module=__name__)
    e.__doc__ = doc
    return e


AxisState = _enum("AxisState", "Axis states (Heartbeat's Axis_State, Set_Axis_State).")
ControlMode = _enum("ControlMode", "Control modes of Set_Controller_Mode.")
InputMode = _enum("InputMode", "Input modes of Set_Controller_Mode.")
ProcedureResult = _enum("ProcedureResult", "Heartbeat's Procedure_Result.")
AxisError = _enum(
    "ODriveError",
    "Axis error bits (ODrive's ODriveError: Heartbeat's Axis_Error, Get_Error's fields).",
    public="AxisError",
)
#: ODrive's own name of :class:`AxisError`.
ODriveError = AxisError
RebootAction = _enum("RebootAction", "Reboot's Action.")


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
    return _message(
        _core.can_set_input_vel(node, float(wheel_rad_s), float(torque_ff), dtype_name(dtype))
    )


def decode(msg: can.Message) -> Decoded:
    """Reads a frame; raises :class:`CanCodecError` if it is not CAN Simple.

    Extended-id and error frames are refused, as are lengths that do not fit
    the command (see ``ddmr_core::drivers::odrive::codec``). A ``Get_*``
    request may come as a remote frame or as an empty data frame.
    """
    if msg.is_error_frame:
        raise CanCodecError("error frames carry no CAN Simple message")
    if msg.is_fd:
        raise CanCodecError("CAN Simple uses classic CAN frames, got a CAN FD frame")
    data = b"" if msg.is_remote_frame else bytes(msg.data[: msg.dlc])
    node, name, req, fields = _core.can_decode(
        msg.arbitration_id, data, msg.is_remote_frame, msg.is_extended_id
    )
    return Decoded(node, name, req, fields)


#: Signals whose values are one of an enum's members (the DBC's VAL_ tables).
_CHOICES = {
    "Axis_State": "AxisState",
    "Axis_Requested_State": "AxisState",
    "Procedure_Result": "ProcedureResult",
    "Control_Mode": "ControlMode",
    "Input_Mode": "InputMode",
    "Action": "RebootAction",
    "Opcode": "SdoOpcode",
}

#: Cyclic messages and their default periods (ms), as ODrive's DBC says.
_CYCLE_MS = {"Heartbeat": 100, "Get_Encoder_Estimates": 10, "Get_Version": 100}


def dbc_database(nodes: range = range(64)) -> Any:
    """A cantools database of every message for axes ``nodes``, from the core's table.

    This is how ``odrive_0.6.dbc`` is made: one node-0 description (the
    core's :data:`LAYOUT`) repeated at ``node << 5``, written with cantools::

        import cantools
        from ddmr.can.drivers.odrive.protocol import DBC_PATH, dbc_database

        cantools.database.dump_file(dbc_database(), str(DBC_PATH))

    Needs cantools >= 38 (its ``conversion`` API).
    """
    from cantools.database import can as cdb
    from cantools.database.conversion import BaseConversion

    if not (isinstance(nodes, range) and nodes.start >= 0 and nodes.stop <= 64):
        raise ValueError(f"nodes must be a range within 0..64, got {nodes!r}")
    axis_names = [f"ODrive_Axis{n}" for n in nodes]
    messages = []
    for node in nodes:
        axis = f"ODrive_Axis{node}"
        for name, (cmd, length, _) in MESSAGES.items():
            sender = axis if name.startswith("Get_") or name in ("Heartbeat", "TxSdo") else "Master"
            signals = []
            for s in LAYOUT[name][1]:
                # Any: cantools wants an OrderedDict of its own value type here.
                choices: Any = None
                if s.signal in _CHOICES:
                    table = _TABLES[_CHOICES[s.signal]][1]
                    choices = {v: n for n, v in table}
                signals.append(
                    cdb.Signal(
                        name=s.signal,
                        start=s.start,
                        length=s.length,
                        byte_order="little_endian",
                        is_signed=s.is_signed,
                        conversion=BaseConversion.factory(
                            # An int 1 so that the file says (1,0), as ODrive's.
                            scale=1 if s.scale == 1 else s.scale,
                            offset=0,
                            choices=choices,
                            is_float=s.is_float,
                        ),
                        unit=s.unit or None,
                        receivers=["Master" if sender == axis else axis],
                    )
                )
            messages.append(
                cdb.Message(
                    frame_id=node << 5 | cmd,
                    name=f"Axis{node}_{name}",
                    length=length,
                    signals=signals,
                    senders=[sender],
                    cycle_time=_CYCLE_MS.get(name),
                    is_extended_frame=False,
                )
            )
    return cdb.Database(
        messages=messages,
        nodes=[cdb.Node(n) for n in ["Master", *axis_names]],
        version="0.6.10",
    )
