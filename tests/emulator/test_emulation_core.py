"""The emulator's physics in the core (``ddmr.emulation``) against the Python
arithmetic it replaced, to the bit, and its GIL released during a tick.

Truths: the previous pure-Python velocity loop and plant, kept here verbatim
as the reference (the closed forms they obey are in
``tests/emulator/test_firmware_sim_drive.py``, which now runs on the core); and
CPython's GIL hand-over rules for the release.
"""

from __future__ import annotations

import math
import sys
import threading

import can
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ddmr
from ddmr import emulation
from firmware_sim.drive import DriveConfig, VelocityLoop
from firmware_sim.drivers.odrive.axis import AxisConfig, AxisSim
from firmware_sim.plant import GroundTruth

# --- the previous Python arithmetic, verbatim ---------------------------------------


class PythonLoop:
    """firmware_sim/drive.py's VelocityLoop.step before the core had it."""

    def __init__(self, c: DriveConfig):
        self.c = c
        self.vel = self.pos = self.integrator = self.torque = 0.0
        self.limited = False

    def step(self, vel_setpoint, dt, load=0.0, current_limit=None):
        c = self.c
        n = max(1, math.ceil(dt / c.substep - 1e-9))
        h = dt / n
        accel = 1.0 / (2.0 * math.pi * c.inertia)
        amps = c.current_limit if current_limit is None else current_limit
        t_max = amps * c.torque_constant
        for _ in range(n):
            v_err = vel_setpoint - self.vel
            torque = c.vel_gain * v_err + self.integrator
            self.limited = abs(torque) > t_max
            if self.limited:
                torque = math.copysign(t_max, torque)
                self.integrator *= 0.99
            else:
                self.integrator += (c.vel_integrator_gain * h) * v_err
            self.torque = torque
            self.vel += (torque - load) * accel * h
            self.pos += self.vel * h
        return self.vel


def python_advance(robot, q, scale, distance, w_right, w_left, dt):
    """firmware_sim/plant.py's GroundTruth.advance before the core had it."""
    if dt <= 0 or (w_right == 0.0 and w_left == 0.0):
        return q, distance
    v, w = ddmr.wheels_to_body(robot, (w_right * scale[0], w_left * scale[1]))
    return ddmr.unicycle_rk4(q, v, w, dt), distance + abs(float(v)) * dt


def bits(x: float) -> str:
    return float(x).hex()


def state(lp) -> tuple:
    return (bits(lp.vel), bits(lp.pos), bits(lp.integrator), bits(lp.torque), lp.limited)


# --- strategies -----------------------------------------------------------------------

positive = st.floats(1e-3, 1e2)
configs = st.builds(
    DriveConfig,
    vel_gain=st.floats(1e-3, 5.0),
    vel_integrator_gain=st.floats(0.0, 20.0),
    current_limit=st.floats(0.5, 60.0),
    torque_constant=st.floats(1e-3, 0.2),
    rotor_inertia=st.floats(1e-6, 1e-2),
    wheel_inertia=st.floats(0.0, 0.1),
    gear_ratio=st.floats(0.5, 50.0),
    substep=st.sampled_from([1 / 8000, 1 / 4000, 1e-4, 3.3e-4]),
)
commands = st.lists(
    st.tuples(
        st.floats(-60.0, 60.0),  # setpoint, turn/s
        st.sampled_from([0.0, 1e-4, 1 / 8000, 0.001, 0.0013, 0.01, 0.02]),  # dt
        st.floats(-0.5, 0.5),  # load, Nm
        st.one_of(st.none(), st.floats(0.1, 60.0)),  # current limit override
    ),
    min_size=1,
    max_size=40,
)


@settings(max_examples=150, deadline=None)
@given(configs, commands)
def test_the_core_loop_is_the_python_loop_to_the_bit(cfg, cmds):
    core, ref = VelocityLoop(cfg), PythonLoop(cfg)
    for sp, dt, load, amps in cmds:
        assert bits(core.step(sp, dt, load, amps)) == bits(ref.step(sp, dt, load, amps))
        assert state(core) == state(ref)


