"""Emulator and controller as two processes over a real SocketCAN vcan bus."""

from __future__ import annotations

import subprocess
import time
from pathlib import Path

import cantools
import numpy as np
import pytest

from ddmr import Robot
from ddmr.can.drivers.odrive.protocol import DBC_PATH
from ddmr.can.presets import preset

from .helpers import (
    candump,
    columns,
    ddmr,
    parse_candump,
    stop,
    stop_candump,
    truth_at,
    wait_for_heartbeats,
)

pytestmark = pytest.mark.vcan

#: Set_Input_Vel ids of the default nodes: left 0 (0x00D), right 1 (0x02D).
SET_VEL = {0x00D: "left", 0x02D: "right"}


def test_figure_eight_tracks_over_vcan_and_candump_sees_100_hz(
    tmp_path: Path, channel: str, can_utils: None, report
) -> None:
    """The robot, moved only by frames on vcan0, ends within 2 cm of the
    reference (ground truth, encoder quantised at 8192 counts/turn); candump
    sees Set_Input_Vel at 100 Hz on both nodes, with the values the controller
    logged (decoded by cantools from the DBC)."""
    gt_log, run_log = tmp_path / "truth.csv", tmp_path / "run.csv"
    # The drives' watchdog at 1 s, not 0.2 s: this test is about tracking and
    # the frames on the wire; on a loaded host UML can stall a process for a
    # few hundred ms, and the watchdog's own behaviour has its test below.
    emu = ddmr(
        "emulate", "--interface", "socketcan", "--channel", channel, "--encoder-cpr", "8192",
        "--watchdog-timeout", "1.0", "--log", str(gt_log), log=tmp_path / "emulate.out",
    )  # fmt: skip
    dump = candump(channel, "00D:7FF,02D:7FF", tmp_path / "set_vel.candump")
    try:
        wait_for_heartbeats(channel, (0, 1))
        ctl = ddmr(
            "run", "--interface", "socketcan", "--channel", channel,
            "--trajectory", "figure-eight", "--duration", "30", "--log", str(run_log), "--quiet",
            log=tmp_path / "run.out",
        )  # fmt: skip
        rc = ctl.wait(120)
        out = (tmp_path / "run.out").read_text()
        assert rc == 0, out
    finally:
        stop(emu)
        dumped = stop_candump(dump, tmp_path / "set_vel.candump")

    run = columns(run_log)
    gt = columns(gt_log)
    # Ground truth at each control step's time against the reference there.
    x, y = truth_at(gt, run["mono"])
    err = np.hypot(x - run["x_ref"], y - run["y_ref"])
    last = slice(-100, None)
    report(
        "figure_eight_vcan",
        final_position_error_m=float(err[-1]),
        max_error_last_second_m=float(err[last].max()),
        rms_error_after_5s_m=float(np.sqrt(np.mean(err[500:] ** 2))),
        steps=len(err),
    )
    # Steps k = 0 … 2999 at t = k·10 ms; a tick is skipped only if the loop
    # fell a whole period behind, and how many that is depends on the host's
    # load (UML's slow syscalls), so only the bounds are asserted: every row
    # is a step on the 10 ms grid, and the run went on to its last second.
    n = len(err)
    k = np.asarray(run["t"]) / 0.01
    assert 0 < n <= 3000 and np.allclose(k, np.round(k), rtol=0, atol=1e-6), n
    assert 29.0 < run["t"][-1] <= 29.99 + 1e-9, run["t"][-1]
    assert err[0] > 0.05  # it started off the reference (1.1, 0.8) vs (1.1, 0.9)...
    assert err[-1] < 0.02  # ...and ends within 2 cm of it
    assert err[last].max() < 0.02
    # The reference in the log is the trajectory's own.
    traj = preset("figure-eight")
    assert np.allclose([traj.sample(t)[0] for t in run["t"][::250]], run["x_ref"][::250])

    frames = parse_candump(dumped)
    db = cantools.database.load_file(DBC_PATH)
    by_id: dict[int, list[tuple[float, float]]] = {i: [] for i in SET_VEL}
    for ts, ident, data in frames:
        msg = db.get_message_by_frame_id(ident)
        vel = db.decode_message(ident, data)["Input_Vel"]
        assert msg.name.endswith("Set_Input_Vel")
        by_id[ident].append((ts, vel))
    for ident, side in SET_VEL.items():
        ts = np.array([t for t, _ in by_id[ident]])
        vel = np.array([v for _, v in by_id[ident]], dtype=np.float32)
        # Zeros at start-up (one, then one every 20 ms while arming waits for
        # the drives' word), one command per loop step, one zero at shutdown.
        startup = len(ts) - n - 1
        assert startup >= 1, (side, len(ts), n)
        assert not vel[:startup].any() and vel[-1] == 0
        ts, vel = ts[startup - 1 :], vel[startup - 1 :]
        period = np.median(np.diff(ts[1:-1]))
        report(f"candump_{side}", frames=len(ts), median_period_s=float(period))
        assert abs(period - 0.01) < 0.001
        # candump's values are the controller's commands, rad/s → rev/s, one
        # f32 rounding (nearest-even), bit for bit.
        sent = (np.asarray(run[f"w_{side}"]) / (2 * np.pi)).astype(np.float32)
        assert np.array_equal(vel[1:-1], sent)


