"""The controller and the emulator in one process over python-can's virtual
bus: the SocketCAN suite's behaviour, quickly. Runs are real-time but short;
checks use the emulator's ground truth, never wall-clock speed."""

from __future__ import annotations

import itertools
import math
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import can
import numpy as np
import pytest

from ddmr import Gains, Robot
from ddmr.can.axis import AxisBus
from ddmr.can.drivers.odrive.protocol import AxisError, AxisState, ControlMode, InputMode, encode
from ddmr.can.logs import LineLog, read_log
from ddmr.can.presets import preset
from ddmr.can.runner import LOG_COLUMNS, RunConfig, RunError, run
from firmware_sim import Emulator, make_config

_channels = itertools.count()


@pytest.fixture
def channel() -> str:
    return f"ddmr-test-{next(_channels)}"


@contextmanager
def emulator(channel: str, **kw) -> Iterator[Emulator]:
    bus = can.Bus(interface="virtual", channel=channel)
    emu = Emulator(bus, make_config(**kw))
    th = emu.run_in_thread()
    try:
        yield emu
    finally:
        emu.stop()
        th.join(5)
        bus.shutdown()


@contextmanager
def host(channel: str) -> Iterator[can.BusABC]:
    bus = can.Bus(interface="virtual", channel=channel)
    try:
        yield bus
    finally:
        bus.shutdown()


def config(duration: float, traj: str = "figure-eight", **kw) -> RunConfig:
    return RunConfig(
        trajectory=preset(traj), law=Gains.scheduled(0.9, 85.0), duration=duration, **kw
    )


def truth_error(emu: Emulator, ref: tuple[float, float, float]) -> float:
    x, y, _ = emu.pose
    return math.hypot(x - ref[0], y - ref[1])


@pytest.mark.slow
def test_tracks_the_figure_eight_from_an_offset_start(channel: str, tmp_path: Path) -> None:
    with emulator(channel) as emu, host(channel) as bus:
        with LineLog(tmp_path / "run.csv", LOG_COLUMNS) as log:
            s = run(bus, config(6.0), log)
        # The robot stops at the end: the last command held one period.
        time.sleep(0.05)
        assert emu.left.axis_state == emu.right.axis_state == AxisState.IDLE
        assert emu.left.vel == emu.right.vel == 0.0
    assert s.ok, s.reason
    assert s.steps + s.timing.skipped == 600
    rows = read_log(tmp_path / "run.csv")
    assert len(rows["t"]) == s.steps
    e0 = math.hypot(rows["e1"][0], rows["e2"][0])
    assert e0 > 0.05  # started 10 cm off the reference
    # Ground truth, which the controller never saw, ends on the reference.
    ref = preset("figure-eight").sample(s.t_end)
    assert truth_error(emu, ref[:3]) < 0.02
    assert s.final_error < 0.02
    assert s.counters.malformed == 0 and s.counters.tx_errors == 0


@pytest.mark.slow
def test_survives_lost_late_and_malformed_frames(channel: str) -> None:
    """10 % of frames lost each way, 3 ms added latency, and a babbling node
    sending junk: the run finishes on the reference and counts what happened."""
    stop = threading.Event()
    rounds = 0

    def babble() -> None:
        nonlocal rounds
        with host(channel) as junk:
            # From the first wheel command on: the loop is reading the bus.
            deadline = time.monotonic() + 10.0
            while emu.right.vel == 0.0 and time.monotonic() < deadline:
                time.sleep(0.005)
            for k in itertools.count():
                if stop.is_set():
                    return
                junk.send(can.Message(arbitration_id=0x009, data=b"\1\2\3", is_extended_id=False))
                junk.send(can.Message(arbitration_id=0x1234567, data=b"\0" * 8))
                junk.send(can.Message(arbitration_id=0x3E1, data=bytes(8), is_extended_id=False))
                rounds += 1
                time.sleep(0.02 if k % 2 else 0.01)

    with emulator(channel, drop=0.1, delay=0.003, seed=3) as emu, host(channel) as bus:
        t = threading.Thread(target=babble, daemon=True)
        t.start()
        try:
            s = run(bus, config(5.0, "circle", stale_ticks=50))
        finally:
            stop.set()
            t.join(2)
    assert s.ok, s.reason
    # The junk frames the babbler sent while the loop ran are counted, two
    # malformed (a short frame, an extended id) and one of another node per
    # round; those sent while the run was shutting down are not, and how many
    # that is depends on the scheduler, hence the lower bound of 80 %.
    assert rounds > 10
    assert 1.6 * rounds <= s.counters.malformed <= 2 * rounds
    assert 0.8 * rounds <= s.counters.foreign <= rounds
    # 10 % of the emulator's frames are lost each way (seeded): some encoder
    # estimates never arrive, and odometry holds over those ticks.
    assert s.stale > 0 and emu.dropped > 0 and emu.counters.malformed > 0
    ref = preset("circle").sample(s.t_end)
    assert truth_error(emu, ref[:3]) < 0.03


