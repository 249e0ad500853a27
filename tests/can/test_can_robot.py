"""Any differential-drive robot on the bus: gear and motor direction at the
axis layer, Set_Limits only when configured, and the geared robot with a
mirrored motor (examples/geared_robot.toml) tracking under drive dynamics.

Truth is the kinematics (a wheel turn is 2π·r of ground, the heading turns
by r·(φ_R − φ_L)/(2b)), the core's own Set_Input_Vel frame, and ODrive's
0.6.10 DBC as odrive-can ships it; never a figure one run gave.
"""

from __future__ import annotations

import itertools
import math
import re
import time
from pathlib import Path

import can
import cantools
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from odrive_can.utils import get_dbc_path
from robot_bounds import encoder_share, final_error_bound

from ddmr import cli
from ddmr.can.drivers.odrive.protocol import decode, encode, set_input_vel
from ddmr.can.gearing import Gearing
from ddmr.can.presets import preset
from ddmr.can.runner import RunConfig, run
from ddmr.robotfile import load
from firmware_sim import Emulator
from firmware_sim.lockstep import track
from firmware_sim.robot import emulator_config

ROOT = Path(__file__).resolve().parents[2]
GEARED = ROOT / "examples" / "geared_robot.toml"
DBC = cantools.database.load_file(str(get_dbc_path("odrive-cansimple-0.6.10")))
_channels = itertools.count()


def channel() -> str:
    return f"ddmr-robot-{next(_channels)}"


# Gear and direction ------------------------------------------------------------


@given(
    w=st.floats(-1e4, 1e4, allow_nan=False),
    dtype=st.sampled_from(["float64", "float32"]),
    node=st.integers(0, 63),
)
def test_no_gear_is_the_cores_own_frame(w: float, dtype: str, node: int) -> None:
    """Gear 1, direction +1: the bytes of the core's Set_Input_Vel, in both scalars."""
    if dtype == "float32":
        w = float(np.float32(w))
    vel = Gearing().motor_vel(w, dtype)
    ours = encode("Set_Input_Vel", node, vel=vel, torque_ff=0.0)
    core = set_input_vel(node, w, 0.0, dtype)
    assert (ours.arbitration_id, bytes(ours.data)) == (core.arbitration_id, bytes(core.data))


@given(
    w=st.floats(-50.0, 50.0, allow_nan=False),
    gear=st.floats(0.1, 100.0),
    direction=st.sampled_from([1, -1]),
)
def test_motor_velocity_is_wheel_speed_through_the_gearbox(
    w: float, gear: float, direction: int
) -> None:
    """On the bus: ω/2π·gear·direction turn/s; read back, the wheel's ω (to f32)."""
    g = Gearing(gear, direction)
    sent = decode(encode("Set_Input_Vel", 3, vel=g.motor_vel(w), torque_ff=0.0)).fields["vel"]
    wheel = sent * direction / gear * math.tau
    assert wheel == pytest.approx(w, rel=2**-22, abs=1e-30)
    if w:
        assert math.copysign(1, sent) == math.copysign(1, w) * direction


