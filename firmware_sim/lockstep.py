"""The controller against the emulated drives in simulated time.

``ddmr run --emulate`` runs both on the wall clock, so on a loaded host its
figures carry the scheduler's hiccups (late ticks, stale estimates). Here
the same pieces run in lock step instead: every loop period the emulated
axes advance (their velocity loop, when the robot file has one), the
encoders are read back as the bus would carry them (quantised, f32), the
odometry and the core's controller step run, and the commands go to the
axes as Set_Input_Vel frames built as :class:`ddmr.can.drivers.odrive.ODriveAxis`
builds them (gear and direction included). No supervision, no bus, no
threads: the same run gives the same figures on any machine, which is what
``docs/robots.md`` reports. The one idealisation: each estimate is read at
the tick it is taken, where a drive's 10 ms stream lags by up to a period.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import can

from ddmr import Controller, Trajectory
from ddmr.can.drivers.odrive.protocol import AxisState, ControlMode, InputMode, decode, encode
from ddmr.can.gearing import Gearing
from ddmr.can.odometry import Odometry
from ddmr.robotfile import RobotFile
from firmware_sim.drivers.odrive.axis import AxisSim
from firmware_sim.emulator import DEFAULT_START, Emulator
from firmware_sim.robot import emulator_config

__all__ = ["Tracking", "track"]


@dataclass(frozen=True)
class Tracking:
    """Position errors (m) of a lock-step run: the odometry's (what the
    controller sees) and the ground truth's, each against the reference.
    The RMS over the whole run is mostly the start's offset dying out;
    ``rms_truth_late``, over its second half, is the tracking once settled."""

    steps: int
    final_odometry: float
    rms_odometry: float
    final_truth: float
    rms_truth: float
    max_truth: float
    rms_truth_late: float


def _to(axis: AxisSim, msg: can.Message, t: float) -> None:
    axis.on_message(decode(msg), t)


def track(
    rf: RobotFile,
    trajectory: Trajectory,
    duration: float,
    *,
    start: Sequence[float] = DEFAULT_START,
    dynamics: bool | None = None,
    law: Any = None,
    dtype: str = "float64",
) -> Tracking:
    """Tracks ``trajectory`` for ``duration`` s with robot ``rf``'s drives
    emulated (``dynamics`` as :func:`~firmware_sim.robot.emulator_config`),
    with ``law`` (default: the file's) at the file's loop rate."""
    cfg = emulator_config(rf, start=start, dynamics=dynamics, watchdog_timeout=0.0)
    # The bus is never used: frames go to the axes by hand.
    bus = can.Bus(interface="virtual", channel=f"lockstep-{id(cfg)}")
    try:
        emu = Emulator(bus, cfg)
        sides = ((emu.right, Gearing(rf.gear_ratio, rf.right.direction)),
                 (emu.left, Gearing(rf.gear_ratio, rf.left.direction)))  # fmt: skip
        dt = 1.0 / rf.rate
        emu.start_clock(0.0)
        for axis, _ in sides:
            vel, passthrough = int(ControlMode.VELOCITY), int(InputMode.PASSTHROUGH)
            mode = encode(
                "Set_Controller_Mode", axis.node, control_mode=vel, input_mode=passthrough
            )
            _to(axis, mode, 0.0)
            if rf.vel_limit is not None and rf.current_limit is not None:
                vl, cl = rf.vel_limit, rf.current_limit
                _to(axis, encode("Set_Limits", axis.node, vel_limit=vl, current_limit=cl), 0.0)
            _to(
                axis,
                encode("Set_Axis_State", axis.node, state=int(AxisState.CLOSED_LOOP_CONTROL)),
                0.0,
            )

        def wheel_turns(axis: AxisSim, g: Gearing) -> float:
            return g.wheel_turns(decode(axis.encoder_estimates()).fields["pos"])

        ctl = Controller(rf.robot, law if law is not None else rf.law(), trajectory, dt, dtype)
        odo = Odometry(rf.robot, tuple(start))
        steps = round(duration * rf.rate)
        sum_o = sum_t = max_t = sum_late = 0.0
        e_o = e_t = math.nan
        for k in range(steps):
            t = k * dt
            emu.advance(t)
            q = odo.update(*(wheel_turns(a, g) for a, g in sides))
            out = ctl.step(q, t)
            x, y, _ = emu.pose
            e_o = math.hypot(float(out.e[0]), float(out.e[1]))
            e_t = math.hypot(x - out.q_ref[0], y - out.q_ref[1])
            sum_o += e_o * e_o
            sum_t += e_t * e_t
            max_t = max(max_t, e_t)
            if 2 * k >= steps:
                sum_late += e_t * e_t
            for (axis, g), w in zip(sides, out.wheel):
                cmd = g.motor_vel(w, dtype)
                _to(axis, encode("Set_Input_Vel", axis.node, vel=cmd, torque_ff=0.0), emu.sim_t)
        return Tracking(
            steps=steps,
            final_odometry=e_o,
            rms_odometry=math.sqrt(sum_o / steps),
            final_truth=e_t,
            rms_truth=math.sqrt(sum_t / steps),
            max_truth=max_t,
            rms_truth_late=math.sqrt(sum_late / (steps - steps // 2)),
        )
    finally:
        bus.shutdown()
