"""The fault matrix (docs/fault-matrix.md), one test a row, on python-can's
``virtual`` bus: each fault is injected by a bus wrapper (frames dropped,
altered or refused), by another node on the bus, or in the emulator's own
stream, and the run must stop both axes with the fault's exit status.

Detection is asserted in loop steps (counted by the wrapper as the
controller's own Set_Input_Vel frames go out), with bounds derived from the
configured limits; the time from injection to both axes IDLE (emulator sim
time) is measured and reported, not asserted. Set DDMR_FAULT_REPORT to a
file to collect those figures as JSON lines.
"""

from __future__ import annotations

import errno
import itertools
import json
import math
import os
import re
import resource
import signal
import struct
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from unittest import mock

import can
import numpy as np
import pytest

from ddmr import Gains, outputs
from ddmr.can import runner as runner_module
from ddmr.can.drivers.odrive.protocol import (
    AxisError,
    AxisState,
    ControlMode,
    InputMode,
    decode,
    encode,
)
from ddmr.can.logs import LineLog, read_log
from ddmr.can.presets import preset
from ddmr.can.runner import LOG_COLUMNS, RunConfig, RunSummary, run
from ddmr.can.signals import stop_signals
from ddmr.can.supervision import Fault
from ddmr.can.trace import TracedBus
from firmware_sim import Emulator, make_config

_channels = itertools.count()
RIGHT, LEFT = 1, 0  #: default node ids

#: Real-time runs on the virtual bus, a second or more each: the full run has them.
pytestmark = pytest.mark.slow

RATE = 100.0


@pytest.fixture
def channel() -> str:
    return f"ddmr-fault-{next(_channels)}"


def record(name: str, **values: float) -> None:
    """A measured figure: printed, and appended to $DDMR_FAULT_REPORT if set."""
    print(f"{name}: {values}")
    path = os.environ.get("DDMR_FAULT_REPORT")
    if path:
        with open(path, "a") as f:
            f.write(json.dumps({"measure": name, **values}) + "\n")


# Fault injection ---------------------------------------------------------------

Hook = Callable[[can.Message], "can.Message | None"]


class FaultBus:
    """A python-can bus with hooks on the way out and in: a hook returns the
    frame (possibly altered), None to lose it silently, or raises (as
    python-can's ``send`` does when the kernel refuses a frame)."""

    def __init__(self, bus: can.BusABC):
        self.bus = bus
        self.on_send: list[Hook] = []
        self.on_recv: list[Hook] = []
        self.steps = 0  #: controller steps sent (Set_Input_Vel to the right axis once armed)
        self.at_step: dict[int, Callable[[], None]] = {}
        #: Set by :func:`rig` when ``arm`` returns: start-up's own zero
        #: velocities (it feeds the watchdogs while it waits) are not steps.
        self.armed = False

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        if self.armed and msg.arbitration_id == (RIGHT << 5 | 0x0D) and not msg.is_remote_frame:
            self.steps += 1
            action = self.at_step.pop(self.steps, None)
            if action is not None:
                action()
        out: can.Message | None = msg
        for hook in self.on_send:
            if out is None:
                break
            out = hook(out)
        if out is not None:
            self.bus.send(out, timeout)

    def recv(self, timeout: float | None = None) -> can.Message | None:
        msg = self.bus.recv(timeout)
        for hook in self.on_recv:
            if msg is None:
                break
            msg = hook(msg)
        return msg

    def shutdown(self) -> None:
        self.bus.shutdown()


def frame_of(msg: can.Message) -> tuple[int, str]:
    d = decode(msg)
    return d.node, d.name


class IdleClock:
    """Records the emulator's sim time when each axis is set IDLE (the end of
    every supervised stop), by wrapping its state requests."""

    def __init__(self, emu: Emulator):
        self.t: dict[int, float] = {}
        for node, ax in emu.axes.items():
            inner = ax._request_state

            def wrapped(state: int, t: float, node: int = node, inner=inner) -> None:
                inner(state, t)
                if state == AxisState.IDLE and node not in self.t:
                    self.t[node] = t

            ax._request_state = wrapped  # type: ignore[method-assign]

    def both(self) -> float:
        return max(self.t.values()) if len(self.t) == 2 else math.nan


@contextmanager
def rig(channel: str, **emu_kw) -> Iterator[tuple[Emulator, FaultBus, FaultBus, IdleClock]]:
    """The emulator (behind its own FaultBus) and the host's FaultBus."""
    emu_bus = FaultBus(can.Bus(interface="virtual", channel=channel))
    emu = Emulator(emu_bus, make_config(**emu_kw))  # type: ignore[arg-type]
    idle = IdleClock(emu)
    th = emu.run_in_thread()
    host = FaultBus(can.Bus(interface="virtual", channel=channel))
    arm = runner_module.arm

    def arm_then_count(*args: object, **kwargs: object) -> None:
        arm(*args, **kwargs)  # type: ignore[arg-type]
        host.armed = True

    try:
        with mock.patch.object(runner_module, "arm", arm_then_count):
            yield emu, emu_bus, host, idle
    finally:
        host.shutdown()
        emu.stop()
        th.join(5)
        emu_bus.shutdown()


@contextmanager
def other_node(channel: str) -> Iterator[can.BusABC]:
    bus = can.Bus(interface="virtual", channel=channel)
    try:
        yield bus
    finally:
        bus.shutdown()


def config(duration: float = 4.0, traj: str = "line", **kw) -> RunConfig:
    return RunConfig(
        trajectory=preset(traj), law=Gains.scheduled(0.9, 85.0), duration=duration, **kw
    )


