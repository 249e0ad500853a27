"""The CAN Simple codec (Rust core, via ddmr.can.protocol), checked against
independent truth: cantools decoding the project's DBC, struct/NumPy for the
float32 rounding, and python-can messages."""

from __future__ import annotations

import struct

import can
import cantools
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ddmr.can.protocol import (
    DBC_PATH,
    MESSAGES,
    CanCodecError,
    arbitration_id,
    decode,
    encode,
    set_input_vel,
)

DB = cantools.database.load_file(DBC_PATH)

u32 = st.integers(0, 2**32 - 1)
u8 = st.integers(0, 255)
f32 = st.floats(width=32, allow_nan=False)  # NaN != NaN; NaN bits are checked in Rust
nodes = st.sampled_from([0, 1])

#: message → (its field strategies, DBC signal name of each field)
FIELDS = {
    "Heartbeat": {
        "axis_error": (u32, "Axis_Error"),
        "axis_state": (u8, "Axis_State"),
        "procedure_result": (u8, "Procedure_Result"),
        "trajectory_done": (st.integers(0, 1), "Trajectory_Done_Flag"),
    },
    "Estop": {},
    "Get_Error": {
        "active_errors": (u32, "Active_Errors"),
        "disarm_reason": (u32, "Disarm_Reason"),
    },
    "Set_Axis_State": {"state": (u32, "Axis_Requested_State")},
    "Get_Encoder_Estimates": {"pos": (f32, "Pos_Estimate"), "vel": (f32, "Vel_Estimate")},
    "Set_Controller_Mode": {
        "control_mode": (u32, "Control_Mode"),
        "input_mode": (u32, "Input_Mode"),
    },
    "Set_Input_Vel": {"vel": (f32, "Input_Vel"), "torque_ff": (f32, "Input_Torque_FF")},
    "Set_Limits": {"vel_limit": (f32, "Velocity_Limit"), "current_limit": (f32, "Current_Limit")},
    "Get_Bus_Voltage_Current": {"voltage": (f32, "Bus_Voltage"), "current": (f32, "Bus_Current")},
    "Clear_Errors": {"identify": (st.integers(0, 1), "Identify")},
}


@st.composite
def messages(draw):
    name = draw(st.sampled_from(sorted(FIELDS)))
    fields = {k: draw(s) for k, (s, _) in FIELDS[name].items()}
    return name, draw(nodes), fields


def test_the_codec_speaks_every_message_of_the_issue() -> None:
    assert set(MESSAGES) == set(FIELDS)
    assert MESSAGES["Set_Input_Vel"] == (0x0D, 8, False)
    assert MESSAGES["Get_Encoder_Estimates"] == (0x09, 8, True)


def test_the_dbc_describes_both_nodes_with_the_codec_ids_and_lengths() -> None:
    for node in (0, 1):
        for name, (cmd, length, _) in MESSAGES.items():
            m = DB.get_message_by_name(f"Axis{node}_{name}")
            assert m.frame_id == arbitration_id(node, name) == node << 5 | cmd
            assert not m.is_extended_frame
            assert m.length == length
            assert {s.name for s in m.signals} == {sig for _, sig in FIELDS[name].values()}


@given(messages())
def test_codec_frames_decode_in_cantools_to_the_same_values(m) -> None:
    name, node, fields = m
    msg = encode(name, node, **fields)
    assert isinstance(msg, can.Message)
    assert not msg.is_extended_id and not msg.is_remote_frame
    dbc = DB.decode_message(msg.arbitration_id, bytes(msg.data), decode_choices=False)
    for key, (_, signal) in FIELDS[name].items():
        assert dbc[signal] == fields[key], (key, dbc[signal], fields[key])


@given(messages())
def test_cantools_frames_decode_in_the_codec_to_the_same_values(m) -> None:
    name, node, fields = m
    dbc_msg = DB.get_message_by_name(f"Axis{node}_{name}")
    data = dbc_msg.encode({sig: fields[k] for k, (_, sig) in FIELDS[name].items()})
    got = decode(can.Message(arbitration_id=dbc_msg.frame_id, data=data, is_extended_id=False))
    assert (got.node, got.name, got.is_request) == (node, name, False)
    assert got.fields == fields