def test_startup_fails_clearly_without_drives(channel: str) -> None:
    expected = r"no heartbeat within 0.3 s from right \(node 1\), left \(node 0\)"
    with host(channel) as bus:
        with pytest.raises(RunError, match=expected):
            run(bus, config(1.0, startup_timeout=0.3))


def test_an_axis_error_aborts_the_run_and_both_axes_stop(channel: str) -> None:
    with emulator(channel) as emu, host(channel) as bus, host(channel) as other:
        sent = threading.Event()

        def estop_once_moving() -> None:
            # Another node e-stops the right axis once the run is under way.
            deadline = time.monotonic() + 10.0
            while emu.right.vel == 0.0 and time.monotonic() < deadline:
                time.sleep(0.01)
            other.send(encode("Estop", 1))
            sent.set()

        t = threading.Thread(target=estop_once_moving, daemon=True)
        t.start()
        s = run(bus, config(5.0))
        t.join(10)
        time.sleep(0.05)
        assert emu.left.axis_state == emu.right.axis_state == AxisState.IDLE
        assert emu.left.vel == emu.right.vel == 0.0
    assert sent.is_set() and not s.ok
    assert "right (node 1)" in s.reason and "ESTOP_REQUESTED" in s.reason
    assert 0 < s.steps < 500  # it had started, and it did not run to the end


def test_a_stop_request_ends_the_run_like_ctrl_c(channel: str) -> None:
    stop = threading.Event()
    with emulator(channel) as emu, host(channel) as bus:

        def stop_once_moving() -> None:
            # The request comes once the wheels turn, however long arming took.
            deadline = time.monotonic() + 10.0
            while emu.left.pos <= 0.0 and time.monotonic() < deadline:
                time.sleep(0.01)
            stop.set()

        threading.Thread(target=stop_once_moving, daemon=True).start()
        s = run(bus, config(10.0, "line"), stop=stop)
        time.sleep(0.05)
        assert emu.left.axis_state == emu.right.axis_state == AxisState.IDLE
        assert emu.left.vel == 0.0 and emu.left.pos > 0  # it had moved
    assert s.reason == "interrupted"


def test_watchdog_stops_both_wheels_when_commands_stop(channel: str) -> None:
    """A host that arms the axes and then goes silent (a killed controller)."""
    with emulator(channel, watchdog_timeout=0.1) as emu, host(channel) as bus:
        ab = AxisBus(bus)
        axes = [ab.axis(0), ab.axis(1)]
        assert ab.wait_for(lambda: all(a.heartbeat for a in axes), 2.0)
        for a in axes:
            a.set_controller_mode(ControlMode.VELOCITY, InputMode.PASSTHROUGH)
            a.set_axis_state(AxisState.CLOSED_LOOP_CONTROL)
        for _ in range(20):
            for a in axes:
                a.set_input_vel(3.0)
            ab.pump_until(ab.clock() + 0.01)
        assert emu.left.vel == emu.right.vel == pytest.approx(3.0 / (2 * math.pi))
        last = max(emu.left.last_feed, emu.right.last_feed)
        ab.pump_until(ab.clock() + 0.4)  # silence, but keep reading heartbeats
        for ax in (emu.left, emu.right):
            assert ax.axis_state == AxisState.IDLE and ax.vel == 0.0
            assert ax.disarm_time - last <= 0.1 + 0.002
        for a in axes:
            assert a.heartbeat.faults & AxisError.WATCHDOG_TIMER_EXPIRED
            assert a.heartbeat.idle


