"""The firmware (``crates/ddmr-fw``'s ``qemu`` board) against the emulated
drives, in lockstep: ``ddmr run --firmware ELF --emulate`` and the QEMU tests.

QEMU runs the ELF on mps2-an386 with its UART on a TCP socket; python-can's
``slcan`` interface turns that socket into a CAN bus. Each period the
emulated axes advance to t = k·Ts, their encoder estimates (and every
100 ms their heartbeats) go to the firmware, then the lockstep tick frame,
and the two commands that come back are applied to the axes. No wall clock
enters the result, so a run is the same on any machine. Beside it the
host's twin runs: ddmr's odometry (f64) and controller in f32, the
firmware's arithmetic, on the same feedback, whose Set_Input_Vel payloads
the firmware's must equal bit for bit.

Every QEMU runs under a timeout and is killed, whatever happens; a firmware
that stops answering raises :class:`FirmwareError` with the tail of its
semihosting output.
"""

from __future__ import annotations

import itertools
import math
import os
import re
import shutil
import socket
import subprocess
import tempfile
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import can

from ddmr import Controller
from ddmr.can.drivers.odrive.protocol import AxisState, decode, encode
from ddmr.can.gearing import Gearing
from ddmr.can.odometry import Odometry
from ddmr.robotfile import RobotFile
from firmware_sim.emulator import Emulator
from firmware_sim.robot import emulator_config

__all__ = [
    "REALTIME_START",
    "TICK",
    "FirmwareError",
    "Inject",
    "LockstepRun",
    "QemuFirmware",
    "RealtimeRun",
    "Sends",
    "lockstep",
    "qemu_command",
    "realtime",
]

#: The firmware's lockstep tick (ddmr_fw::wheel_loop::TICK_ID): extended id, no data.
TICK = can.Message(arbitration_id=0x1DD_0000, is_extended_id=True, data=b"")
#: The frame that starts the firmware's real-time mode (its ``qemu`` board's
#: REALTIME_ID): from it on, the firmware ticks on its own SysTick.
REALTIME_START = can.Message(arbitration_id=0x1DD_0001, is_extended_id=True, data=b"")
#: A hang guard, never a timing bound: how long to wait for one reply (s).
REPLY_TIMEOUT = 20.0


class FirmwareError(RuntimeError):
    """The firmware did not answer, or QEMU did not start or end."""