@given(messages())
def test_round_trip(m) -> None:
    name, node, fields = m
    got = decode(encode(name, node, **fields))
    assert got == (node, name, False, fields)


@given(st.floats(allow_nan=False, allow_infinity=False, min_value=-1e6, max_value=1e6), nodes)
def test_wheel_speed_is_rounded_once_to_float32_like_numpy(w: float, node: int) -> None:
    """rad/s → rev/s in float64, then nearest-even float32: NumPy's astype."""
    msg = set_input_vel(node, w)
    rev = np.float64(w) / (2 * np.pi)
    assert bytes(msg.data) == struct.pack("<ff", rev.astype(np.float32), 0.0)
    # A firmware's float32 controller divides in float32.
    msg32 = set_input_vel(node, w, dtype="float32")
    rev32 = np.float32(w) / np.float32(2 * np.pi)
    assert bytes(msg32.data) == struct.pack("<ff", rev32, 0.0)
    assert msg.arbitration_id == node << 5 | 0x0D


@given(st.floats(allow_nan=False, allow_infinity=False, min_value=-1e30, max_value=1e30))
def test_float_fields_round_to_nearest_even(x: float) -> None:
    msg = encode("Set_Limits", 0, vel_limit=x, current_limit=-x)
    assert bytes(msg.data) == np.array([x, -x]).astype("<f4").tobytes()


@pytest.mark.parametrize("name", ["Heartbeat", "Get_Error", "Get_Encoder_Estimates"])
def test_requests_are_remote_frames_with_the_reply_length(name: str) -> None:
    msg = encode(name, 1, rtr=True)
    assert msg.is_remote_frame and msg.dlc == 8 and len(msg.data) == 0
    assert decode(msg) == (1, name, True, {})


@pytest.mark.parametrize(
    ("msg", "match"),
    [
        (can.Message(arbitration_id=0x00D, data=b"\0" * 4, is_extended_id=False), "8 data bytes"),
        (can.Message(arbitration_id=0x004, data=b"", is_extended_id=False), "unknown command"),
        (can.Message(arbitration_id=0x00D, is_remote_frame=True, is_extended_id=False), "remote"),
        (can.Message(arbitration_id=0x00D, data=b"\0" * 8, is_extended_id=True), "11-bit"),
        (can.Message(is_error_frame=True), "error frames"),
        (can.Message(arbitration_id=0x001, data=b"\0" * 7, is_extended_id=False), "Heartbeat"),
    ],
)
def test_malformed_frames_raise_codec_errors(msg: can.Message, match: str) -> None:
    with pytest.raises(CanCodecError, match=match):
        decode(msg)


@given(st.integers(0, 0x7FF), st.binary(max_size=8), st.booleans())
def test_decoding_arbitrary_frames_never_crashes(ident: int, data: bytes, rtr: bool) -> None:
    msg = can.Message(
        arbitration_id=ident, data=b"" if rtr else data, dlc=len(data), is_remote_frame=rtr,
        is_extended_id=False,
    )  # fmt: skip
    try:
        d = decode(msg)
    except CanCodecError:
        return
    assert d.node == ident >> 5 and MESSAGES[d.name][0] == ident & 0x1F


def test_bad_arguments_name_the_argument_and_range() -> None:
    with pytest.raises(CanCodecError, match=r"node_id must be in 0..=63, got 64"):
        encode("Estop", 64)
    with pytest.raises(ValueError, match=r"axis_state must be in 0..=255, got 256"):
        encode("Heartbeat", 0, axis_error=0, axis_state=256, procedure_result=0, trajectory_done=0)
    with pytest.raises(ValueError, match='needs field "torque_ff"'):
        encode("Set_Input_Vel", 0, vel=1.0)
    with pytest.raises(ValueError, match="unexpected fields"):
        encode("Estop", 0, vel=1.0)
    with pytest.raises(ValueError, match="message must be one of"):
        encode("Set_Input_Torque", 0)
    with pytest.raises(CanCodecError, match="cannot be requested"):
        encode("Set_Input_Vel", 0, rtr=True)
    with pytest.raises(ValueError, match=r"node must be an integer in 0\.\.=63"):
        arbitration_id(-1, "Estop")
