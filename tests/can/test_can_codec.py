"""The CAN Simple codec (Rust core, via ddmr.can.drivers.odrive.protocol), checked against
independent truth: cantools packing and unpacking ODrive's own 0.6.10 DBC (the
one odrive-can ships), struct/NumPy for the float32 rounding, and python-can
messages."""

from __future__ import annotations

import math
import struct

import can
import cantools
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from odrive_can.utils import get_dbc_path

from ddmr.can.drivers.odrive.protocol import (
    LAYOUT,
    MESSAGES,
    CanCodecError,
    arbitration_id,
    decode,
    encode,
    set_input_vel,
)

#: ODrive's DBC, shipped by odrive-can 2.1.0 (nodes 0..7).
ODRIVE = cantools.database.load_file(str(get_dbc_path("odrive-cansimple-0.6.10")))
ODRIVE_NODES = st.integers(0, 7)


def odrive_message(node: int, name: str):
    return ODRIVE.get_message_by_name(f"Axis{node}_{name}")


def value_strategy(sig) -> st.SearchStrategy:
    """Values the signal carries, read off ODrive's DBC (not ddmr's table)."""
    if sig.is_float:
        return st.floats(width=32, allow_nan=False, allow_infinity=False)
    if sig.scale != 1:
        # A scaled int16: whole counts, as the f32 ddmr carries them.
        lo, hi = (-(2 ** (sig.length - 1)), 2 ** (sig.length - 1) - 1)
        return st.integers(lo, hi).map(lambda k: float(np.float32(k * sig.scale)))
    return st.integers(0, 2**sig.length - 1)


@st.composite
def messages(draw):
    """(name, node, ddmr fields, DBC signal values) of any message."""
    name = draw(st.sampled_from(sorted(MESSAGES)))
    node = draw(ODRIVE_NODES)
    dbc = odrive_message(node, name)
    fields, signals = {}, {}
    for s in LAYOUT[name][1]:
        v = draw(value_strategy(dbc.get_signal_by_name(s.signal)))
        fields[s.field], signals[s.signal] = v, v
    return name, node, fields, signals


def test_the_codec_speaks_every_message_of_odrives_dbc() -> None:
    names = {m.name.split("_", 1)[1] for m in ODRIVE.messages}
    assert set(MESSAGES) == names
    assert len(MESSAGES) == 28
    assert MESSAGES["Set_Input_Vel"] == (0x0D, 8, False)
    assert MESSAGES["Get_Encoder_Estimates"] == (0x09, 8, True)


def test_ids_lengths_and_signal_names_match_odrives_dbc() -> None:
    for node in range(8):
        for name, (cmd, length, _) in MESSAGES.items():
            m = odrive_message(node, name)
            assert m.frame_id == arbitration_id(node, name) == node << 5 | cmd
            assert not m.is_extended_frame
            assert m.length == length, name
            assert {s.name for s in m.signals} == {s.signal for s in LAYOUT[name][1]}


@given(messages())
def test_the_core_encodes_every_message_as_cantools_does(m) -> None:
    name, node, fields, signals = m
    msg = encode(name, node, **fields)
    assert isinstance(msg, can.Message)
    assert not msg.is_extended_id and not msg.is_remote_frame
    want = odrive_message(node, name).encode(signals)
    assert bytes(msg.data) == want


@given(messages())
def test_cantools_frames_decode_in_the_core_to_the_same_values(m) -> None:
    name, node, fields, signals = m
    dbc = odrive_message(node, name)
    data = dbc.encode(signals)
    got = decode(can.Message(arbitration_id=dbc.frame_id, data=data, is_extended_id=False))
    assert (got.node, got.name, got.is_request) == (node, name, False)
    assert got.fields == fields


@given(messages())
def test_round_trip(m) -> None:
    name, node, fields, _ = m
    got = decode(encode(name, node, **fields))
    assert got == (node, name, False, fields)


@given(
    st.floats(allow_nan=False, allow_infinity=False, min_value=-1e6, max_value=1e6), ODRIVE_NODES
)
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


@given(st.integers(-(2**15), 2**15 - 1), st.integers(-(2**15), 2**15 - 1))
def test_set_input_pos_feed_forwards_are_thousandths(v: int, t: int) -> None:
    msg = encode("Set_Input_Pos", 0, pos=1.0, vel_ff=v / 1000, torque_ff=t / 1000)
    assert bytes(msg.data) == struct.pack("<fhh", 1.0, v, t)


REQUESTABLE = sorted(n for n, (_, _, req) in MESSAGES.items() if req)