def qemu_command(elf: str | os.PathLike[str], port: int, *, realtime: bool = False) -> list[str]:
    """QEMU's mps2-an386 running ``elf``, its UART0 a TCP server on ``port``.

    ``-icount shift=0,sleep=off``: virtual time counts instructions (1 ns
    each), so the firmware's SysTick times its compute exactly, and an idle
    guest's clock jumps ahead. ``realtime``: no ``-icount``, so virtual time
    is the host's clock and SysTick wraps on the wall clock's period (its
    counts then time the compute on QEMU's speed, not instructions).
    ``nodelay=on``: QEMU sends each UART byte without waiting to fill a
    packet.
    """
    clock = [] if realtime else ["-icount", "shift=0,sleep=off"]
    return [
        "qemu-system-arm", "-machine", "mps2-an386", "-cpu", "cortex-m4",
        "-nographic", "-monitor", "none", *clock,
        "-semihosting-config", "enable=on,target=native",
        "-chardev", f"socket,id=s0,host=127.0.0.1,port={port},server=on,wait=on,nodelay=on",
        "-serial", "chardev:s0", "-kernel", os.fspath(elf),
    ]  # fmt: skip


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class QemuFirmware:
    """QEMU running an ELF, its UART opened as an slcan bus (:attr:`bus`).

    Use as a context manager: leaving it kills QEMU if it still runs.
    Raises OSError when ``qemu-system-arm`` is not installed.

    ``realtime``: QEMU on the host's clock (:func:`qemu_command`).
    ``open_bus=False``: the UART's socket is left for another client (a
    bridge to a real bus, :func:`realtime`'s ``bus``); :attr:`bus` is None.
    ``bridge`` (``can.Bus`` keywords, e.g. socketcan on vcan0): python-can's
    ``can.bridge`` joins the UART to that bus, and :attr:`bus` is that bus,
    so every frame to and from the firmware crosses it, as it would cross a
    board's CAN transceiver.
    """

    def __init__(
        self,
        elf: str | os.PathLike[str],
        *,
        realtime: bool = False,
        open_bus: bool = True,
        bridge: dict[str, Any] | None = None,
    ):
        if shutil.which("qemu-system-arm") is None:
            raise OSError(
                "qemu-system-arm is not installed (Debian: apt-get install qemu-system-arm)"
            )
        if not Path(elf).is_file():
            raise FileNotFoundError(2, "No such file", os.fspath(elf))
        self.port = _free_port()
        self.log = tempfile.TemporaryFile()
        self.proc = subprocess.Popen(
            qemu_command(elf, self.port, realtime=realtime),
            stdout=self.log,
            stderr=subprocess.STDOUT,
        )
        self.bus: Any = None
        self.bridge: subprocess.Popen[bytes] | None = None
        self.bridge_log = tempfile.TemporaryFile()
        if bridge is not None:
            try:
                self.bus = can.Bus(**bridge)
                self.bridge = _start_bridge(self, bridge, self.bridge_log)
            except BaseException:
                self.kill()
                raise
            return
        if not open_bus:
            return
        try:
            self.bus = self._open()
            # Each step is a few short lines and a wait for the answer: with
            # Nagle's algorithm on, this side would hold them for the peer's
            # delayed ACK (QEMU's side has nodelay=on).
            with socket.socket(fileno=os.dup(self.bus.fileno())) as s:
                s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        except BaseException:
            self.kill()
            raise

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
                    raise FirmwareError(
                        f"QEMU's UART socket never opened:\n{self.tail()}"
                    ) from None
                time.sleep(0.05)

    def tail(self) -> str:
        """The last 3000 characters QEMU and the semihosting printed (and
        the bridge, if there is one)."""
        self.log.seek(0)
        text = self.log.read().decode(errors="replace")[-3000:]
        if self.bridge is not None:
            self.bridge_log.seek(0)
            said = self.bridge_log.read().decode(errors="replace")[-1000:]
            text += f"\ncan.bridge:\n{said}" if said else ""
        return text

    def recv(self) -> can.Message:
        msg = self.bus.recv(timeout=REPLY_TIMEOUT)
        if msg is None:
            raise FirmwareError(f"the firmware stopped answering; its output:\n{self.tail()}")
        return msg

    def close(self) -> int:
        """Closes the bus and waits for QEMU's exit status (killed if it hangs)."""
        if self.bus is not None:
            self.bus.shutdown()
        try:
            rc = self.proc.wait(timeout=REPLY_TIMEOUT)
            self._stop_bridge()
            return rc
        except subprocess.TimeoutExpired:
            self.kill()
            raise FirmwareError(f"QEMU did not exit:\n{self.tail()}") from None

    def _stop_bridge(self) -> None:
        if self.bridge is not None and self.bridge.poll() is None:
            self.bridge.terminate()
            try:
                self.bridge.wait(timeout=REPLY_TIMEOUT)
            except subprocess.TimeoutExpired:
                self.bridge.kill()
                self.bridge.wait()

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        self._stop_bridge()

    def __enter__(self) -> QemuFirmware:
        return self

    def __exit__(self, *exc: object) -> None:
        self.kill()
        self.log.close()


def _fields(line: str) -> dict[str, str]:
    return dict(kv.split("=", 1) for kv in line.split()[2:])


#: A fault injection: given the step k and the emulator, what to send this
#: step (heartbeats, the right axis's estimate, the left's), after doing
#: what it does to the emulator. Heartbeats: both or neither, or a (right,
#: left) pair; an estimate: whether to send it, or a frame sent in its place
#: (which the host's twin does not read).
Sends = tuple[bool | tuple[bool, bool], bool | can.Message, bool | can.Message]
Inject = Callable[[int, Emulator], Sends]


def _healthy(k: int, emu: Emulator) -> Sends:
    return True, True, True


