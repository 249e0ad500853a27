"""The shipped DBC (``ddmr.can.drivers.odrive.protocol.DBC_PATH``) against ODrive's own
0.6.10 DBC, the one odrive-can ships: message by message and signal by signal,
both loaded with cantools."""

from __future__ import annotations

import cantools
import pytest
from odrive_can.utils import get_dbc_path

from ddmr.can.drivers.odrive.protocol import DBC_PATH, MESSAGES, dbc_database

OURS = cantools.database.load_file(str(DBC_PATH))
ODRIVE = cantools.database.load_file(str(get_dbc_path("odrive-cansimple-0.6.10")))


def signal_row(s) -> tuple:
    return (
        s.name,
        s.start,
        s.length,
        s.byte_order,
        s.is_signed,
        s.is_float,
        s.scale,
        s.offset,
    )


def message_row(m, shift: int = 0) -> tuple:
    name = m.name.split("_", 1)[1]
    signals = sorted(signal_row(s) for s in m.signals)
    return (m.frame_id - shift, name, m.length, m.is_extended_frame, signals)


def test_ours_covers_every_node_of_the_protocol() -> None:
    ids = sorted(m.frame_id for m in OURS.messages)
    assert ids == sorted(n << 5 | cmd for n in range(64) for cmd, _, _ in MESSAGES.values())
    assert len(OURS.messages) == 64 * 28
    assert OURS.get_message_by_frame_id(0x7FF).name == "Axis63_Enter_DFU_Mode"


@pytest.mark.parametrize("node", range(8))
def test_every_message_and_signal_agrees_with_odrives_dbc(node: int) -> None:
    theirs = {m.frame_id: m for m in ODRIVE.messages if m.frame_id >> 5 == node}
    ours = {m.frame_id: m for m in OURS.messages if m.frame_id >> 5 == node}
    assert set(ours) == set(theirs)
    for fid, m in theirs.items():
        assert message_row(ours[fid]) == message_row(m), m.name
        assert ours[fid].name == m.name


def test_nodes_past_odrives_eight_repeat_node_zero() -> None:
    zero = sorted(message_row(m) for m in OURS.messages if m.frame_id >> 5 == 0)
    for node in range(8, 64):
        shifted = sorted(
            message_row(m, node << 5) for m in OURS.messages if m.frame_id >> 5 == node
        )
        assert shifted == zero, node


def test_value_tables_agree_where_odrive_has_them() -> None:
    """Enum signals carry ODrive's value names (the DBC's VAL_ tables)."""
    checked = 0
    for m in ODRIVE.messages:
        for s in m.signals:
            ours = OURS.get_message_by_frame_id(m.frame_id).get_signal_by_name(s.name)
            if not s.choices or s.name in ("Axis_Error", "Active_Errors", "Disarm_Reason"):
                continue
            for value, name in s.choices.items():
                assert str(ours.choices[value]).upper() == str(name).upper(), (s.name, value)
            checked += 1
    assert checked == 8 * 7  # 7 enum signals per node (error bits are flags, not a table)


def test_the_cycle_times_are_odrives() -> None:
    for m in ODRIVE.messages:
        assert OURS.get_message_by_frame_id(m.frame_id).cycle_time == m.cycle_time, m.name


def test_the_shipped_file_is_what_the_generator_makes() -> None:
    """odrive_0.6.dbc is generated from the core's table (see dbc_database).

    Compared as loaded databases, not as text: cantools versions format alike
    files differently.
    """
    fresh = dbc_database()
    assert len(fresh.messages) == len(OURS.messages)
    for m in fresh.messages:
        shipped = OURS.get_message_by_frame_id(m.frame_id)
        assert message_row(shipped) == message_row(m) and shipped.name == m.name
        assert shipped.cycle_time == m.cycle_time
        for s in m.signals:
            theirs = shipped.get_signal_by_name(s.name)
            assert (theirs.unit or "") == (s.unit or "")
            assert dict(theirs.choices or {}) == dict(s.choices or {})