def test_raw_frames_move_a_wheel(channel: str) -> None:
    """Hand-made frames (as cansend would send) arm node 0 and spin it."""
    with emulator(channel, watchdog_timeout=0.0) as emu, host(channel) as bus:
        start = emu.pose
        for ident, data in (
            (0x00B, "0200000001000000"),
            (0x007, "08000000"),
            (0x00D, "0000803f00000000"),
        ):
            bus.send(
                can.Message(arbitration_id=ident, data=bytes.fromhex(data), is_extended_id=False)
            )
        # However the scheduler runs the emulator, its wheel turns at the
        # commanded 1 rev/s of its own sim time; wait for a third of a turn.
        deadline = time.monotonic() + 10.0
        while emu.left.pos < 0.3 and time.monotonic() < deadline:
            time.sleep(0.01)
    assert emu.left.vel == 1.0 and emu.right.vel == 0.0 and emu.right.pos == 0.0
    turned = emu.left.pos
    assert turned >= 0.3
    # Only the left wheel turned: the robot pivots about its right wheel,
    # clockwise by r·(2π·turned)/(2b) (the kinematics, not the clock).
    robot = emu.truth.robot
    dtheta = emu.pose[2] - start[2]
    assert dtheta == pytest.approx(-robot.wheel_radius * math.tau * turned / (2 * robot.half_track))


@pytest.mark.slow
def test_vel_ramp_mode_and_float32_controller(channel: str, tmp_path: Path) -> None:
    with emulator(channel, vel_ramp_rate=20.0) as emu, host(channel) as bus:
        log = LineLog(tmp_path / "run.jsonl", LOG_COLUMNS)
        s = run(bus, config(4.0, "line", input_mode=InputMode.VEL_RAMP, dtype="float32"), log)
        log.close()
        assert emu.left.input_mode == InputMode.VEL_RAMP
    assert s.ok, s.reason
    rows = read_log(tmp_path / "run.jsonl")
    assert set(rows) == set(LOG_COLUMNS) and len(rows["t"]) == s.steps
    ref = preset("line").sample(s.t_end)
    assert truth_error(emu, ref[:3]) < 0.02


@pytest.mark.slow
def test_wheel_radius_mismatch_shows_in_ground_truth_not_in_odometry(channel: str) -> None:
    with emulator(channel, radius_scale=(1.05, 1.05)) as emu, host(channel) as bus:
        s = run(bus, config(4.0, "line"))
    assert s.ok
    ref = preset("line").sample(s.t_end)
    # The odometry believes it is on the line; the real robot drove 5 % further.
    assert s.final_error < 0.005
    assert emu.pose[0] - ref[0] == pytest.approx(0.05 * (ref[0] - 1.1), rel=0.2)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"rate": 0.0}, r"rate must be in \[1, 1000\] Hz"),
        ({"left_node": 64}, r"left_node must be an integer in 0..=63"),
        ({"right_node": 0}, "right_node must be different from left_node"),
        ({"duration": -1.0}, "duration must be finite and > 0 s"),
        ({"start": (0.0, 0.0)}, "start must be a sequence of 3 finite numbers"),
        ({"input_mode": InputMode.TRAP_TRAJ}, "input_mode must be PASSTHROUGH or VEL_RAMP"),
    ],
)
def test_bad_run_config(kw, match) -> None:
    base = {"duration": 1.0}
    base.update(kw)
    with pytest.raises(ValueError, match=match):
        RunConfig(trajectory=preset("line"), law=Gains.scheduled(0.9, 85.0), **base)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"drop": 1.0}, r"drop must be in \[0, 1\)"),
        ({"dt": 0.1}, r"dt must be in \(0, 0.01\] s"),
        ({"left_node": 1}, "left_node and right_node must differ"),
        ({"radius_scale": (1.0, 0.0)}, "radius_scale must be two numbers > 0"),
    ],
)
def test_bad_emulator_config(kw, match) -> None:
    with pytest.raises(ValueError, match=match):
        Emulator(can.Bus(interface="virtual", channel="unused"), make_config(**kw))


def test_default_vel_limit_is_just_above_the_robot_wheel_limit() -> None:
    c = config(1.0)
    assert c.bus_vel_limit() == pytest.approx(
        1.05 * Robot.turtlebot3_burger().max_wheel_speed / (2 * np.pi)
    )
