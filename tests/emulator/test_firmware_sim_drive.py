"""The emulated drive's velocity loop against closed forms.

Truths: constant acceleration under a clamped torque (exact for the
semi-implicit Euler the loop uses), the second-order step response of a
PI loop on a pure inertia (continuous closed form, to the discretisation
error of ODrive's 8 kHz loop), and a PI loop's zero steady-state error under
a constant load.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from firmware_sim.drive import INTEGRATOR_DECAY, DriveConfig, VelocityLoop


def test_a_large_step_accelerates_at_the_torque_limit():
    cfg = DriveConfig()
    loop = VelocityLoop(cfg)
    a = cfg.max_torque / (2 * math.pi * cfg.inertia)  # turn/s²
    n = 50  # 6.25 ms, to 4 turn/s: the torque asked for, Kp·(10 − 4) = 1 Nm, exceeds 0.4
    for k in range(1, n + 1):
        loop.step(10.0, cfg.substep)
        assert loop.limited and loop.torque == cfg.max_torque
        assert loop.vel == pytest.approx(a * k * cfg.substep, rel=1e-12)
    # ODrive's anti-windup: the integrator only decays while limited.
    assert loop.integrator == 0.0
    loop.integrator = 1.0
    loop.step(10.0, cfg.substep)
    assert loop.integrator == INTEGRATOR_DECAY


def test_a_small_step_follows_the_pi_loops_closed_form():
    # J'·ω̈ + Kp·ω̇ + Ki·ω = Ki·Δ (J' = 2π·J in Nm per turn/s²), from rest:
    # ω(t) = Δ·(1 − e^(−σt)(cos ω_d t + ((σ − Kp/J')/ω_d) sin ω_d t)) for the
    # underdamped case, with σ = Kp/(2J'), ω_d = sqrt(Ki/J' − σ²).
    cfg = DriveConfig(rotor_inertia=8e-3)  # underdamped: Ki/J' > (Kp/2J')²
    kp, ki, jp = cfg.vel_gain, cfg.vel_integrator_gain, 2 * math.pi * cfg.inertia
    sigma = kp / (2 * jp)
    wd = math.sqrt(ki / jp - sigma * sigma)
    delta = 0.05  # turn/s: torque kp·Δ ≈ 0.008 Nm, far below the 0.4 Nm limit
    loop = VelocityLoop(cfg)
    dt = 0.001
    t = np.arange(1, 10_001) * dt
    sim = np.array([loop.step(delta, dt) for _ in t])
    assert not loop.limited
    exact = delta * (
        1 - np.exp(-sigma * t) * (np.cos(wd * t) + ((sigma - kp / jp) / wd) * np.sin(wd * t))
    )
    # Euler at 8 kHz: error of order h·(Kp/J') relative to Δ.
    assert np.abs(sim - exact).max() < 5 * cfg.substep * (kp / jp) * delta
    assert sim[-1] == pytest.approx(delta, rel=1e-3)


def test_the_integrator_holds_the_speed_under_a_constant_load():
    cfg = DriveConfig(rotor_inertia=2e-3)
    loop = VelocityLoop(cfg)
    load = 0.1  # Nm, a quarter of the torque limit
    for _ in range(20_000):  # 20 s
        loop.step(1.0, 0.001, load=load)
    assert loop.vel == pytest.approx(1.0, abs=1e-6)
    assert loop.torque == pytest.approx(load, abs=1e-6)


def test_the_gearbox_reflects_the_wheel_inertia_by_its_square():
    direct = DriveConfig(wheel_inertia=0.02, gear_ratio=1.0)
    geared = DriveConfig(wheel_inertia=0.02, gear_ratio=10.0)
    assert direct.inertia == pytest.approx(1e-4 + 0.02)
    assert geared.inertia == pytest.approx(1e-4 + 0.02 / 100)


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"vel_gain": 0.0}, "vel_gain must be finite and > 0"),
        ({"current_limit": math.inf}, "current_limit must be finite and > 0"),
        ({"gear_ratio": -10.0}, "gear_ratio must be finite and > 0"),
        ({"vel_integrator_gain": -1.0}, "vel_integrator_gain must be finite and >= 0"),
        ({"wheel_inertia": math.nan}, "wheel_inertia must be finite and >= 0"),
    ],
)
def test_bad_drive_settings_are_refused_by_name(kw, message):
    with pytest.raises(ValueError, match=message):
        DriveConfig(**kw)


# --- the emulated axis and robot with drive dynamics, gearbox and mirrored motors -------


def _armed(axis, vel: float):
    from ddmr.can.drivers.odrive.protocol import AxisState, ControlMode, InputMode

    axis.axis_state = AxisState.CLOSED_LOOP_CONTROL
    axis.control_mode = ControlMode.VELOCITY_CONTROL
    axis.input_mode = InputMode.PASSTHROUGH
    axis.input_vel = vel
    return axis


def test_an_axis_with_dynamics_lags_its_command_and_then_follows_it():
    from firmware_sim.drivers.odrive.axis import AxisConfig, AxisSim

    cfg = DriveConfig(rotor_inertia=1e-3)
    axis = _armed(AxisSim(0, AxisConfig(watchdog_timeout=0.0, drive=cfg)), 1.0)
    instant = _armed(AxisSim(1, AxisConfig(watchdog_timeout=0.0)), 1.0)
    vels = []
    trails = []
    for k in range(5000):  # 5 s of 1 ms ticks
        axis.step(k * 0.001, 0.001)
        instant.step(k * 0.001, 0.001)
        vels.append(axis.vel)
        if k % 250 == 0:
            trails.append((instant.pos - axis.pos, axis.loop.integrator))
    # After one tick the shaft has gained at most what the torque limit allows...
    a = cfg.max_torque / (2 * math.pi * cfg.inertia)
    assert 0 < vels[0] <= a * 0.001
    assert instant.vel == 1.0  # ...where without dynamics it is at the command at once.
    assert vels[-1] == pytest.approx(1.0, abs=1e-3)
    # The position is the integral of the shaft's own velocity, not of the
    # command: it trails the instant axis by ∫(command − velocity)dt, which a
    # PI loop holds in its integrator as Ki·∫e (to one substep's sum).
    assert max(t for t, _ in trails) > 0.01  # it does trail, by centimetres of turn
    for trail, integrator in trails:
        assert trail == pytest.approx(integrator / cfg.vel_integrator_gain, abs=2e-4)


def test_gearbox_and_a_mirrored_motor_reach_the_wheels():
    import can

    from firmware_sim.emulator import Emulator, make_config

    bus = can.Bus(interface="virtual", channel="drive-gear")
    try:
        emu = Emulator(
            bus,
            make_config(
                start=(0.0, 0.0, 0.0),
                gear_ratio=10.0,
                directions=(1, -1),
                watchdog_timeout=0.0,
                vel_limit=20.0,
            ),
        )
        for axis in (emu.right, emu.left):
            _armed(axis, 10.0)  # both motors +10 turn/s: 1 wheel turn/s each...
        emu.start_clock(0.0)
        emu.advance(1.0)
    finally:
        bus.shutdown()
    # ...but the left motor is mirrored: its wheel turns backwards, and the
    # robot spins in place, θ = r·(2π + 2π)/(2b) over 1 s.
    r, b = emu.truth.robot.wheel_radius, emu.truth.robot.half_track
    x, y, theta = emu.pose
    assert abs(x) < 1e-12 and abs(y) < 1e-12
    assert theta == pytest.approx(r * 4 * math.pi / (2 * b), rel=1e-9)
    assert emu.right.pos == pytest.approx(10.0) and emu.left.pos == pytest.approx(10.0)


def test_bad_gear_and_directions_are_refused():
    from firmware_sim.emulator import make_config

    with pytest.raises(ValueError, match=r"^gear_ratio must be finite and > 0, got 0"):
        make_config(gear_ratio=0.0)
    with pytest.raises(ValueError, match=r"^directions must be two of 1 or -1"):
        make_config(directions=(1, 0))
