"""The motor-driver seam is real: a second protocol, written here, drives a run.

"Acme" is a made-up vendor with 29-bit ids and its own layout (nothing like
ODrive's CAN Simple); its driver satisfies :class:`ddmr.can.drivers.MotorDriver`
and nothing else, and a fake Acme node on python-can's virtual bus answers
it. :func:`ddmr.can.runner.run` must arm both axes, run the loop to the end,
and disarm them, through the seam alone. The registries' tests check that
every vendor folder is registered and that what is registered satisfies the
seam's protocols.
"""

from __future__ import annotations

import itertools
import math
import struct
import threading
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import can
import pytest

from ddmr import Gains
from ddmr.can.axis import Axis
from ddmr.can.drivers import (
    DRIVERS,
    Backend,
    DriveFault,
    Encoder,
    FrameError,
    MotorDriver,
    Other,
    Report,
    Status,
    VelocityInput,
    get_driver,
)
from ddmr.can.presets import preset
from ddmr.can.runner import RunConfig, run
from ddmr.can.supervision import Fault
from firmware_sim.drivers import EmulatedAxis, EmulatedDriver, get_emulated

ROOT = Path(__file__).resolve().parents[2]

# Acme's wire format: id = 0xAC << 16 | command << 8 | node, always extended.
VENDOR = 0xAC
VEL, MODE, STATE, ASK, STATUS, ENC = 0x10, 0x11, 0x12, 0x13, 0x20, 0x21
IDLE, RUNNING = 0, 1


def acme_id(cmd: int, node: int) -> int:
    return VENDOR << 16 | cmd << 8 | node


def acme(cmd: int, node: int, data: bytes = b"") -> can.Message:
    return can.Message(arbitration_id=acme_id(cmd, node), data=data, is_extended_id=True)


def parse(msg: can.Message) -> tuple[int, int]:
    """(command, node) of an Acme frame; FrameError for anything else."""
    if not msg.is_extended_id or msg.arbitration_id >> 16 != VENDOR:
        raise FrameError(f"not an Acme frame: {msg.arbitration_id:#x}")
    return msg.arbitration_id >> 8 & 0xFF, msg.arbitration_id & 0xFF


class AcmeDriver:
    """A minimal driver: what the seam asks for, and nothing more."""

    name = "acme"
    status_period = 0.05
    encoder_period = 0.01
    axis_type = Axis

    def check_node(self, name: str, node: object) -> int:
        if not (isinstance(node, int) and 0 <= node <= 0xFF):
            raise ValueError(f"{name} must be an integer in 0..=255, got {node!r}")
        return node

    def velocity_command(self, node: int, motor_turns_s: float) -> can.Message:
        return acme(VEL, node, struct.pack("<f", motor_turns_s))

    def read(self, msg: can.Message) -> Report:
        cmd, node = parse(msg)
        if cmd == STATUS and len(msg.data) == 5:
            state, faults = struct.unpack("<BI", bytes(msg.data))
            return Status(node, state, state == RUNNING, state == IDLE, faults)
        if cmd == ENC and len(msg.data) == 8:
            pos, vel = struct.unpack("<ff", bytes(msg.data))
            return Encoder(node, pos, vel)
        if cmd in (VEL, MODE, STATE, ASK):
            return Other(node)
        raise FrameError(f"bad Acme frame {cmd:#x} of {len(msg.data)} bytes")

    def configure(
        self, node: int, mode: VelocityInput, limits: tuple[float, float] | None
    ) -> Sequence[can.Message]:
        return [acme(MODE, node, bytes([mode == VelocityInput.VEL_RAMP]))]

    def arm(self, node: int, retry: bool) -> Sequence[can.Message]:
        return [acme(STATE, node, bytes([RUNNING]))]

    def disarm(self, node: int) -> Sequence[can.Message]:
        return [acme(STATE, node, bytes([IDLE]))]

    def status_request(self, node: int) -> can.Message | None:
        return acme(ASK, node)

    def describe_faults(self, faults: int) -> str:
        return f"acme faults {faults:#x}"

    def state_name(self, state: int) -> str:
        return {IDLE: "idle", RUNNING: "running"}.get(state, str(state))


@dataclass
class FakeAxis:
    """An Acme axis: follows its velocity at once while running."""

    state: int = IDLE
    vel: float = 0.0  # turn/s
    pos: float = 0.0  # turns
    commands: list[float] = field(default_factory=list)
    modes: list[int] = field(default_factory=list)
    moved: bool = False


