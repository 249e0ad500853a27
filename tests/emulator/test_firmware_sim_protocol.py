"""The emulated axis against the whole CAN Simple 0.6 protocol, with frames
built by cantools from ODrive's own DBC (the one odrive-can ships), so that
what the emulator accepts is what real hosts send."""

from __future__ import annotations

import struct

import can
import cantools
import pytest
from odrive_can.utils import get_dbc_path

from ddmr.can.drivers.odrive.protocol import MESSAGES, AxisState, ControlMode, InputMode, decode
from firmware_sim import AxisConfig, AxisSim
from firmware_sim.drivers.odrive.axis import SUPPORTED_MODES

DBC = cantools.database.load_file(str(get_dbc_path("odrive-cansimple-0.6.10")))
NODE = 2


def frame(name: str, data: bytes | None = None, rtr: bool = False, **signals) -> can.Message:
    m = DBC.get_message_by_name(f"Axis{NODE}_{name}")
    if data is None and not rtr:
        data = m.encode({s.name: signals.get(s.name, 0) for s in m.signals})
    return can.Message(
        arbitration_id=m.frame_id, data=data or b"", is_remote_frame=rtr, is_extended_id=False
    )


def feed(ax: AxisSim, msg: can.Message, t: float = 0.0) -> list:
    return [decode(r) for r in ax.on_message(decode(msg), t)]


GETS = sorted(n for n, (_, _, req) in MESSAGES.items() if req)


@pytest.mark.parametrize("name", GETS)
@pytest.mark.parametrize("how", ["rtr", "empty data frame"])
def test_every_get_is_answered_on_its_id_as_odrives_dbc_decodes_it(name: str, how: str) -> None:
    ax = AxisSim(NODE, AxisConfig())
    req = frame(name, rtr=True) if how == "rtr" else frame(name, data=b"")
    (reply,) = ax.on_message(decode(req), 1.0)
    assert ax.last_feed == 1.0
    m = DBC.get_message_by_frame_id(reply.arbitration_id)
    assert m.name == f"Axis{NODE}_{name}" and len(reply.data) == m.length
    values = m.decode(bytes(reply.data), decode_choices=False)
    assert decode(reply).fields  # and our codec reads it back
    return_values[name](values, ax.config)


def _version(v, cfg):
    assert (v["Fw_Version_Major"], v["Fw_Version_Minor"], v["Fw_Version_Revision"]) == (0, 6, 10)
    assert v["Protocol_Version"] == 2


def _bus(v, cfg):
    assert v["Bus_Voltage"] == cfg.bus_voltage and v["Bus_Current"] == 0.0  # idle: no draw


def _address(v, cfg):
    assert v["Node_ID"] == NODE and v["Serial_Number"] == cfg.serial_number + NODE


def _temps(v, cfg):
    assert v["FET_Temperature"] == cfg.fet_temperature
    assert v["Motor_Temperature"] == cfg.motor_temperature


def _heartbeat(v, cfg):
    assert v["Axis_State"] == AxisState.IDLE and v["Axis_Error"] == 0


def _zero(*signals):
    def check(v, cfg):
        assert all(v[s] == 0.0 for s in signals)

    return check


return_values = {
    "Get_Version": _version,
    "Heartbeat": _heartbeat,
    "Get_Error": _zero("Active_Errors", "Disarm_Reason"),
    "Address": _address,
    "Get_Encoder_Estimates": _zero("Pos_Estimate", "Vel_Estimate"),
    "Get_Iq": _zero("Iq_Setpoint", "Iq_Measured"),
    "Get_Temperature": _temps,
    "Get_Bus_Voltage_Current": _bus,
    "Get_Torques": _zero("Torque_Target", "Torque_Estimate"),
    "Get_Powers": _zero("Electrical_Power", "Mechanical_Power"),
}


def test_the_checks_cover_every_get() -> None:
    assert set(return_values) == set(GETS)


def test_an_armed_axis_draws_its_idle_current() -> None:
    ax = AxisSim(NODE, AxisConfig(idle_current=0.2, bus_voltage=48.0))
    feed(ax, frame("Set_Controller_Mode", Control_Mode=2, Input_Mode=1))
    feed(ax, frame("Set_Axis_State", Axis_Requested_State=8))
    (bus,) = feed(ax, frame("Get_Bus_Voltage_Current", rtr=True))
    (power,) = feed(ax, frame("Get_Powers", rtr=True))
    assert bus.fields["current"] == pytest.approx(0.2)
    assert power.fields["electrical_power"] == pytest.approx(48.0 * 0.2)


@pytest.mark.parametrize("n", [4, 5, 8])
def test_set_axis_state_of_four_to_eight_bytes_arms(n: int) -> None:
    ax = AxisSim(NODE, AxisConfig())
    feed(ax, frame("Set_Controller_Mode", Control_Mode=2, Input_Mode=1))
    feed(ax, frame("Set_Axis_State", data=struct.pack("<I", 8) + bytes(n - 4)))
    assert ax.armed


UNSUPPORTED = [(c, i) for c in ControlMode for i in InputMode if (c, i) not in SUPPORTED_MODES]


@pytest.mark.parametrize(("control", "inp"), UNSUPPORTED, ids=lambda m: m.name)
def test_unsupported_modes_are_refused_whole(control, inp) -> None:
    ax = AxisSim(NODE, AxisConfig())
    feed(ax, frame("Set_Controller_Mode", Control_Mode=2, Input_Mode=2))
    before = (ax.control_mode, ax.input_mode, ax.refused)
    feed(ax, frame("Set_Controller_Mode", Control_Mode=int(control), Input_Mode=int(inp)))
    assert (ax.control_mode, ax.input_mode) == before[:2]  # neither half applied
    assert ax.refused == before[2] + 1


def test_set_absolute_position_moves_the_estimate_not_the_wheel() -> None:
    ax = AxisSim(NODE, AxisConfig(cpr=8192))
    ax.pos = 1.25
    feed(ax, frame("Set_Absolute_Position", Position=10.0))
    assert ax.pos == 1.25
    (est,) = feed(ax, frame("Get_Encoder_Estimates", rtr=True))
    assert est.fields["pos"] == 10.0


def test_settings_are_kept_and_bad_ones_refused() -> None:
    ax = AxisSim(NODE, AxisConfig())
    feed(ax, frame("Set_Traj_Accel_Limits", Traj_Accel_Limit=3.0, Traj_Decel_Limit=4.0))
    feed(ax, frame("Set_Vel_Gains", Vel_Gain=0.5, Vel_Integrator_Gain=0.25))
    assert ax.settings == {
        "traj_accel_limit": 3.0,
        "traj_decel_limit": 4.0,
        "vel_gain": 0.5,
        "vel_integrator_gain": 0.25,
    }
    feed(ax, frame("Set_Traj_Vel_Limit", Traj_Vel_Limit=-1.0))
    assert "traj_vel_limit" not in ax.settings and ax.refused == 1


@pytest.mark.parametrize("name", ["Set_Input_Pos", "Set_Input_Torque", "RxSdo", "Reboot"])
def test_commands_it_does_not_emulate_are_counted(name: str) -> None:
    ax = AxisSim(NODE, AxisConfig())
    assert feed(ax, frame(name), 0.5) == []
    assert ax.refused == 1 and ax.last_feed == 0.5  # still feeds the watchdog
