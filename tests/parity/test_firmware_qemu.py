"""Firmware in the loop: ``crates/ddmr-fw`` on QEMU's Cortex-M4F, closing the
loop over CAN with the project's motor-driver emulator.

The firmware's UART carries SLCAN text; QEMU puts it on a TCP socket, where
python-can's ``slcan`` interface turns it into a CAN bus. The emulated
drives run in lockstep with the firmware: each period the test advances
them to t = k·Ts, sends their encoder estimates (and every 100 ms their
heartbeats), then the firmware's tick frame, and applies the two commands
that come back. No wall clock enters the result, so the run is the same on
any machine.

Needs ``qemu-system-arm`` and the ``thumbv7em-none-eabihf`` Rust target;
skipped, with the reason, where either is missing. Every QEMU runs under a
timeout and is killed; a firmware that stops answering fails the test with
the tail of its semihosting output.
"""

from __future__ import annotations

import math
import os
import re
import socket
import subprocess
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import can
import numpy as np
import pytest
from firmware_build import build_or_skip
from test_can_robot import final_error_bound

from ddmr import Controller
from ddmr.can.drivers.odrive.protocol import AxisError, AxisState, decode, encode
from ddmr.can.gearing import Gearing
from ddmr.can.odometry import Odometry
from ddmr.can.presets import START, preset
from ddmr.can.supervision import Fault
from ddmr.robotfile import RobotFile, load
from firmware_sim import Emulator
from firmware_sim.robot import emulator_config

pytestmark = pytest.mark.qemu

ROOT = Path(__file__).resolve().parents[2]
GEARED = ROOT / "examples" / "geared_robot.toml"
CRATE = ROOT / "crates" / "ddmr-fw"
ELF = CRATE / "target" / "thumbv7em-none-eabihf" / "release" / "ddmr-fw-qemu-board"
#: The firmware's lockstep tick (ddmr_fw::wheel_loop::TICK_ID): extended, no data.
TICK = can.Message(arbitration_id=0x1DD_0000, is_extended_id=True, data=b"")
#: The host loop's defaults, which the firmware's supervision uses too
#: (docs/fault-matrix.md): stale-ticks 20, heartbeat timeout 0.5 s.
STALE_TICKS = 20
HEARTBEAT_TICKS = 50
#: A hang guard, never a timing assertion: how long to wait for one reply.
REPLY_TIMEOUT = 20.0


@pytest.fixture(scope="module")
def elf() -> Path:
    build_or_skip(CRATE)
    return ELF


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@dataclass
class Run:
    """What a firmware-in-the-loop run saw."""

    config: dict[str, str]
    end: dict[str, int]
    returncode: int
    #: every frame the firmware sent after arming, with the step it answered
    frames: list[tuple[int, can.Message]] = field(default_factory=list)
    #: each step's (right, left) Set_Input_Vel payloads from the host's core
    #: in f32 on the same feedback (the firmware's twin)
    host: list[tuple[bytes, bytes]] = field(default_factory=list)
    final_truth: float = math.nan
    max_truth: float = math.nan


class Firmware:
    """QEMU running the ELF, its UART on a socket, opened as an slcan bus."""

    def __init__(self, elf: Path):
        self.port = _free_port()
        self.log = tempfile.TemporaryFile()
        self.proc = subprocess.Popen(
            [
                "qemu-system-arm", "-machine", "mps2-an386", "-cpu", "cortex-m4",
                "-nographic", "-monitor", "none",
                # Virtual time counts instructions (1 ns each, shift=0), so
                # the firmware's SysTick times its compute section exactly;
                # sleep=off lets an idle guest's clock jump ahead.
                "-icount", "shift=0,sleep=off",
                "-semihosting-config", "enable=on,target=native",
                "-chardev",
                f"socket,id=s0,host=127.0.0.1,port={self.port},server=on,wait=on,nodelay=on",
                "-serial", "chardev:s0", "-kernel", str(elf),
            ],
            stdout=self.log,
            stderr=subprocess.STDOUT,
        )  # fmt: skip
        self.bus = self._open()
        # Each step is a few short lines and a wait for the answer: with
        # Nagle's algorithm on, the host's side of the socket would hold
        # them for the peer's delayed ACK (QEMU's side has nodelay=on).
        with socket.socket(fileno=os.dup(self.bus.fileno())) as s:
            s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)

    def _open(self) -> can.BusABC:
        deadline = time.monotonic() + REPLY_TIMEOUT
        while True:
            try:
                return can.Bus(
                    interface="slcan",
                    channel=f"socket://127.0.0.1:{self.port}",
                    sleep_after_open=0,
                )
            except can.CanError:
                if time.monotonic() > deadline or self.proc.poll() is not None:
                    msg = f"QEMU's UART socket never opened:\n{self.tail()}"
                    raise AssertionError(msg) from None
                time.sleep(0.05)

    def tail(self) -> str:
        self.log.seek(0)
        return self.log.read().decode(errors="replace")[-3000:]

    def recv(self) -> can.Message:
        msg = self.bus.recv(timeout=REPLY_TIMEOUT)
        if msg is None:
            raise AssertionError(f"the firmware stopped answering; its output:\n{self.tail()}")
        return msg

    def close(self) -> int:
        self.bus.shutdown()
        try:
            rc = self.proc.wait(timeout=REPLY_TIMEOUT)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            raise AssertionError(f"QEMU did not exit:\n{self.tail()}") from None
        return rc