class FakeNode:
    """Two Acme axes on a virtual bus, reporting every 10 ms (status every 50 ms)."""

    def __init__(self, channel: str, nodes: Sequence[int], bus: can.BusABC | None = None):
        self.bus = bus or can.Bus(interface="virtual", channel=channel)
        self._own_bus = bus is None
        self.axes = {n: FakeAxis() for n in nodes}
        self.received: list[can.Message] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, daemon=True)

    def _status(self, node: int) -> can.Message:
        return acme(STATUS, node, struct.pack("<BI", self.axes[node].state, 0))

    def _apply(self, msg: can.Message) -> None:
        self.received.append(msg)
        cmd, node = parse(msg)
        ax = self.axes.get(node)
        if ax is None:
            return
        if cmd == VEL:
            (v,) = struct.unpack("<f", bytes(msg.data))
            ax.commands.append(v)
            ax.vel = v if ax.state == RUNNING else 0.0
        elif cmd == MODE:
            ax.modes.append(msg.data[0])
        elif cmd == STATE:
            ax.state = msg.data[0]
            if ax.state == IDLE:
                ax.vel = 0.0
        elif cmd == ASK:
            self.bus.send(self._status(node))

    def _serve(self) -> None:
        last = next_enc = next_status = time.monotonic()
        while not self._stop.is_set():
            msg = self.bus.recv(timeout=0.002)
            now = time.monotonic()
            for ax in self.axes.values():
                ax.pos += ax.vel * (now - last)
                ax.moved = ax.moved or ax.vel != 0.0
            last = now
            if msg is not None:
                self._apply(msg)
            if now >= next_enc:
                for n, ax in self.axes.items():
                    self.bus.send(acme(ENC, n, struct.pack("<ff", ax.pos, ax.vel)))
                next_enc += 0.01
            if now >= next_status:
                for n in self.axes:
                    self.bus.send(self._status(n))
                next_status += 0.05

    def __enter__(self) -> FakeNode:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(5)
        if self._own_bus:
            self.bus.shutdown()


_channels = itertools.count()


@contextmanager
def host(channel: str) -> Iterator[can.BusABC]:
    bus = can.Bus(interface="virtual", channel=channel)
    try:
        yield bus
    finally:
        bus.shutdown()


def _satisfies(obj: object, proto: type) -> list[str]:
    """The members of ``proto`` (a typing.Protocol) that ``obj`` lacks."""
    names = set(getattr(proto, "__annotations__", {})) | {
        n
        for n, v in vars(proto).items()
        if (callable(v) or isinstance(v, property)) and not n.startswith("_")
    }
    return sorted(n for n in names if not hasattr(obj, n))


def test_acme_satisfies_the_protocol() -> None:
    assert _satisfies(AcmeDriver(), MotorDriver) == []


def test_a_second_protocol_drives_a_run_to_its_end() -> None:
    channel = f"ddmr-acme-{next(_channels)}"
    drv: MotorDriver = AcmeDriver()
    cfg = RunConfig(
        trajectory=preset("line"),
        law=Gains.scheduled(0.9, 85.0),
        duration=0.5,
        left_node=7,
        right_node=200,  # beyond ODrive's 0..=63: only Acme's check applies
        input_mode=VelocityInput.VEL_RAMP,
        driver=drv,
    )
    with FakeNode(channel, (7, 200)) as node, host(channel) as bus:
        s = run(bus, cfg)
        time.sleep(0.05)  # the node thread has handled the last frames
    assert s.fault == Fault.FINISHED, s.reason
    assert s.steps + s.timing.skipped == cfg.steps
    assert s.stopped  # both statuses reported idle after the disarm
    assert s.counters.malformed == 0 and s.counters.tx_errors == 0
    # Every frame the host sent was Acme's, with 29-bit ids.
    assert node.received and all(m.is_extended_id for m in node.received)
    for ax in node.axes.values():
        assert ax.modes and set(ax.modes) == {1}  # VEL_RAMP, configured before arming
        assert ax.moved and any(c != 0.0 for c in ax.commands)
        assert ax.commands[-1] == 0.0 and ax.state == IDLE
    # The host's odometry came from the node's encoder frames: the robot moved.
    assert math.dist(s.final_pose[:2], cfg.start[:2]) > 0.0


def test_every_vendor_folder_is_registered() -> None:
    """A vendor folder left out of the registry is unreachable: caught here.
    The one registry names each driver's host package and its emulator's."""
    for folder, ref in (
        (ROOT / "python" / "ddmr" / "can" / "drivers", lambda b: b.driver),
        (ROOT / "firmware_sim" / "drivers", lambda b: b.emulator),
    ):
        vendors = {p.name for p in folder.iterdir() if (p / "__init__.py").is_file()}
        assert vendors == set(DRIVERS), folder
        for name, backend in DRIVERS.items():
            assert isinstance(backend, Backend)
            package = ".".join(folder.relative_to(ROOT).parts).removeprefix("python.")
            assert ref(backend).startswith(f"{package}.{name}:"), (name, ref(backend))


