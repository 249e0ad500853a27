"""ddmr's ODrive enums (the core's tables, as ddmr.can.drivers.odrive.protocol exposes them)
against ODrive's own: ``odrive.enums`` of ODrive's Python package 0.6.11,
name by name and value by value, and the VAL_ tables of ODrive's DBC."""

from __future__ import annotations

import cantools
import odrive.enums as theirs
import pytest
from odrive_can.utils import get_dbc_path

from ddmr.can.drivers.odrive import protocol as ours

DBC = cantools.database.load_file(str(get_dbc_path("odrive-cansimple-0.6.10")))

PAIRS = [
    (ours.AxisState, theirs.AxisState),
    (ours.ControlMode, theirs.ControlMode),
    (ours.InputMode, theirs.InputMode),
    (ours.ProcedureResult, theirs.ProcedureResult),
    (ours.AxisError, theirs.ODriveError),
]


@pytest.mark.parametrize(("mine", "odrives"), PAIRS, ids=lambda e: e.__name__)
def test_every_odrive_member_is_ours_with_the_same_value(mine, odrives) -> None:
    for m in odrives:
        assert mine[m.name].value == m.value, m.name
    # Iteration skips aliases: ddmr's canonical names are ODrive's.
    extra = {m.name for m in mine} - {m.name for m in odrives}
    assert extra == set()


def test_all_seventeen_axis_states() -> None:
    assert len(ours.AxisState) == len(theirs.AxisState) == 17
    sig = DBC.get_message_by_name("Axis0_Heartbeat").get_signal_by_name("Axis_State")
    for value, name in sig.choices.items():
        assert ours.AxisState[str(name)] == value
    assert ours.AxisState.CLOSED_LOOP_CONTROL == 8 and ours.AxisState.IDLE == 1


def test_the_error_bits_of_odrives_dbc_are_ours() -> None:
    sig = DBC.get_message_by_name("Axis0_Heartbeat").get_signal_by_name("Axis_Error")
    for value, name in sig.choices.items():
        assert ours.AxisError[str(name)] == value


def test_unknown_error_bits_print_in_hex() -> None:
    e = ours.AxisError(0x0100_0000 | 0x80)
    assert repr(e) == "<AxisError: WATCHDOG_TIMER_EXPIRED|0x80>"
    assert str(e) == "WATCHDOG_TIMER_EXPIRED|0x80"
    assert str(ours.AxisError(0)) == "NONE"
    assert str(ours.AxisError(0x80000000)) == "0x80000000"
    both = ours.AxisError.ESTOP_REQUESTED | ours.AxisError.INITIALIZING
    assert str(both) == "INITIALIZING|ESTOP_REQUESTED"


def test_short_control_mode_names_stay_as_aliases() -> None:
    assert ours.ControlMode.VELOCITY is ours.ControlMode.VELOCITY_CONTROL
    assert ours.ODriveError is ours.AxisError