@settings(max_examples=150, deadline=None)
@given(
    st.tuples(st.floats(0.01, 0.2), st.floats(0.05, 0.5)),
    st.tuples(st.floats(-5, 5), st.floats(-5, 5), st.floats(-7, 7)),
    st.tuples(st.floats(0.8, 1.2), st.floats(0.8, 1.2)),
    st.lists(
        st.tuples(
            st.floats(-30, 30) | st.just(0.0),
            st.floats(-30, 30) | st.just(0.0),
            st.sampled_from([0.0, -0.001, 0.001, 0.01, 0.037, 0.5]),
        ),
        min_size=1,
        max_size=30,
    ),
)
def test_the_core_plant_is_the_python_plant_to_the_bit(geometry, start, scale, drives):
    robot = ddmr.Robot(*geometry)
    truth = GroundTruth(robot, start, scale)
    q, dist = np.array(start, dtype=np.float64), 0.0
    for wr, wl, dt in drives:
        truth.advance(wr, wl, dt)
        q, dist = python_advance(robot, q, scale, dist, wr, wl, dt)
        assert [bits(c) for c in truth.pose] == [bits(c) for c in q]
        assert bits(truth.distance) == bits(dist)


def _armed(axis: AxisSim, vel: float, ramp: bool) -> AxisSim:
    from ddmr.can.drivers.odrive.protocol import AxisState, ControlMode, InputMode

    axis.axis_state = AxisState.CLOSED_LOOP_CONTROL
    axis.control_mode = ControlMode.VELOCITY_CONTROL
    axis.input_mode = InputMode.VEL_RAMP if ramp else InputMode.PASSTHROUGH
    axis.input_vel = vel
    return axis


@settings(max_examples=40, deadline=None)
@given(
    st.booleans(),
    st.booleans(),
    st.sampled_from([1.0, 4.5]),
    st.sampled_from([(1, 1), (1, -1)]),
    st.lists(
        st.tuples(st.floats(-3, 3), st.floats(-3, 3), st.integers(1, 25), st.booleans()),
        min_size=1,
        max_size=12,
    ),
)
def test_a_drive_train_tick_is_both_axes_and_the_held_span_to_the_bit(
    dynamics, ramp, gear, directions, segments
):
    """Emulator.advance (both axes and the plant in one core call a tick)
    against each axis stepped on its own and the previous Python span merging."""
    from firmware_sim.emulator import Emulator, make_config

    kw = dict(watchdog_timeout=0.0, vel_limit=20.0, gear_ratio=gear, directions=directions)
    if dynamics:
        kw["drive"] = DriveConfig(rotor_inertia=2e-4)
    cfg = make_config(start=(0.1, -0.2, 0.3), **kw)
    bus = can.Bus(interface="virtual", channel="emulation-core-train")
    try:
        emu = Emulator(bus, cfg)
    finally:
        bus.shutdown()
    ref_r = AxisSim(cfg.right_node, cfg.axis)
    ref_l = AxisSim(cfg.left_node, cfg.axis)
    truth = GroundTruth(cfg.robot, cfg.start, cfg.radius_scale)
    k = math.tau / gear
    dr, dl = directions
    emu.start_clock(0.0)
    tick = cfg.dt
    ticks = 0
    for vr, vl, n, disarm in segments:
        for emu_axis, ref_axis, v in ((emu.right, ref_r, vr), (emu.left, ref_l, vl)):
            _armed(emu_axis, v, ramp)
            _armed(ref_axis, v, ramp)
            if disarm:
                emu_axis.axis_state = ref_axis.axis_state = 0  # IDLE: braked
        held, n_held = None, 0  # the span is counted in ticks: n_held·tick
        for _ in range(n):
            t = ticks * tick
            ref_r.step(t, tick)
            ref_l.step(t, tick)
            speeds = (ref_r.vel, ref_l.vel)
            if speeds != held:
                if held is not None and n_held * tick > 0:
                    truth.advance(held[0] * (dr * k), held[1] * (dl * k), n_held * tick)
                held, n_held = speeds, 0
            n_held += 1
            ticks += 1
        if held is not None and n_held * tick > 0:
            truth.advance(held[0] * (dr * k), held[1] * (dl * k), n_held * tick)
        emu.advance(ticks * tick)
        for a, b in ((emu.right, ref_r), (emu.left, ref_l)):
            assert (bits(a.vel), bits(a.pos), a.axis_error) == (bits(b.vel), bits(b.pos), 0)
            if dynamics:
                assert state(a.loop) == state(b.loop)
        assert [bits(c) for c in emu.pose] == [bits(c) for c in truth.pose]