def test_cansend_moves_an_emulated_wheel(tmp_path: Path, channel: str, can_utils: None) -> None:
    """Plain can-utils frames (no ddmr on the host side) arm node 0 and spin it."""
    gt_log = tmp_path / "truth.csv"
    emu = ddmr(
        "emulate", "--interface", "socketcan", "--channel", channel,
        "--watchdog-timeout", "0", "--log", str(gt_log), log=tmp_path / "emulate.out",
    )  # fmt: skip
    dump = candump(channel, "009:7FF", tmp_path / "encoder.candump")
    try:
        wait_for_heartbeats(channel, (0, 1))
        for frame in (
            "00B#0200000001000000",  # Set_Controller_Mode: VELOCITY, PASSTHROUGH
            "007#08000000",  # Set_Axis_State: CLOSED_LOOP_CONTROL
            "00D#0000803F00000000",  # Set_Input_Vel: 1.0 rev/s
        ):
            subprocess.run(["cansend", channel, frame], check=True)
        time.sleep(1.0)
        subprocess.run(["cansend", channel, "00D#0000000000000000"], check=True)
        time.sleep(0.2)
    finally:
        stop(emu)
        dumped = stop_candump(dump, tmp_path / "encoder.candump")
    db = cantools.database.load_file(DBC_PATH)
    est = [db.decode_message(i, d) for _, i, d in parse_candump(dumped)]
    vels = [e["Vel_Estimate"] for e in est]
    pos = [e["Pos_Estimate"] for e in est]
    assert 1.0 in vels  # the wheel ran at exactly the commanded 1 rev/s
    # The stop frame followed the start frame by at least 1 s of the
    # sender's time, and frames keep their order on the bus: at least about a
    # turn (how much more depends on how late cansend ran, so no upper bound).
    assert max(pos) - min(pos) > 0.9
    g = columns(gt_log)
    # Only the left wheel (node 0) turned: the robot pivoted clockwise about
    # its right wheel by r·(2π·turns)/(2b), a TurtleBot3 Burger's r and b.
    assert np.all(g["w_right"] == 0)
    turns = g["pos_left"][-1] - g["pos_left"][0]
    assert turns > 0.9
    burger = Robot.turtlebot3_burger()
    expected = -burger.wheel_radius * 2 * np.pi * turns / (2 * burger.half_track)
    assert g["theta"][-1] - g["theta"][0] == pytest.approx(expected, rel=1e-6)