def _fields(line: str) -> dict[str, str]:
    return dict(kv.split("=", 1) for kv in line.split()[2:])


#: A fault injection: given the step k and the emulator, what to send this
#: step (heartbeats, the right axis's estimate, the left's), after doing
#: what it does to the emulator.
Inject = Callable[[int, Emulator], tuple[bool, bool, bool]]


def _healthy(k: int, emu: Emulator) -> tuple[bool, bool, bool]:
    return True, True, True


def run_in_loop(elf: Path, rf: RobotFile, inject: Inject = _healthy) -> Run:
    """The lockstep run described in the module's docstring."""
    emu_bus = can.Bus(interface="virtual", channel=f"fw-{id(rf)}-{time.monotonic_ns()}")
    emu = Emulator(emu_bus, emulator_config(rf, start=START, watchdog_timeout=0.0))
    fw = Firmware(elf)
    traj = preset("figure-eight")
    dt = 1.0 / rf.rate
    run: Run | None = None
    try:

        def apply(msg: can.Message) -> None:
            node, d = emu.driver.route(msg)
            for reply in emu.axes[node].on_message(d, emu.sim_t):
                fw.bus.send(reply)

        # The host's twin: ddmr's odometry (f64) and controller (f32, as the
        # M4F runs it), each wheel geared as ddmr.can's axes gear it.
        ctl = Controller(rf.robot, rf.law(), traj, dt, "float32")
        odo = Odometry(rf.robot, START)
        gears = (Gearing(rf.gear_ratio, rf.right.direction),
                 Gearing(rf.gear_ratio, rf.left.direction))  # fmt: skip
        host: list[tuple[bytes, bytes]] = []
        last = [math.nan, math.nan]  # the positions (motor rev) last sent
        emu.start_clock(0.0)
        for _ in range(6):  # Clear_Errors, Set_Controller_Mode, Set_Axis_State a side
            apply(fw.recv())
        frames: list[tuple[int, can.Message]] = []
        max_t = e_t = math.nan
        k = 0
        stopped = False
        while not stopped:
            t = k * dt
            emu.advance(t)
            x, y, _ = emu.pose
            ref = traj.sample(t)
            e_t = math.hypot(x - ref[0], y - ref[1])
            max_t = e_t if math.isnan(max_t) else max(max_t, e_t)
            heartbeats, right, left = inject(k, emu)
            if heartbeats and k % round(emu.config.heartbeat_period / dt) == 0:
                for ax in (emu.right, emu.left):
                    fw.bus.send(ax.heartbeat())
            for i, (ax, send) in enumerate(((emu.right, right), (emu.left, left))):
                if send:
                    est = ax.encoder_estimates()
                    last[i] = decode(est).fields["pos"]
                    fw.bus.send(est)
            q = odo.update(*(g.wheel_turns(p) for g, p in zip(gears, last)))
            w = ctl.step(q, t).wheel
            r_cmd, l_cmd = (
                encode("Set_Input_Vel", n, vel=g.motor_vel(wi, "float32"), torque_ff=0.0)
                for g, n, wi in zip(gears, (rf.right.node, rf.left.node), w)
            )
            host.append((bytes(r_cmd.data), bytes(l_cmd.data)))
            fw.bus.send(TICK)
            # Two Set_Input_Vel a step; a stop sends zero and IDLE a side.
            vel_nodes: set[int] = set()
            while len(vel_nodes) < 2:
                msg = fw.recv()
                frames.append((k, msg))
                d = decode(msg)
                if d.name == "Set_Input_Vel":
                    vel_nodes.add(d.node)
                elif d.name == "Set_Axis_State":
                    stopped = True
                apply(msg)
            k += 1
        while sum(decode(m).name == "Set_Axis_State" for _, m in frames) < 2:
            msg = fw.recv()
            frames.append((k - 1, msg))
            apply(msg)
        rc = fw.close()
        text = fw.tail()
        cfg = re.search(r"^ddmr-fw config .*$", text, re.M)
        end = re.search(r"^ddmr-fw end .*$", text, re.M)
        assert cfg and end, text
        run = Run(
            config=_fields(cfg.group(0)),
            end={k: int(v) for k, v in _fields(end.group(0)).items()},
            returncode=rc,
            frames=frames,
            final_truth=e_t,
            max_truth=max_t,
            host=host,
        )
        return run
    finally:
        if fw.proc.poll() is None:
            fw.proc.kill()
            fw.proc.wait()
        emu_bus.shutdown()