@pytest.mark.parametrize("name", sorted(DRIVERS))
def test_registered_drivers_satisfy_the_seam(name: str) -> None:
    drv = get_driver(name)
    assert drv.name == name
    assert _satisfies(drv, MotorDriver) == []
    assert issubclass(drv.axis_type, Axis)
    assert 0 < drv.encoder_period <= drv.status_period


@pytest.mark.parametrize("name", sorted(DRIVERS))
def test_registered_emulated_drivers_satisfy_the_seam(name: str) -> None:
    import numpy as np

    emu = get_emulated(name)
    assert emu.name == name
    assert _satisfies(emu, EmulatedDriver) == []
    ax = emu.axis(emu.check_node("node", 1), emu.config_type(), np.random.default_rng(0))
    assert _satisfies(ax, EmulatedAxis) == []
    # Its own frames route back to it.
    assert emu.route(ax.heartbeat())[0] == emu.route(ax.encoder_estimates())[0] == 1


@pytest.mark.parametrize("name", ["acme", 3, ""])
def test_an_unknown_driver_is_refused_by_name(name: object) -> None:
    with pytest.raises(ValueError, match="driver must be one of odrive"):
        RunConfig(trajectory=preset("line"), law=Gains.scheduled(0.9, 85.0), driver=name)  # type: ignore[arg-type]
    if isinstance(name, str):
        with pytest.raises(ValueError, match="driver must be one of odrive"):
            get_driver(name)
        with pytest.raises(ValueError, match="driver must be one of odrive"):
            get_emulated(name)


def test_frames_of_another_protocol_are_malformed_to_the_driver() -> None:
    odrive = get_driver("odrive")
    with pytest.raises(FrameError):
        odrive.read(acme(ENC, 1, bytes(8)))
    with pytest.raises(FrameError):
        AcmeDriver().read(odrive.velocity_command(1, 0.5))
    report = odrive.read(odrive.velocity_command(1, 0.5))
    assert report == Other(1)
    assert not isinstance(report, (Status, Encoder, DriveFault))


class EmulatedAcme:
    """Acme's emulator as the registry names it: what ``ddmr run --emulate`` starts."""

    name = "acme"
    nodes: ClassVar[list[FakeNode]] = []

    def start(self, bus: can.BusABC, *, start: object, robot: object, dynamics: object) -> Any:
        node = FakeNode("", (robot.left.node, robot.right.node), bus=bus).__enter__()  # type: ignore[attr-defined]
        self.nodes.append(node)

        class Running:
            pose = (0.0, 0.0, 0.0)

            def stop(self) -> None:
                node.__exit__()

        return Running()


ACME = AcmeDriver()
EMULATED_ACME = EmulatedAcme()


def test_emulate_starts_the_emulator_of_the_chosen_driver(monkeypatch, capsys) -> None:
    """``ddmr run --driver acme --emulate``: Acme's emulator answers, not ODrive's.

    Acme is registered as a vendor's own package would be, by one row naming
    its driver and its emulator; the run then speaks only Acme's frames."""
    from ddmr import cli
    from ddmr.can import drivers

    monkeypatch.setitem(
        drivers.DRIVERS, "acme", Backend(f"{__name__}:ACME", f"{__name__}:EMULATED_ACME")
    )
    EmulatedAcme.nodes.clear()
    channel = f"ddmr-acme-emulate-{next(_channels)}"
    status = cli.main(
        ["run", "--driver", "acme", "--emulate", "--interface", "virtual", "--channel", channel,
         "--trajectory", "line", "--duration", "0.3", "--quiet"]
    )  # fmt: skip
    out = capsys.readouterr()
    assert status == 0, out.err
    (node,) = EmulatedAcme.nodes
    assert node.received and all(parse(m)[1] in node.axes for m in node.received)
    assert all(ax.moved and ax.state == IDLE for ax in node.axes.values())


def test_a_driver_without_an_emulator_cannot_be_emulated(monkeypatch, capsys) -> None:
    from ddmr import cli
    from ddmr.can import drivers

    monkeypatch.setitem(drivers.DRIVERS, "acme", Backend(f"{__name__}:ACME"))
    with pytest.raises(SystemExit) as e:
        cli.main(["run", "--driver", "acme", "--emulate", "--interface", "virtual"])
    assert e.value.code == 2
    assert "driver 'acme' has no emulator" in capsys.readouterr().err