@dataclass
class LockstepRun:
    """What a lockstep run saw."""

    #: the firmware's ``ddmr-fw config`` line (what it runs), as key → text
    config: dict[str, str]
    #: its ``ddmr-fw end`` line: fault (ddmr run's exit status), node (the
    #: axis supervision stopped for, -1 if none), ticks, rx, tx, malformed,
    #: stale (axis-ticks without an estimate), stack, step_systick_sum/max,
    #: systick_hz
    end: dict[str, int]
    #: QEMU's exit status: 0 finished, 1 stopped by supervision
    returncode: int
    #: every frame the firmware sent after arming, with the step it answered
    frames: list[tuple[int, can.Message]] = field(default_factory=list)
    #: each step's (right, left) Set_Input_Vel payloads of the host's twin
    host: list[tuple[bytes, bytes]] = field(default_factory=list)
    #: ground truth's and odometry's position error against the reference (m)
    final_truth: float = math.nan
    max_truth: float = math.nan
    final_odometry: float = math.nan
    #: frames sent to the firmware (feedback and ticks)
    sent: int = 0

    def commands(self) -> list[bytes]:
        """The firmware's Set_Input_Vel payloads, in order."""
        return [bytes(m.data) for _, m in self.frames if decode(m).name == "Set_Input_Vel"]

    def matching_steps(self, steps: int) -> int:
        """How many of the first ``steps`` steps the firmware answered, from
        the first, with the host twin's two payloads, bit for bit."""
        per_step: dict[int, list[bytes]] = {}
        for k, m in self.frames:
            if decode(m).name == "Set_Input_Vel":
                per_step.setdefault(k, []).append(bytes(m.data))
        n = 0
        for k, pair in enumerate(self.host[:steps]):
            if per_step.get(k) != list(pair):
                break
            n += 1
        return n

    def instructions(self) -> tuple[float, float]:
        """Instructions per control step (mean, max): exact under ``-icount
        shift=0``, where one SysTick count is 1e9/systick_hz instructions."""
        e = self.end
        per = 1e9 / e["systick_hz"]
        return e["step_systick_sum"] / max(e["ticks"], 1) * per, e["step_systick_max"] * per


def lockstep(
    elf: str | os.PathLike[str],
    rf: RobotFile,
    trajectory: Any,
    law: Any,
    start: Sequence[float],
    *,
    dynamics: bool | None = None,
    inject: Inject = _healthy,
    timeout: float = 600.0,
    bus: dict[str, Any] | None = None,
) -> LockstepRun:
    """The run described in the module's docstring, of ``elf`` built for
    ``rf``, ``trajectory``, ``law`` and ``start`` (the host's twin runs
    these; the firmware its own configuration, which its ``config`` line
    says). ``timeout`` (s of wall clock) bounds the whole run: past it QEMU
    is killed and :class:`FirmwareError` raised. ``bus`` (``can.Bus``
    keywords, e.g. socketcan on vcan0): every frame crosses that bus,
    joined to the firmware's UART by python-can's ``can.bridge``
    (:class:`QemuFirmware`'s ``bridge``); None: the UART directly.
    """
    deadline = time.monotonic() + timeout
    emu_bus = can.Bus(interface="virtual", channel=f"fw-{os.getpid()}-{time.monotonic_ns()}")
    emu = Emulator(
        emu_bus, emulator_config(rf, start=start, dynamics=dynamics, watchdog_timeout=0.0)
    )
    dt = 1.0 / rf.rate
    try:
        with QemuFirmware(elf, bridge=bus) as fw:
            sent = 0

            def send(msg: can.Message) -> None:
                nonlocal sent
                fw.bus.send(msg)
                sent += 1

            def apply(msg: can.Message) -> None:
                node, d = emu.driver.route(msg)
                for reply in emu.axes[node].on_message(d, emu.sim_t):
                    send(reply)

            # The host's twin: ddmr's odometry (f64) and controller (f32, as
            # the M4F runs it), each wheel geared as ddmr.can's axes gear it.
            ctl = Controller(rf.robot, law, trajectory, dt, "float32")
            odo = Odometry(rf.robot, tuple(start))
            gears = (Gearing(rf.gear_ratio, rf.right.direction),
                     Gearing(rf.gear_ratio, rf.left.direction))  # fmt: skip
            host: list[tuple[bytes, bytes]] = []
            last = [math.nan, math.nan]  # the positions (motor rev) last sent
            emu.start_clock(0.0)
            for _ in range(6):  # Clear_Errors, Set_Controller_Mode, Set_Axis_State a side
                apply(fw.recv())
            frames: list[tuple[int, can.Message]] = []
            max_t = e_t = e_o = math.nan
            hb_every = max(1, round(emu.config.heartbeat_period / dt))
            k = 0
            stopped = False
            while not stopped:
                if time.monotonic() > deadline:
                    raise FirmwareError(f"the run took more than {timeout:g} s:\n{fw.tail()}")
                t = k * dt
                emu.advance(t)
                x, y, _ = emu.pose
                ref = trajectory.sample(t)
                e_t = math.hypot(x - ref[0], y - ref[1])
                max_t = e_t if math.isnan(max_t) else max(max_t, e_t)
                heartbeats, right, left = inject(k, emu)
                beats = heartbeats if isinstance(heartbeats, tuple) else (heartbeats,) * 2
                for ax, beat in zip((emu.right, emu.left), beats):
                    if beat and k % hb_every == 0:
                        send(ax.heartbeat())
                for i, (ax, go) in enumerate(((emu.right, right), (emu.left, left))):
                    if isinstance(go, can.Message):
                        send(go)
                    elif go:
                        est = ax.encoder_estimates()
                        last[i] = decode(est).fields["pos"]
                        send(est)
                q = odo.update(*(g.wheel_turns(p) for g, p in zip(gears, last)))
                e_o = math.hypot(q[0] - ref[0], q[1] - ref[1])
                w = ctl.step(q, t).wheel
                r_cmd, l_cmd = (
                    encode("Set_Input_Vel", n, vel=g.motor_vel(wi, "float32"), torque_ff=0.0)
                    for g, n, wi in zip(gears, (rf.right.node, rf.left.node), w)
                )
                host.append((bytes(r_cmd.data), bytes(l_cmd.data)))
                send(TICK)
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
        if not (cfg and end):
            raise FirmwareError(f"the firmware's report is missing:\n{text}")
        return LockstepRun(
            config=_fields(cfg.group(0)),
            end={key: int(v) for key, v in _fields(end.group(0)).items()},
            returncode=rc,
            frames=frames,
            host=host,
            final_truth=e_t,
            max_truth=max_t,
            final_odometry=e_o,
            sent=sent,
        )
    finally:
        emu_bus.shutdown()