def _every_command_is_the_hosts(run: Run, steps: int) -> None:
    """Two Set_Input_Vel a step, each, bit for bit, the host core's in f32 on
    the same feedback."""
    per_step = [k for k, m in run.frames if decode(m).name == "Set_Input_Vel"]
    assert per_step[: 2 * steps] == [k for k in range(steps) for _ in range(2)]
    fw = [bytes(m.data) for _, m in run.frames if decode(m).name == "Set_Input_Vel"]
    host = [p for pair in run.host[:steps] for p in pair]
    assert fw[: 2 * steps] == host


def _stops_both_axes(run: Run, rf: RobotFile) -> None:
    """The last four frames: each axis commanded to zero, then to IDLE."""
    last = [decode(m) for _, m in run.frames[-4:]]
    assert [(d.name, d.node) for d in last] == [
        ("Set_Input_Vel", rf.right.node), ("Set_Axis_State", rf.right.node),
        ("Set_Input_Vel", rf.left.node), ("Set_Axis_State", rf.left.node),
    ]  # fmt: skip
    assert last[0].fields["vel"] == 0.0 and last[2].fields["vel"] == 0.0
    assert last[1].fields["state"] == AxisState.IDLE == last[3].fields["state"]


@pytest.fixture(scope="module")
def geared() -> RobotFile:
    return load(GEARED)


def _estop_at(step: int) -> Inject:
    def inject(k: int, emu: Emulator) -> tuple[bool, bool, bool]:
        if k == step:  # a third node's Estop to the right axis: it disarms
            node, d = emu.driver.route(encode("Estop", emu.right.node))
            emu.axes[node].on_message(d, emu.sim_t)
        return True, True, True

    return inject


def test_the_firmware_runs_the_robot_file_it_says(elf: Path, geared: RobotFile) -> None:
    """The configuration the firmware prints is the example robot file's."""
    run = run_in_loop(elf, geared, _estop_at(5))
    c, rf = run.config, geared
    assert float(c["wheel_radius"]) == rf.robot.wheel_radius
    assert float(c["wheel_separation"]) == 2 * rf.robot.half_track
    assert float(c["max_wheel_speed"]) == rf.robot.max_wheel_speed
    assert float(c["gear_ratio"]) == rf.gear_ratio
    assert c["right"] == f"{rf.right.node}/{rf.right.direction}"
    assert c["left"] == f"{rf.left.node}/{rf.left.direction}"
    assert float(c["rate"]) == rf.rate
    assert tuple(float(v) for v in c["start"].split(",")) == START
    law = rf.law()
    assert law.kind == "scheduled"
    assert tuple(float(v) for v in c["law"].split(":")[1].split(",")) == (
        law.params["zeta"], law.params["g"],
    )  # fmt: skip
    ref = preset("figure-eight")
    assert ref.kind == "figure_eight"
    p = ref.params
    assert tuple(float(v) for v in c["figure_eight"].split(",")) == (
        *p["center"], *p["amplitude"], p["period"],
    )  # fmt: skip