class Injection:
    """Marks when a fault went in: the controller step and the emulator's clock."""

    def __init__(self) -> None:
        self.step: int | None = None
        self.t = math.nan

    def mark(self, step: int) -> None:
        self.step, self.t = step, time.monotonic()


def assert_stopped(emu: Emulator, s: RunSummary, fault: Fault) -> None:
    assert s.fault == fault, s
    assert s.exit_status == int(fault)
    assert s.stopped, "the heartbeats did not confirm IDLE"
    time.sleep(0.05)  # frames in flight
    for ax in (emu.left, emu.right):
        assert ax.axis_state == AxisState.IDLE and ax.vel == 0.0


def detection(name: str, inj: Injection, idle: IdleClock, s: RunSummary, **extra) -> float:
    """Records injection → both IDLE (sim time) and returns it."""
    dt = idle.both() - inj.t
    steps = s.steps - (inj.step or 0)
    record(name, injection_to_idle_s=dt, steps_after_injection=steps, **extra)
    return dt


# Stale encoder feedback --------------------------------------------------------


@pytest.mark.parametrize("nodes", [(RIGHT,), (RIGHT, LEFT)], ids=["one-wheel", "both"])
def test_frozen_encoder_stream_with_live_heartbeats_is_stale_feedback(
    channel: str, nodes: tuple[int, ...], tmp_path: Path
) -> None:
    n, at = 5, 100
    n_ticks = n
    frozen = threading.Event()
    inj = Injection()

    def freeze(msg: can.Message) -> can.Message | None:
        node, name = frame_of(msg)
        return (
            None if frozen.is_set() and name == "Get_Encoder_Estimates" and node in nodes else msg
        )

    with rig(channel) as (emu, emu_bus, host, idle):
        emu_bus.on_send.append(freeze)
        host.at_step[at] = lambda: (inj.mark(at), frozen.set())
        with LineLog(tmp_path / "run.csv", LOG_COLUMNS) as log:
            s = run(host, config(stale_ticks=n), log)
        assert_stopped(emu, s, Fault.STALE_FEEDBACK)
    # With both frozen, either may run out first (an estimate of the other in flight).
    names = ("right (node 1)",) if nodes == (RIGHT,) else ("right (node 1)", "left (node 0)")
    assert any(f"no encoder estimate from {n} for {n_ticks} ticks" in s.reason for n in names)
    rows = read_log(tmp_path / "run.csv")
    # In ticks: the row that took the last estimate, then n − 1 steps on the
    # same position; the n-th empty tick stops the run before its step. (It
    # may have started to count before the freeze, on a loaded host.)
    side = "pos_right" if "right" in s.reason else "pos_left"
    pos = np.asarray(rows[side][:-1])
    assert int(np.argmax(pos[::-1] != pos[-1])) == n
    # One estimate may have been on its way at the freeze.
    assert s.steps - at <= n + 1, s.steps
    detection(f"stale_{len(nodes)}_wheel", inj, idle, s, stale_ticks=n)
    assert len(rows["t"]) == s.steps + 1  # and the stop row, with the cause
    assert rows["status"][-1] == Fault.STALE_FEEDBACK and set(rows["status"][:-1]) == {0}
    assert rows["w_right"][-1] == rows["w_left"][-1] == 0


def test_a_healthy_run_with_latency_and_vel_ramp_never_trips(channel: str) -> None:
    """The defaults on a healthy run: 5 ms each way, VEL_RAMP at the
    emulator's 10 rev/s² (faster than the 1 rev/s² the follow window allows),
    the figure-eight's reversals and its 10 cm start offset."""
    with rig(channel, delay=0.005) as (_emu, _, host, _idle):
        s = run(host, config(6.0, "figure-eight", input_mode=InputMode.VEL_RAMP))
    assert s.ok, s.reason
    assert s.stopped


# Lost or overridden control mode ------------------------------------------------


def test_one_lost_set_controller_mode_at_startup_is_sent_again(channel: str) -> None:
    lost = []

    def lose_first_mode(msg: can.Message) -> can.Message | None:
        if frame_of(msg) == (RIGHT, "Set_Controller_Mode") and not lost:
            lost.append(msg)
            return None
        return msg

    with rig(channel) as (emu, _, host, _idle):
        host.on_send.append(lose_first_mode)
        s = run(host, config(2.0))
        assert emu.right.control_mode == ControlMode.VELOCITY
    assert lost and s.ok, s.reason
    assert emu.right.pos > 0.5  # the wheel drove: 2 s at about 0.48 rev/s


def test_one_lost_arming_request_is_sent_again(channel: str) -> None:
    lost = []

    def lose_first_arm(msg: can.Message) -> can.Message | None:
        if frame_of(msg) == (RIGHT, "Set_Axis_State") and not lost:
            lost.append(msg)
            return None
        return msg

    with rig(channel) as (_emu, _, host, _idle):
        host.on_send.append(lose_first_arm)
        s = run(host, config(1.0, startup_timeout=3.0))
    assert lost and s.ok, s.reason