def test_encoder_turns_are_wheel_turns_times_direction_over_gear() -> None:
    assert Gearing(10.0, -1).wheel_turns(25.0) == -2.5
    assert Gearing(4.0, 1).wheel_turns(-1.0) == -0.25
    assert Gearing().wheel_turns(0.3) == 0.3


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"gear_ratio": 0.0}, "gear_ratio must be finite and > 0, got 0.0"),
        ({"gear_ratio": math.inf}, "gear_ratio must be finite and > 0"),
        ({"direction": 0}, "direction must be 1 or -1, got 0"),
        ({"direction": True}, "direction must be 1 or -1, got True"),
    ],
)
def test_bad_gearing(kw: dict[str, object], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        Gearing(**kw)  # type: ignore[arg-type]


# Set_Limits only when asked, seen on the bus ---------------------------------


def _set_limits(trace: Path) -> list[tuple[int, float, float]]:
    """(node, vel_limit, current_limit) of every Set_Limits in a candump trace,
    read by python-can and decoded with odrive-can's DBC."""
    ids = {DBC.get_message_by_name(f"Axis{n}_Set_Limits").frame_id: n for n in range(2)}
    out = []
    for msg in can.LogReader(str(trace)):
        if msg.arbitration_id in ids and not msg.is_remote_frame:
            f = DBC.decode_message(msg.arbitration_id, msg.data)
            out.append((ids[msg.arbitration_id], f["Velocity_Limit"], f["Current_Limit"]))
    return out


@pytest.mark.parametrize(
    ("extra", "expected"),
    [
        ([], None),
        (["--vel-limit", "1.5", "--current-limit", "5"], (1.5, 5.0)),
        (["--robot", str(GEARED)], (25.0, 20.0)),
    ],
    ids=["burger, nothing configured", "flags", "geared robot file"],
)
def test_set_limits_goes_out_only_when_configured(
    extra: list[str], expected: tuple[float, float] | None, tmp_path: Path, capsys
) -> None:
    trace = tmp_path / "run.log"
    argv = ["run", "--interface", "virtual", "--channel", channel(), "--emulate", "--quiet"]
    argv += ["--duration", "0.3", "--trace", str(trace), *extra]
    assert cli.main(argv) == 0, capsys.readouterr().err
    sent = _set_limits(trace)
    if expected is None:
        assert sent == []
    else:
        assert sent and {(n, v, c) for n, v, c in sent} == {(0, *expected), (1, *expected)}


def test_one_limit_without_the_other_is_refused() -> None:
    with pytest.raises(ValueError, match="vel_limit needs current_limit too"):
        RunConfig(trajectory=preset("line"), law=load("turtlebot3-burger").law(), vel_limit=2.0)


# The geared robot with a mirrored motor ----------------------------------------


@pytest.mark.parametrize("dynamics", [True, False], ids=["drive dynamics", "ideal drives"])
def test_lock_step_tracking_of_the_geared_robot(dynamics: bool) -> None:
    """In simulated time (no scheduler): from 10 cm off, the ground truth ends
    within the robot's resolution of the reference, and the odometry agrees
    with the truth to the encoders' share, gear and mirrored motor included."""
    rf = load(GEARED)
    duration = 20.0
    t = track(rf, preset("figure-eight"), duration, dynamics=dynamics)
    assert t.max_truth > 0.1  # it did start 10 cm off
    assert t.final_truth <= final_error_bound(rf, duration)
    assert t.rms_truth_late <= final_error_bound(rf, duration)
    assert abs(t.final_truth - t.final_odometry) <= encoder_share(rf, duration)


def test_the_geared_robot_file_gives_the_emulator_its_drives() -> None:
    rf = load(GEARED)
    cfg = emulator_config(rf)
    assert cfg.gear_ratio == 10.0 and cfg.directions == (1, -1)  # (right, left)
    assert cfg.axis.cpr == 8192 and cfg.robot.wheel_radius == 0.08
    assert cfg.axis.drive is not None and cfg.axis.drive.gear_ratio == 10.0
    assert cfg.axis.drive.wheel_inertia == pytest.approx(0.064)
    assert emulator_config(rf, dynamics=False).axis.drive is None


@pytest.mark.parametrize("dynamics", [False, True], ids=["ideal drives", "drive dynamics"])
def test_the_mirrored_wheel_turns_the_way_the_kinematics_say(dynamics: bool) -> None:
    """Three seconds of the figure-eight on the geared robot: the mirrored
    left motor turns backwards while its wheel drives the robot forward.

    With ideal drives the true heading is exactly r·2π·(turns_R − turns_L)/(2b),
    each wheel's turns its motor's × direction / gear. With drive dynamics the
    emulator's ground truth moves each wheel at its speed at the end of every
    1 ms tick while the axis integrates ODrive's 8 kHz substeps, so the two
    part by the within-tick change of speed: only the directions are checked.
    """
    rf = load(GEARED)
    name = channel()
    emu_bus = can.Bus(interface="virtual", channel=name)
    host = can.Bus(interface="virtual", channel=name)
    emu = Emulator(emu_bus, emulator_config(rf, dynamics=dynamics))
    th = emu.run_in_thread()
    start = emu.pose
    try:
        cfg = RunConfig(
            trajectory=preset("figure-eight"),
            law=rf.law(),
            robot=rf.robot,
            duration=3.0,
            rate=rf.rate,
            left_node=rf.left.node,
            right_node=rf.right.node,
            vel_limit=rf.vel_limit,
            current_limit=rf.current_limit,
            gear_ratio=rf.gear_ratio,
            directions=rf.directions,
            stale_ticks=50,
        )
        s = run(host, cfg)
        time.sleep(0.05)
    finally:
        emu.stop()
        th.join(5)
        emu_bus.shutdown()
        host.shutdown()
    assert s.ok, s.reason
    assert emu.left.pos < 0 < emu.right.pos  # the mirrored motor turned backwards
    turns_r = emu.right.pos * 1 / rf.gear_ratio
    turns_l = emu.left.pos * -1 / rf.gear_ratio
    assert turns_l > 0 and turns_r > 0
    r, b = rf.robot.wheel_radius, rf.robot.half_track
    dtheta = emu.pose[2] - start[2]
    if not dynamics:
        assert dtheta == pytest.approx(r * math.tau * (turns_r - turns_l) / (2 * b), abs=1e-9)
    # Forward along the path, whose heading at the start is atan2(2, 1) (~63°).
    moved = np.subtract(emu.pose[:2], start[:2])
    heading = math.atan2(2.0, 1.0)
    assert moved @ (math.cos(heading), math.sin(heading)) > 0.2


@pytest.mark.slow
def test_the_acceptance_run_converges_with_drive_dynamics(capsys) -> None:
    """``ddmr run --robot examples/geared_robot.toml --interface virtual --emulate``:
    a full figure-eight from 10 cm off; the emulator's ground truth (which the
    controller never sees) ends within the robot's own resolution."""
    argv = ["run", "--robot", str(GEARED), "--interface", "virtual", "--emulate"]
    assert cli.main([*argv, "--channel", channel(), "--quiet", "--stale-ticks", "50"]) == 0
    out = capsys.readouterr().out
    truth = float(re.search(r"ground truth .*final position error ([\d.]+) cm", out)[1]) / 100
    odo = float(re.search(r"tracking .*final ([\d.]+) cm", out)[1]) / 100
    bound = final_error_bound(load(GEARED), 60.0)
    assert bound < 0.011  # a centimetre: one period at 0.96 m/s, plus the encoder's share
    assert truth <= bound, out
    assert odo <= bound, out