@dataclass
class RealtimeRun:
    """What a real-time run saw (:func:`realtime`)."""

    #: the firmware's ``ddmr-fw config`` line, as key → text
    config: dict[str, str]
    #: its ``ddmr-fw end`` line (``realtime=1``): fault, ticks, rx, tx,
    #: malformed, stack, step_systick_sum/max, systick_hz, overruns,
    #: late_systick_sum/max
    end: dict[str, int]
    #: QEMU's exit status: 0 finished, 1 stopped by supervision
    returncode: int
    #: every frame the firmware sent after arming, with the host's
    #: monotonic time (s) when the emulator received it
    frames: list[tuple[float, can.Message]] = field(default_factory=list)
    #: ground truth's position error against the reference at each command
    #: pair's arrival, final and max, and odometry's final (m)
    final_truth: float = math.nan
    max_truth: float = math.nan
    final_odometry: float = math.nan
    #: frames the emulator sent to the firmware (feedback and the start)
    sent: int = 0

    def command_times(self, node: int) -> list[float]:
        """When each Set_Input_Vel to ``node`` arrived (host monotonic s)."""
        out = []
        for t, m in self.frames:
            d = decode(m)
            if d.name == "Set_Input_Vel" and d.node == node:
                out.append(t)
        return out

    def command_rate(self, node: int) -> float:
        """Commands to ``node`` a second of wall clock, first to last."""
        t = self.command_times(node)
        return (len(t) - 1) / (t[-1] - t[0]) if len(t) > 1 and t[-1] > t[0] else math.nan

    def period_jitter(self, node: int, period: float) -> tuple[float, float]:
        """How far the intervals between commands to ``node`` strayed from
        ``period`` (s): the 99th percentile and the largest."""
        t = self.command_times(node)
        dev = sorted(abs(b - a - period) for a, b in itertools.pairwise(t))
        if not dev:
            return math.nan, math.nan
        return dev[min(len(dev) - 1, math.ceil(0.99 * len(dev)) - 1)], dev[-1]