@pytest.mark.slow
def test_the_firmware_tracks_the_figure_eight_on_the_geared_robot(
    elf: Path, geared: RobotFile
) -> None:
    """60 s from 10 cm off: every step answered with two commands, the
    ground truth ends within the robot's resolution of the reference (the
    bound of the host's lock-step acceptance test), and the run ends with
    both axes at zero and IDLE and exit status 0."""
    run = run_in_loop(elf, geared)
    steps = int(run.config["steps"])
    assert run.end["fault"] == Fault.FINISHED and run.returncode == 0
    assert run.end["ticks"] == steps + 1  # the last tick ends the run
    assert run.end["malformed"] == 0
    assert run.max_truth > 0.1  # it did start 10 cm off
    assert run.final_truth <= final_error_bound(geared, steps / geared.rate)
    _every_command_is_the_hosts(run, steps)
    _stops_both_axes(run, geared)
    assert 0 < run.end["stack"] < 64 * 1024
    # The firmware's own figures (BENCHMARKS.md; `pytest -s` shows them).
    e = run.end
    ns = 1e9 / e["systick_hz"]  # one SysTick count in ns, = instructions at icount shift=0
    print(
        f"\nfirmware figures: {e['ticks']} ticks, compute per tick mean "
        f"{e['step_systick_sum'] / e['ticks'] * ns:.0f} max {e['step_systick_max'] * ns:.0f} "
        f"instructions (±{ns:.0f}), stack high-water {e['stack']} B, "
        f"final error {run.final_truth * 1e3:.3f} mm"
    )


def _axis_error_at(step: int) -> Inject:
    def inject(k: int, emu: Emulator) -> tuple[bool, bool, bool]:
        if k == step:  # the left drive faults on its own (a gate driver fault)
            emu.left.disarm(AxisError.DRV_FAULT, emu.sim_t)
        return True, True, True

    return inject


@pytest.mark.parametrize("inject", [_estop_at, _axis_error_at], ids=["estop", "axis error"])
def test_a_drive_error_stops_both_axes(
    elf: Path, geared: RobotFile, inject: Callable[[int], Inject]
) -> None:
    """An Estop to the right axis, or the left drive's own fault: the axis's
    next heartbeat (a 100 ms stream) carries the error; at that tick the
    firmware commands both axes to zero and IDLE and ends with the
    drive-error status."""
    run = run_in_loop(elf, geared, inject(205))
    assert run.end["fault"] == Fault.DRIVE_ERROR and run.returncode == 1
    assert run.end["ticks"] == 211  # the heartbeat at step 210 reports it
    _stops_both_axes(run, geared)


def test_a_stale_encoder_stream_stops_both_axes(elf: Path, geared: RobotFile) -> None:
    """The right axis's estimates stop at step 100 (heartbeats continue):
    after the stale-ticks limit of empty ticks, zero and IDLE."""
    run = run_in_loop(elf, geared, lambda k, emu: (True, k < 100, True))
    assert run.end["fault"] == Fault.STALE_FEEDBACK and run.returncode == 1
    assert run.end["ticks"] == 100 + STALE_TICKS
    _stops_both_axes(run, geared)


def test_lost_heartbeats_stop_both_axes(elf: Path, geared: RobotFile) -> None:
    """Heartbeats stop after step 100's (estimates continue): after the
    heartbeat timeout in ticks, zero and IDLE."""
    run = run_in_loop(elf, geared, lambda k, emu: (k <= 100, True, True))
    assert run.end["fault"] == Fault.HEARTBEAT_LOST and run.returncode == 1
    assert run.end["ticks"] == 101 + HEARTBEAT_TICKS
    _stops_both_axes(run, geared)


@pytest.mark.slow
def test_dropped_estimates_neither_stop_nor_change_the_loop(elf: Path, geared: RobotFile) -> None:
    """A third of the encoder estimates lost (each drawn independently,
    seeded): the firmware holds each axis's last position as the host does,
    so every command is still the host core's, bit for bit; no axis misses
    the stale-ticks limit in a row, so the run finishes."""
    rng = np.random.default_rng(18)
    drops = rng.random((int(geared.rate * 60) + 1, 2)) < 1 / 3
    assert drops.any(axis=0).all()
    run = run_in_loop(
        elf, geared, lambda k, emu: (True, not drops[k, 0] or k == 0, not drops[k, 1] or k == 0)
    )
    steps = int(run.config["steps"])
    assert run.end["fault"] == Fault.FINISHED and run.returncode == 0
    _every_command_is_the_hosts(run, steps)