def test_a_tick_releases_the_gil():
    """While one thread is inside DriveTrain.tick, another runs Python.

    Decided by the GIL's hand-over rules, not the clock (as
    ``test_simulate_releases_the_gil``): with the switch interval set far
    beyond the calls, the waiting main thread can take the GIL only when the
    worker gives it up of its own accord; ticks that release it let the main
    thread in while they still run, ticks that held it would let it in only
    when the worker thread ends, after ``done`` is set.
    """
    cfg = DriveConfig()
    right, left = VelocityLoop(cfg), VelocityLoop(cfg)
    truth = GroundTruth(ddmr.Robot.turtlebot3_burger(), (0.0, 0.0, 0.0))
    train = emulation.DriveTrain(right.core, left.core, truth.core, 1.0, (1, 1))
    inside, done = threading.Event(), threading.Event()

    def worker():
        inside.set()
        for k in range(40):  # each 10^5 substeps per axis
            train.tick(1.0 + k % 2, True, 10.0, -1.0, True, 10.0, 12.5)
        done.set()

    old = sys.getswitchinterval()
    sys.setswitchinterval(1000.0)
    try:
        th = threading.Thread(target=worker)
        th.start()
        inside.wait()
        ran_during_the_calls = not done.is_set()
        th.join()
    finally:
        sys.setswitchinterval(old)
    assert ran_during_the_calls, "the main thread ran only after the ticks returned"
    train.flush()
    assert truth.distance > 0  # the ticks moved the robot


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((math.nan, True, 10.0, 0.0, True, 10.0, 0.001), "right_setpoint must be finite"),
        ((0.0, True, 10.0, 0.0, True, 0.0, 0.001), "left_current_limit must be finite and > 0"),
        ((0.0, True, 10.0, 0.0, True, 10.0, -0.001), "dt must be finite, >= 0"),
        ((0.0, True, 10.0, 0.0, True, 10.0, 1e9), "dt must be finite, >= 0"),
    ],
)
def test_bad_tick_arguments_are_refused_by_name_and_change_nothing(args, message):
    loop = VelocityLoop()
    loop.step(1.0, 0.01)
    before = state(loop)
    truth = GroundTruth(ddmr.Robot.turtlebot3_burger(), (0.0, 0.0, 0.0))
    train = emulation.DriveTrain(loop.core, None, truth.core, 1.0, (1, 1))
    with pytest.raises(ValueError, match=message):
        train.tick(*args)
    assert state(loop) == before and truth.pose == (0.0, 0.0, 0.0)


def test_bad_drive_train_construction_is_refused_by_name():
    loop = VelocityLoop()
    truth = GroundTruth(ddmr.Robot.turtlebot3_burger(), (0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match=r"^left must be another VelocityLoop"):
        emulation.DriveTrain(loop.core, loop.core, truth.core, 1.0, (1, 1))
    with pytest.raises(ValueError, match=r"^directions\.left must be 1 or -1, got 0"):
        emulation.DriveTrain(None, None, truth.core, 1.0, (1, 0))
    with pytest.raises(ValueError, match=r"^gear_ratio must be finite and > 0"):
        emulation.DriveTrain(None, None, truth.core, 0.0, (1, 1))
    with pytest.raises(ValueError, match=r"^rotor_inertia must be finite and > 0"):
        emulation.VelocityLoop(
            vel_gain=1.0,
            vel_integrator_gain=0.0,
            torque_constant=0.04,
            rotor_inertia=0.0,
            wheel_inertia=0.0,
            gear_ratio=1.0,
            substep=1e-4,
        )


def test_an_axis_alone_is_unchanged_by_the_split_of_its_tick():
    # AxisSim.step is command + motion + moved; the axis with no drive model
    # turns at its setpoint at once, exactly.
    axis = _armed(AxisSim(0, AxisConfig(watchdog_timeout=0.0)), 1.5, False)
    for k in range(1000):
        axis.step(k * 0.001, 0.001)
    assert axis.vel == 1.5
    assert axis.pos == pytest.approx(1.5, rel=1e-12)
