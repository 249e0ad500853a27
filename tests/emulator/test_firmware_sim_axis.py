"""One emulated ODrive axis, stepped on sim time (no bus, no clock)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ddmr.can.drivers.odrive.protocol import (
    AxisError,
    AxisState,
    ControlMode,
    InputMode,
    ProcedureResult,
    decode,
    encode,
)
from firmware_sim import AxisConfig, AxisSim

DT = 0.001


def send(ax: AxisSim, name: str, t: float, **fields) -> list:
    return [decode(m) for m in ax.on_message(decode(encode(name, ax.node, **fields)), t)]


def arm(ax: AxisSim, t: float = 0.0, mode: InputMode = InputMode.PASSTHROUGH) -> None:
    send(ax, "Set_Controller_Mode", t, control_mode=ControlMode.VELOCITY, input_mode=mode)
    send(ax, "Set_Axis_State", t, state=AxisState.CLOSED_LOOP_CONTROL)


def run(ax: AxisSim, t0: float, seconds: float, feed: bool = True) -> float:
    """Steps ``seconds``, feeding the watchdog with the same input_vel if asked."""
    t = t0
    for _ in range(round(seconds / DT)):
        if feed:
            ax.last_feed = t
        ax.step(t, DT)
        t += DT
    return t


def test_powers_on_idle_in_position_mode_and_does_not_move() -> None:
    ax = AxisSim(0, AxisConfig())
    assert ax.axis_state == AxisState.IDLE and ax.control_mode == ControlMode.POSITION
    send(ax, "Set_Input_Vel", 0.0, vel=1.0, torque_ff=0.0)
    run(ax, 0.0, 0.1)
    assert ax.pos == 0.0
    # Closed loop, but still in position mode: holds still.
    send(ax, "Set_Axis_State", 0.1, state=AxisState.CLOSED_LOOP_CONTROL)
    send(ax, "Set_Input_Vel", 0.1, vel=1.0, torque_ff=0.0)
    run(ax, 0.1, 0.1)
    assert ax.pos == 0.0


def test_passthrough_velocity_and_vel_limit() -> None:
    ax = AxisSim(1, AxisConfig(vel_limit=2.0))
    arm(ax)
    send(ax, "Set_Input_Vel", 0.0, vel=1.5, torque_ff=0.0)
    run(ax, 0.0, 1.0)
    assert ax.vel == 1.5 and ax.pos == pytest.approx(1.5)
    send(ax, "Set_Input_Vel", 1.0, vel=-5.0, torque_ff=0.0)
    run(ax, 1.0, 0.01)
    assert ax.vel == -2.0  # clamped to vel_limit
    send(ax, "Set_Limits", 1.01, vel_limit=0.5, current_limit=5.0)
    run(ax, 1.01, 0.01)
    assert ax.vel == -0.5


def test_vel_ramp_moves_at_the_ramp_rate() -> None:
    ax = AxisSim(0, AxisConfig(vel_ramp_rate=4.0))
    arm(ax, mode=InputMode.VEL_RAMP)
    send(ax, "Set_Input_Vel", 0.0, vel=1.0, torque_ff=0.0)
    run(ax, 0.0, 0.1)
    assert ax.vel == pytest.approx(0.4)  # 4 rev/s² · 0.1 s
    run(ax, 0.1, 0.5)
    assert ax.vel == 1.0


def test_overspeed_disarms() -> None:
    ax = AxisSim(0, AxisConfig(vel_ramp_rate=1.0, vel_limit=2.0))
    arm(ax, mode=InputMode.VEL_RAMP)
    send(ax, "Set_Input_Vel", 0.0, vel=2.0, torque_ff=0.0)
    t = run(ax, 0.0, 2.5)
    send(ax, "Set_Limits", t, vel_limit=1.0, current_limit=5.0)  # now 2 > 1.2 × 1
    run(ax, t, 0.002)
    assert ax.axis_state == AxisState.IDLE
    assert ax.axis_error & AxisError.VELOCITY_LIMIT_VIOLATION


def test_watchdog_disarms_when_commands_stop_and_arming_needs_clear_errors() -> None:
    ax = AxisSim(0, AxisConfig(watchdog_timeout=0.2))
    arm(ax, 1.0)
    send(ax, "Set_Input_Vel", 1.0, vel=1.0, torque_ff=0.0)
    t = run(ax, 1.0, 0.15, feed=False)
    assert ax.armed and ax.vel == 1.0
    send(ax, "Set_Input_Vel", t, vel=1.0, torque_ff=0.0)  # feeds it
    last = t
    run(ax, t, 0.3, feed=False)
    assert ax.axis_state == AxisState.IDLE and ax.vel == 0.0
    assert ax.disarm_time - last == pytest.approx(0.2, abs=DT + 1e-9)
    hb = decode(ax.heartbeat()).fields
    assert hb["axis_error"] == AxisError.WATCHDOG_TIMER_EXPIRED
    assert hb["procedure_result"] == ProcedureResult.DISARMED
    # Arming is refused while the error is active...
    send(ax, "Set_Axis_State", 2.0, state=AxisState.CLOSED_LOOP_CONTROL)
    assert ax.axis_state == AxisState.IDLE
    # ...and works after Clear_Errors, with the old input forgotten.
    send(ax, "Clear_Errors", 2.0, identify=0)
    send(ax, "Set_Axis_State", 2.0, state=AxisState.CLOSED_LOOP_CONTROL)
    assert ax.armed and ax.input_vel == 0.0


def test_estop() -> None:
    ax = AxisSim(0, AxisConfig())
    arm(ax)
    send(ax, "Set_Input_Vel", 0.0, vel=1.0, torque_ff=0.0)
    run(ax, 0.0, 0.01)
    send(ax, "Estop", 0.01)
    run(ax, 0.01, 0.01)
    assert ax.axis_state == AxisState.IDLE and ax.vel == 0
    assert ax.axis_error == AxisError.ESTOP_REQUESTED


def test_encoder_is_quantised_to_counts() -> None:
    ax = AxisSim(0, AxisConfig(cpr=8192))
    ax.pos = 0.123456789
    pos = decode(ax.encoder_estimates()).fields["pos"]
    assert pos == math.floor(0.123456789 * 8192) / 8192
    noisy = AxisSim(0, AxisConfig(cpr=1000, encoder_noise=3.0), np.random.default_rng(0))
    noisy.pos = 1.0
    counts = np.array([decode(noisy.encoder_estimates()).fields["pos"] * 1000 for _ in range(400)])
    assert np.abs(counts - np.round(counts)).max() < 1e-3  # still whole counts (f32 on the bus)
    assert 2.0 < counts.std() < 4.0 and abs(counts.mean() - 999.5) < 0.6


def test_remote_frames_get_replies_on_the_same_id() -> None:
    ax = AxisSim(3, AxisConfig())
    for name in ("Heartbeat", "Get_Error", "Get_Encoder_Estimates", "Get_Bus_Voltage_Current"):
        (reply,) = [decode(m) for m in ax.on_message(decode(encode(name, 3, rtr=True)), 0.0)]
        assert (reply.node, reply.name, reply.is_request) == (3, name, False)
    assert ax.last_feed == 0.0  # requests feed the watchdog too


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"cpr": 0}, "cpr must be an integer >= 1"),
        ({"vel_limit": -1.0}, "vel_limit must be finite and > 0"),
        ({"watchdog_timeout": -0.1}, "watchdog_timeout must be finite and >= 0"),
    ],
)
def test_bad_config(kw, match) -> None:
    with pytest.raises(ValueError, match=match):
        AxisConfig(**kw)