def test_every_set_controller_mode_lost_is_a_wheel_not_following(channel: str) -> None:
    """The right drive stays in its power-on position control: armed, but
    holding still whatever velocity it is told."""

    def lose_mode(msg: can.Message) -> can.Message | None:
        return None if frame_of(msg) == (RIGHT, "Set_Controller_Mode") else msg

    cfg = config()
    ticks = cfg.limits().follow_ticks
    with rig(channel) as (emu, _, host, idle):
        host.on_send.append(lose_mode)
        inj = Injection()
        host.at_step[1] = lambda: inj.mark(0)  # the first command: the fault shows from here
        s = run(host, cfg)
        assert_stopped(emu, s, Fault.NOT_FOLLOWING)
    assert emu.right.control_mode == ControlMode.POSITION and emu.right.pos == 0.0
    assert "right (node 1) does not follow its command" in s.reason
    # The line's 0.48 rev/s is off by more than the 0.28 rev/s tolerance
    # from the first command on: ticks steps, one for the command to act.
    assert ticks <= s.steps <= ticks + 2, (s.steps, ticks)
    detection("mode_lost_at_startup", inj, idle, s, follow_ticks=ticks)


def test_another_node_switching_an_axis_to_position_control(channel: str) -> None:
    at = 100
    cfg = config()
    ticks = cfg.limits().follow_ticks
    inj = Injection()
    with rig(channel) as (emu, _, host, idle):

        def switch() -> None:
            inj.mark(at)
            # What another node's Set_Controller_Mode(POSITION, PASSTHROUGH)
            # does to a real drive. The emulator runs velocity control only
            # (it refuses that frame), so the switch is made in its state.
            emu.left.control_mode = ControlMode.POSITION

        host.at_step[at] = switch
        s = run(host, cfg)
        assert_stopped(emu, s, Fault.NOT_FOLLOWING)
    assert "left (node 0) does not follow its command" in s.reason
    # Steps at and at+1 may still carry the old velocity; then `ticks` steps off.
    assert ticks - 1 <= s.steps - at <= ticks + 3, (s.steps, at, ticks)
    detection("mode_switched_by_other_node", inj, idle, s, follow_ticks=ticks)


# Send failures --------------------------------------------------------------------


def refuse(after: int | None = None, count: int | None = None) -> Hook:
    """Raises as SocketCAN does with a full transmit queue (ENOBUFS)."""
    refused = []

    def hook(msg: can.Message) -> can.Message | None:
        if count is not None and len(refused) >= count:
            return msg
        refused.append(msg)
        raise can.CanOperationError("Transmit buffer full", error_code=errno.ENOBUFS)

    return hook


def test_a_burst_of_refused_sends_stops_the_run(channel: str) -> None:
    """Five sends refused (the limit) within the window, then the bus
    recovers: the run stops and the stop itself gets through."""
    at, limit = 100, 5
    inj = Injection()
    with rig(channel, watchdog_timeout=0.0) as (emu, _, host, idle):
        host.at_step[at] = lambda: (inj.mark(at), host.on_send.append(refuse(count=limit)))
        s = run(host, config(send_error_limit=limit))
        assert_stopped(emu, s, Fault.SEND_FAILED)
    assert s.counters.tx_errors == limit
    assert "5 sends refused within 50 ticks" in s.reason
    # Two sends a step: the fifth refusal is in step at+2, found at the next tick.
    assert s.steps - at == 2, s.steps
    detection("send_burst", inj, idle, s, send_error_limit=limit)


def test_every_send_refused_with_the_watchdog_off_is_reported_not_hidden(
    channel: str,
) -> None:
    """Nothing gets out, not even the stop: the run must say so (exit 8,
    IDLE not confirmed), since only the drives' watchdog could stop them."""
    at = 50
    with rig(channel, watchdog_timeout=0.0) as (emu, _, host, _idle):
        host.at_step[at] = lambda: host.on_send.append(refuse())
        s = run(host, config())
        time.sleep(0.05)
        still_turning = emu.right.vel != 0.0
    assert s.fault == Fault.SEND_FAILED and s.exit_status == 8
    assert not s.stopped and "IDLE NOT confirmed" in s.describe()
    assert still_turning  # the truth the summary admits: no frame reached the drive
    assert s.steps - at == 2


def test_a_silent_host_is_stopped_by_the_drive_watchdog(channel: str) -> None:
    """A killed controller, as the drives see it: from one step on, nothing
    the host sends reaches them (here the frames vanish; in the SocketCAN
    suite the process gets SIGKILL). Their watchdog disarms both within its
    timeout of the last frame, and the still-running loop reports that."""
    at, timeout = 100, 0.1
    mute = threading.Event()
    with rig(channel, watchdog_timeout=timeout) as (emu, _, host, _idle):
        host.on_send.append(lambda msg: None if mute.is_set() else msg)
        host.at_step[at] = mute.set
        s = run(host, config())
        last = max(emu.left.last_feed, emu.right.last_feed)
        time.sleep(0.05)
        for ax in (emu.left, emu.right):
            assert ax.axis_state == AxisState.IDLE and ax.vel == 0.0
            assert ax.axis_error & AxisError.WATCHDOG_TIMER_EXPIRED
            # Sim time: disarmed at the first 1 ms tick past the timeout.
            assert ax.disarm_time - last <= timeout + 0.002
    assert s.fault == Fault.DRIVE_ERROR and "WATCHDOG_TIMER_EXPIRED" in s.reason
    record(
        "silent_host_watchdog",
        last_frame_to_disarm_s=max(emu.left.disarm_time, emu.right.disarm_time) - last,
        watchdog_timeout_s=timeout,
    )


# Implausible feedback ------------------------------------------------------------


def estimate(node: int, pos: float, vel: float) -> can.Message:
    # Packed by hand: the codec refuses to encode what this test must send.
    return can.Message(
        arbitration_id=node << 5 | 0x09,
        data=struct.pack("<ff", pos, vel),
        is_extended_id=False,
    )