class _Tap(can.BusABC):  # type: ignore[misc]
    """The emulator's bus, seen on the way (all in the emulator's thread):
    ``on_recv`` gets each frame the emulator receives; each it sends goes
    on only where ``forward`` says so, and then to ``on_send``."""

    def __init__(
        self,
        bus: can.BusABC,
        on_recv: Callable[[can.Message], None],
        forward: Callable[[can.Message], bool],
        on_send: Callable[[can.Message], None],
    ):
        self.inner, self.on_recv, self.forward, self.on_send = bus, on_recv, forward, on_send
        super().__init__(channel=getattr(bus, "channel_info", "tap"))

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        msg = self.inner.recv(timeout=timeout)
        if msg is not None:
            self.on_recv(msg)
        return msg, False

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        if msg.is_extended_id or self.forward(msg):
            self.inner.send(msg, timeout=timeout)
            self.on_send(msg)

    def shutdown(self) -> None:  # the inner bus is the caller's to close
        super().shutdown()


def _bridge_command(port: int, bus: dict[str, Any]) -> list[str]:
    """python-can's ``can.bridge`` joining the firmware's UART socket (as
    an slcan bus) to ``bus`` (``can.Bus`` keywords: interface, channel)."""
    import sys

    return [
        sys.executable, "-m", "can.bridge",
        "--bus1-interface", "slcan", "--bus1-channel", f"socket://127.0.0.1:{port}",
        "--bus1-bus-kwargs", "sleep_after_open=0",
        "--bus2-interface", str(bus["interface"]), "--bus2-channel", str(bus["channel"]),
    ]  # fmt: skip


def _start_bridge(fw: QemuFirmware, bus: dict[str, Any], log: Any) -> subprocess.Popen[bytes]:
    """``can.bridge`` from ``fw``'s UART to ``bus``, once QEMU listens (it
    says so on its output; a probe would take the one connection it serves)."""
    deadline = time.monotonic() + REPLY_TIMEOUT
    while "waiting for connection" not in fw.tail():
        if time.monotonic() > deadline or fw.proc.poll() is not None:
            raise FirmwareError(f"QEMU's UART socket never opened:\n{fw.tail()}")
        time.sleep(0.02)
    return subprocess.Popen(_bridge_command(fw.port, bus), stdout=log, stderr=subprocess.STDOUT)