@pytest.mark.parametrize("name", REQUESTABLE)
def test_requests_are_remote_frames_or_empty_data_frames(name: str) -> None:
    msg = encode(name, 1, rtr=True)
    assert msg.is_remote_frame and msg.dlc == MESSAGES[name][1] and len(msg.data) == 0
    assert decode(msg) == (1, name, True, {})
    ident = arbitration_id(1, name)
    empty = can.Message(arbitration_id=ident, data=b"", is_extended_id=False)
    assert decode(empty) == (1, name, True, {})
    # odrive-can's RTR frames carry DLC 0.
    rtr0 = can.Message(arbitration_id=ident, is_remote_frame=True, is_extended_id=False)
    assert decode(rtr0) == (1, name, True, {})


def test_the_requestable_messages_are_odrives_get_messages() -> None:
    gets = {n for n in MESSAGES if n.startswith("Get_")}
    assert set(REQUESTABLE) == gets | {"Heartbeat", "Address"}


@pytest.mark.parametrize("n", range(4, 9))
def test_set_axis_state_takes_four_to_eight_bytes(n: int) -> None:
    data = struct.pack("<I", 8) + b"\xee" * (n - 4)
    msg = can.Message(arbitration_id=0x27, data=data, is_extended_id=False)
    assert decode(msg) == (1, "Set_Axis_State", False, {"state": 8})


def test_ddmr_sends_set_axis_state_as_the_dbc_says() -> None:
    msg = encode("Set_Axis_State", 1, state=8)
    assert bytes(msg.data) == odrive_message(1, "Set_Axis_State").encode(
        {"Axis_Requested_State": 8}
    )
    assert msg.dlc == 8


FLOAT_FIELDS = [
    (name, s.field)
    for name, (_, sigs) in LAYOUT.items()
    for s in sigs
    if s.is_float or s.scale != 1
]


@pytest.mark.parametrize(("name", "field"), FLOAT_FIELDS)
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_no_float_field_takes_nan_or_infinity(name: str, field: str, bad: float) -> None:
    fields = {s.field: 0 for s in LAYOUT[name][1]}
    fields[field] = bad
    with pytest.raises(CanCodecError, match=rf"^{field} must be finite \(not NaN or infinite\)$"):
        encode(name, 0, **fields)


def test_out_of_range_values_name_the_field_and_range() -> None:
    with pytest.raises(ValueError, match=r"vel must be in -3\.4028234663852886e38\.\.="):
        encode("Set_Input_Vel", 0, vel=1e39, torque_ff=0.0)
    with pytest.raises(CanCodecError, match=r"^vel_ff must be in -32\.768\.\.=32\.767$"):
        encode("Set_Input_Pos", 0, pos=0.0, vel_ff=32.768, torque_ff=0.0)
    with pytest.raises(ValueError, match=r"serial_number must be in 0\.\.=281474976710655"):
        encode("Address", 0, node_id=0, serial_number=2**48)


@pytest.mark.parametrize(
    ("msg", "match"),
    [
        (can.Message(arbitration_id=0x00D, data=b"\0" * 4, is_extended_id=False), "8 data bytes"),
        (can.Message(arbitration_id=0x008, data=b"", is_extended_id=False), "unknown command"),
        (can.Message(arbitration_id=0x00D, is_remote_frame=True, is_extended_id=False), "remote"),
        (can.Message(arbitration_id=0x00D, data=b"\0" * 8, is_extended_id=True), "11-bit"),
        (can.Message(is_error_frame=True), "error frames"),
        (can.Message(arbitration_id=0x001, data=b"\0" * 7, is_extended_id=False), "Heartbeat"),
        (can.Message(arbitration_id=0x027, data=b"\0" * 3, is_extended_id=False), "4 to 8"),
        (can.Message(arbitration_id=0x00D, data=b"", is_extended_id=False), "Set_Input_Vel"),
    ],
)
def test_malformed_frames_raise_codec_errors(msg: can.Message, match: str) -> None:
    with pytest.raises(CanCodecError, match=match):
        decode(msg)


@given(st.integers(0, 0x1FFFFFFF), st.booleans(), st.binary(max_size=8), st.booleans())
def test_decoding_arbitrary_frames_never_crashes(ident: int, ext: bool, data: bytes, rtr: bool):
    ident = ident if ext else ident & 0x7FF
    msg = can.Message(
        arbitration_id=ident, data=b"" if rtr else data, dlc=len(data), is_remote_frame=rtr,
        is_extended_id=ext,
    )  # fmt: skip
    try:
        d = decode(msg)
    except CanCodecError:
        return
    assert not ext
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
        encode("Set_Linear_Count", 0)
    with pytest.raises(CanCodecError, match="cannot be requested"):
        encode("Set_Input_Vel", 0, rtr=True)
    with pytest.raises(ValueError, match=r"node must be an integer in 0\.\.=63"):
        arbitration_id(-1, "Estop")