@pytest.mark.parametrize(
    ("pos", "vel", "dtype", "match"),
    [
        (1e20, 0.0, "float64", "encoder position of right (node 1) jumped"),
        (3e38, 0.0, "float32", "encoder position of right (node 1) jumped"),
        (math.nan, 0.0, "float64", "non-finite encoder estimate from right (node 1)"),
        (math.inf, 0.0, "float32", "non-finite encoder estimate from right (node 1)"),
        (None, 50.0, "float64", "encoder velocity 50 rev/s from right (node 1) beyond"),
    ],
    ids=["1e20-rev", "3e38-rev-float32", "nan", "inf-float32", "50-rev-s"],
)
def test_implausible_encoder_values_stop_before_the_odometry_takes_them(
    channel: str, pos, vel, dtype, match
) -> None:
    """Another node spoofs the right axis's estimates for 30 ms."""
    at = 100
    inj = Injection()
    with rig(channel) as (emu, _, host, idle), other_node(channel) as other:

        def spoof() -> None:
            inj.mark(at)
            p = emu.right.pos if pos is None else pos
            other.send(estimate(RIGHT, p, vel))  # on the bus before the next tick

            def burst() -> None:
                for _ in range(2):
                    time.sleep(0.01)
                    other.send(estimate(RIGHT, p, vel))

            threading.Thread(target=burst, daemon=True).start()

        host.at_step[at] = spoof
        s = run(host, config(dtype=dtype))
        assert_stopped(emu, s, Fault.IMPLAUSIBLE_FEEDBACK)
        truth = emu.pose
    assert match in s.reason
    assert s.steps - at == 0, s.steps
    # The odometry never took the value: its pose is the robot's, to encoder
    # resolution and the last step's travel.
    assert math.hypot(s.final_pose[0] - truth[0], s.final_pose[1] - truth[1]) < 0.01
    assert abs(s.final_pose[2] - truth[2]) < 0.01
    detection(f"implausible_{'nan' if pos != pos else pos}_{vel}_{dtype}", inj, idle, s)


# The drive's own report ------------------------------------------------------------


def test_heartbeats_stop_while_encoders_continue(channel: str) -> None:
    at, timeout = 100, 0.3
    silent = threading.Event()
    inj = Injection()

    def mute(msg: can.Message) -> can.Message | None:
        return None if silent.is_set() and frame_of(msg)[1] == "Heartbeat" else msg

    with rig(channel) as (emu, emu_bus, host, idle):
        emu_bus.on_send.append(mute)
        host.at_step[at] = lambda: (inj.mark(at), silent.set())
        s = run(host, config(heartbeat_timeout=timeout))
        # Shutdown cannot be confirmed without heartbeats, but the frames go out.
        time.sleep(0.05)
        assert emu.left.axis_state == emu.right.axis_state == AxisState.IDLE
    assert s.fault == Fault.HEARTBEAT_LOST and s.exit_status == 4
    assert not s.stopped  # honestly reported: the drive never said IDLE
    dt = detection("heartbeat_lost", inj, idle, s, heartbeat_timeout_s=timeout)
    # The last heartbeat came at most one heartbeat period (0.1 s) before
    # the injection, so the timeout cannot expire sooner than this:
    assert dt >= timeout - 0.1


def test_an_axis_error_in_the_heartbeat(channel: str) -> None:
    at = 100
    inj = Injection()
    with rig(channel) as (emu, _, host, idle), other_node(channel) as other:
        host.at_step[at] = lambda: (inj.mark(at), other.send(encode("Estop", RIGHT)))
        s = run(host, config())
        time.sleep(0.05)
        assert emu.left.axis_state == emu.right.axis_state == AxisState.IDLE
    assert s.fault == Fault.DRIVE_ERROR and "ESTOP_REQUESTED" in s.reason
    assert s.stopped
    # The next heartbeat (100 ms period) reports it.
    assert 0 <= s.steps - at <= 12, s.steps
    detection("axis_error", inj, idle, s)