def realtime(
    elf: str | os.PathLike[str],
    rf: RobotFile,
    trajectory: Any,
    start: Sequence[float],
    *,
    duration: float,
    dynamics: bool | None = None,
    bus: dict[str, Any] | None = None,
    timeout: float | None = None,
) -> RealtimeRun:
    """``elf`` in real time: QEMU on the host's clock, the firmware ticking
    on its own SysTick, the emulator (:meth:`Emulator.run`) serving its
    drives on the wall clock, as it serves a host loop: encoder estimates
    every 10 ms, heartbeats every 100 ms, commands applied as they arrive,
    the axes' watchdogs on. Until both axes report closed loop (the
    firmware's arm sequence applied) the emulator's frames are held back,
    as from a loop not yet started; then a pair of estimates and the start
    frame go. The run ends when the firmware has stopped both axes (zero,
    then IDLE).

    ``bus`` None: the emulator serves the firmware's UART directly (its
    slcan bus). Else ``bus`` holds ``can.Bus`` keywords (e.g. interface
    socketcan, channel vcan0): python-can's ``can.bridge`` joins the UART
    to that bus and the emulator serves it there, as drives on a real bus.

    ``duration``: the run's length (s), which the firmware was built with.
    ``timeout`` (s of wall clock, default ``duration`` and 30 s) bounds
    the whole run: past it QEMU is killed and :class:`FirmwareError` raised.
    Nothing here asserts timing: the figures are measured, for the caller.
    """
    limit = (duration + 30.0) if timeout is None else timeout
    dt = 1.0 / rf.rate
    cfg = emulator_config(rf, start=start, dynamics=dynamics)
    right, left = rf.right.node, rf.left.node
    gears = {right: Gearing(rf.gear_ratio, rf.right.direction),
             left: Gearing(rf.gear_ratio, rf.left.direction)}  # fmt: skip
    frames: list[tuple[float, can.Message]] = []
    odo = Odometry(rf.robot, tuple(start))
    pos: dict[int, float] = {}
    fresh: set[int] = set()
    armed: set[int] = set()  # axes whose heartbeat said closed loop
    primed: set[int] = set()  # axes whose estimate went to the firmware
    state = {"sent": 0, "started": False, "commanding": False, "idle": 0, "k": 0}
    errors = {"truth": math.nan, "max": math.nan, "odo": math.nan, "q": tuple(start)}
    done = threading.Event()
    emu: Emulator

    def on_recv(msg: can.Message) -> None:
        now = time.monotonic()
        try:
            d = decode(msg)
        except ValueError:
            return
        if not state["commanding"] and d.name != "Set_Input_Vel":
            return  # the arm sequence
        state["commanding"] = True
        frames.append((now, msg))
        if d.name == "Set_Input_Vel" and d.node == right:
            ref = trajectory.sample(state["k"] * dt)
            x, y, _ = emu.pose
            e = math.hypot(x - ref[0], y - ref[1])
            errors["truth"] = e
            errors["max"] = e if math.isnan(errors["max"]) else max(errors["max"], e)
            q = errors["q"]
            errors["odo"] = math.hypot(q[0] - ref[0], q[1] - ref[1])
            state["k"] += 1
        elif d.name == "Set_Axis_State":
            state["idle"] += 1
            if state["idle"] >= 2:
                done.set()

    def forward(msg: can.Message) -> bool:
        """Whether the emulator's frame goes to the firmware; the start
        frame goes once both axes report closed loop, right after a pair
        of estimates (so the first tick, one period later, has them)."""
        if state["started"]:
            return True
        d = decode(msg)
        if d.name == "Heartbeat" and d.fields["axis_state"] == AxisState.CLOSED_LOOP_CONTROL:
            armed.add(d.node)
        elif d.name == "Get_Encoder_Estimates" and armed >= {right, left}:
            primed.add(d.node)
            return True
        return False

    def after_send(msg: can.Message) -> None:
        state["sent"] += 1
        if msg.is_extended_id:
            return  # the start frame
        d = decode(msg)
        if d.name == "Get_Encoder_Estimates":
            pos[d.node] = d.fields["pos"]
            fresh.add(d.node)
            if fresh >= {right, left}:
                fresh.clear()
                errors["q"] = odo.update(*(gears[n].wheel_turns(pos[n]) for n in (right, left)))
        if not state["started"] and primed >= {right, left}:
            state["started"] = True
            tap.send(REALTIME_START)

    bridge: subprocess.Popen[bytes] | None = None
    bridge_log = tempfile.TemporaryFile()
    outer: can.BusABC | None = None
    failure: list[BaseException] = []
    with QemuFirmware(elf, realtime=True, open_bus=bus is None) as fw:
        try:
            if bus is None:
                inner = fw.bus
            else:
                outer = can.Bus(**bus)
                bridge = _start_bridge(fw, bus, bridge_log)
                inner = outer
            tap = _Tap(inner, on_recv, forward, after_send)
            emu = Emulator(tap, cfg)

            def serve() -> None:
                try:
                    emu.run(limit)
                except BaseException as e:  # reported by the main thread
                    failure.append(e)
                    done.set()

            th = threading.Thread(target=serve, name="firmware_sim", daemon=True)
            th.start()
            finished = done.wait(limit)
            emu.stop()
            th.join(REPLY_TIMEOUT)
            tap.shutdown()
            if failure and state["idle"] < 2:
                raise failure[0]  # the bus failed before the run ended
            if not finished:
                bridge_log.seek(0)
                said = bridge_log.read().decode(errors="replace")[-2000:]
                raise FirmwareError(
                    f"the firmware did not stop both axes within {limit:g} s:\n{fw.tail()}"
                    + (f"\ncan.bridge:\n{said}" if bridge is not None else "")
                )
            if bridge is not None:
                bridge.kill()
                bridge.wait()
            rc = fw.close()
            text = fw.tail()
        finally:
            if bridge is not None and bridge.poll() is None:
                bridge.kill()
                bridge.wait()
            bridge_log.close()
            if outer is not None:
                outer.shutdown()
            elif fw.bus is not None and fw.proc.poll() is None:
                fw.kill()
                fw.bus.shutdown()
    cfg_line = re.search(r"^ddmr-fw config .*$", text, re.M)
    end = re.search(r"^ddmr-fw end .*$", text, re.M)
    if not (cfg_line and end):
        raise FirmwareError(f"the firmware's report is missing:\n{text}")
    return RealtimeRun(
        config=_fields(cfg_line.group(0)),
        end={key: int(v) for key, v in _fields(end.group(0)).items()},
        returncode=rc,
        frames=frames,
        final_truth=errors["truth"],
        max_truth=errors["max"],
        final_odometry=errors["odo"],
        sent=state["sent"],
    )