def test_a_failing_controller_step_is_a_supervised_fault(
    channel: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Defence in depth: the core refuses to return a non-finite command;
    past the plausibility check no bus input reaches that, so the refusal is
    injected where the runner makes its controller."""
    import ddmr.can.runner as runner

    real = runner.Controller

    class Failing:
        """The real controller, refusing from step 100 on as the core does."""

        def __init__(self, *args, **kw) -> None:
            self.inner = real(*args, **kw)
            self.calls = 0

        def step(self, q, t):
            self.calls += 1
            if self.calls > 100:
                raise ValueError("wheel-speed command is not finite (NaN or infinite)")
            return self.inner.step(q, t)

    with rig(channel) as (emu, _, host, _idle):
        cfg = config()  # its start-pose check uses the real controller
        monkeypatch.setattr(runner, "Controller", Failing)
        s = run(host, cfg)
        assert_stopped(emu, s, Fault.CONTROLLER)
    assert "wheel-speed command is not finite" in s.reason and s.steps == 100, s


# Signals -------------------------------------------------------------------------


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_stop_signals_stop_safely_and_a_second_one_is_ignored(channel: str, sig) -> None:
    at = 50
    inj = Injection()
    with rig(channel) as (emu, _, host, idle), stop_signals() as stop:

        def kill_twice() -> None:
            inj.mark(at)
            os.kill(os.getpid(), sig)
            os.kill(os.getpid(), signal.SIGINT)  # at once, during the shutdown

        host.at_step[at] = lambda: threading.Thread(target=kill_twice).start()
        s = run(host, config(), stop=stop)
        assert_stopped(emu, s, Fault.INTERRUPTED)
    # Python runs pending handlers in signal-number order: either may be "first".
    assert s.reason in {f"interrupted by {signal.Signals(x).name}" for x in (sig, signal.SIGINT)}
    assert s.exit_status == 130
    assert at <= s.steps <= at + 2
    detection(f"signal_{signal.Signals(sig).name}", inj, idle, s)


def test_a_stop_request_during_start_up_is_an_interrupt_not_a_start_up_failure(
    channel: str,
) -> None:
    """No drives answer; the stop comes while start-up waits for heartbeats."""
    stop = threading.Event()
    with other_node(channel) as bus:
        timer = threading.Timer(0.2, stop.set)
        timer.start()
        s = run(bus, config(startup_timeout=30.0), stop=stop)
        timer.join()
    assert s.fault == Fault.INTERRUPTED and s.steps == 0
    assert s.timing.ticks == 0  # it never armed, so no tick ran


# Logs --------------------------------------------------------------------------------


class FillingDisk:
    """A binary file on a disk with ``room`` bytes left: the write that
    crosses it lands in part (as write(2) does), the next raises ENOSPC."""

    def __init__(self, path: Path, room: int):
        self.f = open(path, "wb", buffering=0)
        self.room = room

    def write(self, data: memoryview) -> int:
        if self.room <= 0:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        n = self.f.write(data[: self.room])
        self.room -= n
        return n

    def __getattr__(self, name: str):
        return getattr(self.f, name)


def test_a_full_disk_mid_run_stops_the_robot_and_keeps_every_complete_row(
    channel: str, tmp_path: Path
) -> None:
    path = tmp_path / "run.csv"
    room = 20_000  # about 100 rows
    with rig(channel) as (emu, _, host, _idle):
        log = LineLog(path, LOG_COLUMNS, file=FillingDisk(path, room))  # type: ignore[arg-type]
        s = run(host, config(), log)
        log.close()
        assert_stopped(emu, s, Fault.LOG_FAILED)
    assert "No space left on device" in s.reason and f"{s.steps - 1} complete rows" in s.reason
    text = path.read_text()
    assert text.endswith("\n") and len(text) <= room
    lines = text.splitlines()
    assert all(len(line.split(",")) == len(LOG_COLUMNS) for line in lines)
    assert len(lines) - 1 == s.log_rows == s.steps - 1  # the header, then every complete row


# The command line -------------------------------------------------------------------


def ddmr_run(*args: str, cwd: Path, timeout: float = 60, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "ddmr", "run", "--interface", "virtual", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
        **kw,
    )


def one_line_error(r: subprocess.CompletedProcess, status: int, text: str) -> None:
    assert r.returncode == status, (r.returncode, r.stderr)
    assert "Traceback" not in r.stderr
    assert r.stderr.count("\n") == 1 and text in r.stderr, r.stderr


@pytest.mark.parametrize(
    ("args", "text"),
    [
        (["--start", "1e308", "1e308", "0"], "start must be a pose the float64 controller"),
        (["--dtype", "float32", "--start", "1e39", "0", "0"], "the float32 controller"),
        (["--log", "no/such/dir/run.csv"], "argument --log: no folder 'no/such/dir'"),
        (["--log", "/dev/full", "--log-format", "csv"], "log /dev/full exists (give --overwrite"),
        (["--stale-ticks", "0"], "stale_ticks must be an integer in 1..=1000"),
        (["--follow-time", "nan"], "follow_time must be finite and > 0 s"),
    ],
    ids=["start-1e308", "start-float32", "missing-dir", "dev-full", "stale-0", "follow-nan"],
)
def test_bad_values_are_one_line_exit_2_before_anything_moves(args, text, tmp_path: Path) -> None:
    # No emulator and no --emulate: had anything tried to start, it would say
    # "no heartbeat" and exit 1.
    r = ddmr_run("--channel", "nothing-here", "--startup-timeout", "0.2", *args, cwd=tmp_path)
    one_line_error(r, 2, text)


def test_an_existing_log_is_refused_and_left_alone(tmp_path: Path) -> None:
    old = tmp_path / "run.csv"
    old.write_text("precious\n")
    r = ddmr_run("--channel", "x", "--emulate", "--log", str(old), cwd=tmp_path)
    one_line_error(r, 2, "exists (give --overwrite to replace it)")
    assert old.read_text() == "precious\n"


def test_a_run_that_never_starts_does_not_touch_the_log(tmp_path: Path) -> None:
    old = tmp_path / "run.csv"
    old.write_text("precious\n")
    r = ddmr_run(
        "--channel", "no-drives", "--startup-timeout", "0.3", "--log", str(old), "--overwrite",
        cwd=tmp_path,
    )  # fmt: skip
    one_line_error(r, 1, "no heartbeat within 0.3 s")
    assert old.read_text() == "precious\n"


def test_dev_full_with_overwrite_is_one_line_exit_2_and_nothing_moved(tmp_path: Path) -> None:
    r = ddmr_run(
        "--channel", "x", "--emulate", "--log", "/dev/full", "--log-format", "csv", "--overwrite",
        cwd=tmp_path,
    )  # fmt: skip
    one_line_error(r, 2, "No space left on device")


def file_size_limit(limit: int) -> Callable[[], None]:
    """A child's pre-exec hook: RLIMIT_FSIZE of ``limit`` bytes."""

    def set_limit() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return set_limit


def test_a_file_size_limit_mid_run_is_exit_9_with_complete_rows(tmp_path: Path) -> None:
    """A real kernel limit (RLIMIT_FSIZE: write(2) lands in part, then EFBIG;
    Python ignores SIGXFSZ) instead of a full disk."""
    limit = 30_000
    r = ddmr_run(
        "--channel", "fsize", "--emulate", "--quiet", "--duration", "5", "--log", "run.csv",
        cwd=tmp_path, preexec_fn=file_size_limit(limit),
        env={**os.environ, "PYTHONDONTWRITEBYTECODE": "1"},
    )  # fmt: skip
    assert r.returncode == 9, r.stderr
    assert "Traceback" not in r.stderr
    assert r.stderr.count("\n") == 1 and "File too large" in r.stderr
    assert "fault: LOG_FAILED (exit status 9)" in r.stdout
    assert "confirmed by their heartbeats" in r.stdout
    text = (tmp_path / "run.csv").read_text()
    assert text.endswith("\n") and len(text) <= limit
    lines = text.splitlines()
    assert all(len(line.split(",")) == len(LOG_COLUMNS) for line in lines)
    assert f"log: {len(lines) - 1} complete rows" in r.stdout


def _log_files(path: Path) -> tuple[Path, Path]:
    return outputs.partial_path(path), path


def wait_for_rows(path: Path, n: int, timeout: float = 30.0) -> None:
    """Until the run's log has ``n`` rows: while the run goes on, it grows as
    ``path.part`` (ddmr.outputs), and takes the name ``path`` at the end."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if any(p.exists() and p.read_text().count("\n") > n for p in _log_files(path)):
            return
        time.sleep(0.05)
    raise AssertionError(f"{path} never got {n} rows")


@pytest.mark.parametrize(
    "sigs",
    [(signal.SIGHUP,), (signal.SIGTERM, signal.SIGINT), (signal.SIGINT, signal.SIGHUP)],
    ids=["hup", "term-then-int", "int-then-hup"],
)
def test_the_command_stops_safely_on_signals(sigs, tmp_path: Path) -> None:
    """A dropped ssh session (SIGHUP), and a second signal 2 ms after the
    first: exit 130, one line, the summary, and the stop row in the log."""
    p = subprocess.Popen(
        [sys.executable, "-m", "ddmr", "run", "--interface", "virtual", "--channel", "sig",
         "--emulate", "--quiet", "--duration", "30", "--log", "run.csv"],
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        wait_for_rows(tmp_path / "run.csv", 50)
        for k, sig in enumerate(sigs):
            if k:
                time.sleep(0.002)
            p.send_signal(sig)
        out, err = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    names = {signal.Signals(x).name for x in sigs}
    assert p.returncode == 130, err
    assert "Traceback" not in err
    assert err.count("\n") == 1 and err.startswith("ddmr run: stopped: interrupted by ")
    first = err.split()[-1]
    assert first in names  # whichever the process handled first
    assert f"run interrupted by {first} after" in out
    assert "fault: INTERRUPTED (exit status 130)" in out
    assert "both axes zeroed and IDLE (confirmed by their heartbeats)" in out
    rows = read_log(tmp_path / "run.csv")
    assert rows["status"][-1] == 130 and rows["w_right"][-1] == 0.0


def test_help_and_docs_list_every_exit_status(tmp_path: Path) -> None:
    r = subprocess.run(
        [sys.executable, "-m", "ddmr", "run", "--help"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=True,
    )
    table = (Path(__file__).parents[2] / "docs" / "fault-matrix.md").read_text()
    for f in Fault:
        name = f.name.lower()
        assert f"{f.value:3d}  {name}" in r.stdout, name
        assert f"| {f.value} | {name.replace('_', ' ')} |" in table, name


# Nothing moves before every check passed; side tasks never block the stop --


class Recorder:
    """Every frame the host put on the bus, decoded (a hook on its FaultBus)."""

    def __init__(self) -> None:
        self.frames: list = []

    def __call__(self, msg: can.Message) -> can.Message:
        self.frames.append(decode(msg))
        return msg


def assert_zeroed_and_idle(rec: Recorder, nodes: tuple[int, ...] = (RIGHT, LEFT)) -> None:
    """From the frames sent: each axis's last velocity command is zero, and
    an IDLE request follows it, with no closed-loop request after that."""
    for node in nodes:
        mine = [d for d in rec.frames if d.node == node and not d.is_request]
        vel = [i for i, d in enumerate(mine) if d.name == "Set_Input_Vel"]
        states = [(i, d.fields["state"]) for i, d in enumerate(mine) if d.name == "Set_Axis_State"]
        assert vel and states, node
        assert mine[vel[-1]].fields["vel"] == 0.0, (node, mine[vel[-1]])
        last_state_at, last_state = states[-1]
        assert last_state == AxisState.IDLE and last_state_at > vel[-1], (node, states[-3:])


def heartbeat(node: int, error: int = 0, state: int = AxisState.CLOSED_LOOP_CONTROL) -> can.Message:
    return encode(
        "Heartbeat", node, axis_error=error, axis_state=int(state), procedure_result=0,
        trajectory_done=0,
    )  # fmt: skip


def test_an_error_heartbeat_followed_by_a_good_one_before_the_tick_stops_the_run(
    channel: str,
) -> None:
    """Both heartbeats reach the host's queue before the next tick (the
    virtual bus delivers at once), so the tick sees the good one last: only
    a check of every heartbeat finds the error."""
    at = 100
    bad = int(AxisError.CURRENT_LIMIT_VIOLATION)
    with rig(channel) as (emu, _, host, _idle), other_node(channel) as other:
        host.at_step[at] = lambda: (other.send(heartbeat(RIGHT, bad)), other.send(heartbeat(RIGHT)))
        s = run(host, config())
        assert_stopped(emu, s, Fault.DRIVE_ERROR)
    assert "right (node 1) reports" in s.reason and "CURRENT_LIMIT_VIOLATION" in s.reason
    assert s.steps == at and s.fault_tick == at, (s.steps, s.fault_tick)


def test_an_error_heartbeat_while_start_up_waits_for_the_encoders_stops_the_first_tick(
    channel: str,
) -> None:
    """Closed loop read back, start-up still waiting for the encoder stream:
    an error heartbeat then a good one from another node must stop the run
    before its first command (arming hands every later heartbeat on)."""
    bad = int(AxisError.CURRENT_LIMIT_VIOLATION)
    with rig(channel) as (emu, _, host, _idle), other_node(channel) as other:
        sent = []

        def after_closed_loop(msg: can.Message) -> can.Message | None:
            d = decode(msg)
            closed = (
                d.name == "Heartbeat" and d.fields["axis_state"] == AxisState.CLOSED_LOOP_CONTROL
            )
            if closed and d.node == RIGHT and not sent:
                sent.append(True)
                other.send(heartbeat(RIGHT, bad))
                other.send(heartbeat(RIGHT))
            return msg

        host.on_recv.append(after_closed_loop)
        s = run(host, config())
        assert_stopped(emu, s, Fault.DRIVE_ERROR)
    assert sent and "CURRENT_LIMIT_VIOLATION" in s.reason
    assert s.steps == 0 and s.fault_tick == 0, (s.steps, s.fault_tick)


class Failing:
    """Raises ``exc`` from the ``n``-th call of whatever it wraps on."""

    def __init__(self, inner: Callable, exc: BaseException, n: int = 1, when=None):
        self.inner, self.exc, self.n, self.when = inner, exc, n, when
        self.calls = 0

    def __call__(self, *args, **kwargs):
        if self.when is None or self.when(*args):
            self.calls += 1
            if self.calls >= self.n:
                raise self.exc
        return self.inner(*args, **kwargs)


def is_idle_request(msg: can.Message) -> bool:
    d = decode(msg)
    return d.name == "Set_Axis_State" and d.fields.get("state") == AxisState.IDLE


SIDE_TASKS = {
    # name: (what fails, the run's fault, words of the note or reason)
    "trace-blf-channel": ("trace", Fault.FINISHED, "struct.error"),
    "trace-full-disk-mid-run": ("trace", Fault.FINISHED, "No space left on device"),
    "trace-at-the-stop": ("trace", Fault.FINISHED, "RuntimeError"),
    "status-line": ("status", Fault.FINISHED, "status line stopped: RuntimeError"),
    "log-mid-run": ("log", Fault.LOG_FAILED, "log failed: RuntimeError"),
    "log-stop-row": ("log", Fault.INTERRUPTED, "log's stop row failed: RuntimeError"),
}


@pytest.mark.parametrize("case", SIDE_TASKS)
def test_a_failing_side_task_never_keeps_the_axes_from_stopping(
    channel: str, case: str, tmp_path: Path
) -> None:
    """The general rule: an exception from the trace, the log or the status
    line, mid-run or in the stop itself, ends that task only; the frames the
    host sent show both axes zeroed and set IDLE."""
    task, fault, words = SIDE_TASKS[case]
    rec = Recorder()
    stop = threading.Event()
    with rig(channel) as (emu, _, host, _idle):
        host.on_send.append(rec)
        bus: can.BusABC = host  # type: ignore[assignment]
        log = status = None
        if task == "trace":
            host.channel_info = "virtual"  # type: ignore[attr-defined]
            if case == "trace-blf-channel":  # python-can's BLF writer: channel 70000 > 0xFFFF
                bus = TracedBus(host, tmp_path / "t.blf", "bus70000")  # type: ignore[arg-type]
            else:
                bus = TracedBus(host, tmp_path / "t.log", channel)  # type: ignore[arg-type]
                writer = bus._writer
                assert writer is not None
                if case == "trace-full-disk-mid-run":
                    exc: BaseException = OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
                    failing = Failing(
                        writer.on_message_received, exc, when=lambda m: host.steps >= 50
                    )
                else:
                    failing = Failing(
                        writer.on_message_received, RuntimeError("boom"), when=is_idle_request
                    )
                writer.on_message_received = failing  # type: ignore[method-assign]
        elif task == "status":
            # the first status line (at step 50) fails; no later one is asked for
            status = Failing(lambda line: None, RuntimeError("console gone"), n=1)
        else:
            log = LineLog(tmp_path / "run.csv", LOG_COLUMNS)
            if case == "log-mid-run":
                log.write = Failing(log.write, RuntimeError("boom"), n=50)  # type: ignore[method-assign]
            else:  # a stop, then the stop row fails
                host.at_step[50] = stop.set
                log.write = Failing(log.write, RuntimeError("boom"), when=lambda row: row[-1] != 0)  # type: ignore[method-assign]
        s = run(bus, config(1.5), log, status, stop)
        if log is not None:
            log.close()
        assert_stopped(emu, s, fault)
    assert_zeroed_and_idle(rec)
    if status is not None:
        assert status.calls == 1
    said = " ".join((s.reason, *s.notes))
    assert words in said, (s.reason, s.notes)
    assert all(f"side task: {n}" in s.describe() for n in s.notes)
    if task == "trace":
        (note,) = s.notes
        assert note.startswith("trace 't.")
        if case == "trace-full-disk-mid-run":  # cut mid-run: where, in loop time
            assert "the last at t = " in note, note
        if case == "trace-blf-channel":  # the first frame sent, during start-up
            assert "the last before the control loop started" in note, note


def test_a_stall_before_the_tick_that_finds_a_fault_is_an_overrun(
    channel: str, tmp_path: Path
) -> None:
    """The host stalls 0.35 s between ticks (in its receive), and the frame
    it then reads carries an axis error: the tick that finds it starts at
    least 0.34 s late (the sleep's own guarantee), so it is an overrun that
    skipped deadlines, and its log row has its lateness."""
    at, stall = 100, 0.35
    armed = threading.Event()

    def stall_then_fault(msg: can.Message) -> can.Message | None:
        if not armed.is_set():
            return msg
        armed.clear()
        time.sleep(stall)
        return heartbeat(RIGHT, int(AxisError.CURRENT_LIMIT_VIOLATION))

    with rig(channel, watchdog_timeout=2.0) as (emu, _, host, _idle):
        host.on_recv.append(stall_then_fault)
        host.at_step[at] = armed.set
        with LineLog(tmp_path / "run.csv", LOG_COLUMNS) as log:
            s = run(host, config(), log)
        assert_stopped(emu, s, Fault.DRIVE_ERROR)
    period = 1 / RATE
    assert s.timing.overruns >= 1
    assert s.timing.skipped >= math.floor((stall - period) / period) - 1, s.timing
    rows = read_log(tmp_path / "run.csv")
    late = rows["lateness"][-1]
    assert rows["status"][-1] == Fault.DRIVE_ERROR
    assert late == s.timing.drift, (late, s.timing)  # the last tick run is the one that found it
    assert late >= stall - period
    record("stall_before_fault", lateness_s=late, overruns=s.timing.overruns,
           skipped=s.timing.skipped)  # fmt: skip


@pytest.mark.parametrize(
    ("robot_edit", "args", "text"),
    [
        (("gear_ratio = 1.0", "gear_ratio = 1e300"), [], "gear_ratio must turn the robot's"),
        (("gear_ratio = 1.0", "gear_ratio = 1e39"), ["--dtype", "float32"], "gear_ratio must"),
        (None, ["--vel-limit", "1e39", "--current-limit", "10"], "vel_limit and current_limit"),
        (None, ["--vel-limit", "10", "--current-limit", "-0.0"], "current_limit must be finite"),
        (None, ["--vel-limit", "10", "--current-limit", "1e39"], "vel_limit and current_limit"),
    ],
    ids=["gear-1e300", "gear-1e39-float32", "vel-limit-1e39", "current-limit-zero", "current-1e39"],
)
def test_a_value_the_bus_cannot_carry_is_refused_before_the_bus_opens(
    robot_edit, args, text, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    """The codec's own ranges decide, before any bus exists: ``open_bus``
    is never called, so no frame can have gone out."""
    from ddmr import cli
    from ddmr.can import bus as bus_module

    opened: list[object] = []
    monkeypatch.setattr(bus_module, "open_bus", lambda *a, **k: opened.append(a))
    robot = []
    if robot_edit is not None:
        burger = Path(cli.__file__).with_name("robots") / "turtlebot3_burger.toml"
        path = tmp_path / "g.toml"
        path.write_text(burger.read_text().replace(*robot_edit))
        robot = ["--robot", str(path)]
    with pytest.raises(SystemExit) as exited:
        cli.main(["run", "--interface", "virtual", "--channel", "never", *robot, *args])
    err = capsys.readouterr().err
    assert exited.value.code == 2, err
    assert err.count("\n") == 1 and text in err, err
    assert opened == []


@pytest.mark.parametrize(
    ("args", "text"),
    [
        (["--duration", "1e308"], "duration must be a finite number of loop ticks"),
        (["--follow-time", "1e308"], "follow_time must be a finite number of loop ticks"),
        (["--input-mode", "vel-ramp", "--vel-ramp-rate", "5e-324"], "follow_time must be"),
        (["--send-error-window", "1e308"], "send_error_window must be a finite number"),
    ],
    ids=["duration", "follow-time", "vel-ramp-rate", "send-error-window"],
)
def test_a_time_that_overflows_the_tick_count_is_refused_before_the_bus_opens(
    args, text, monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    """Finite seconds, infinite ticks: counted only once the drives were
    armed (an OverflowError there), now refused with the other values."""
    from ddmr import cli
    from ddmr.can import bus as bus_module

    opened: list[object] = []
    monkeypatch.setattr(bus_module, "open_bus", lambda *a, **k: opened.append(a))
    with pytest.raises(SystemExit) as exited:
        cli.main(["run", "--interface", "virtual", "--channel", "never", *args])
    err = capsys.readouterr().err
    assert exited.value.code == 2, err
    assert err.count("\n") == 1 and text in err, err
    assert opened == []


def test_a_trace_cut_by_a_file_size_limit_is_one_line_and_in_the_summary(tmp_path: Path) -> None:
    """RLIMIT_FSIZE (write(2) lands in part, then EFBIG) on the trace alone:
    the run goes on to its end, exit 0, and says where the trace stops."""
    limit = 40_000
    r = ddmr_run(
        "--channel", "fsize-trace", "--emulate", "--quiet", "--duration", "3", "--trace", "t.log",
        cwd=tmp_path, preexec_fn=file_size_limit(limit),
        env={**os.environ, "PYTHONDONTWRITEBYTECODE": "1"},
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    assert r.stderr.count("\n") == 1, r.stderr
    assert "trace 't.log' cut after" in r.stderr and "File too large" in r.stderr, r.stderr
    m = re.search(r"the last at t = ([0-9.]+) s", r.stderr)
    assert m and 0 <= float(m.group(1)) < 3.0, r.stderr
    assert "side task: trace 't.log' cut" in r.stdout
    assert "confirmed by their heartbeats" in r.stdout
    assert (tmp_path / "t.log").stat().st_size <= limit
