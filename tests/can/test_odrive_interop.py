"""Interoperability with third-party ODrive software on python-can's virtual bus.

1. odrive-can's asyncio client ``ODriveCAN`` (2.1.0) drives ddmr's emulator,
   built as ``ddmr emulate`` builds it: arm, velocity commands (the encoder
   feedback follows), limits, requests, estop, clear errors, the watchdog.
2. ddmr's runner drives two of odrive-can's ``ODriveCANMock`` axes end to end.

Known defects of odrive-can 2.1.0, worked around here and only here:
- The client's message task dies on the first frame whose length differs from
  its DBC (cantools raises, only KeyError is caught): every test checks that
  task is still alive, and a listener checks every frame's length, so such a
  frame fails the test by name instead of as a timeout later.
- The mock sends encoder estimates every 100 ms, not ODrive's 10 ms: the
  tests start its loops themselves, with the encoder at 10 ms.
- The client matches a reply to its request by id alone, so asking for a
  cyclic message (``get_encoder_estimates``) takes the next periodic frame as
  a second reply, which then blocks its message task: the tests request only
  messages the drive does not send unasked.

No assertion is on wall-clock time: waits poll the state with a generous bound.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import logging
import threading
import time
from collections.abc import Callable, Iterator

import can
import cantools
import pytest
from odrive_can.mock import ODriveCANMock
from odrive_can.odrive import DriveError, ODriveCAN
from odrive_can.utils import get_dbc_path

from ddmr import Gains
from ddmr.can.drivers.odrive.protocol import AxisError
from ddmr.can.presets import preset
from ddmr.can.runner import RunConfig, run
from firmware_sim import Emulator, make_config

DBC = cantools.database.load_file(str(get_dbc_path("odrive-cansimple-0.6.10")))
_channels = itertools.count()

# odrive-can logs every frame at debug level and warns on each of its own
# RTR requests it sees: keep the test output readable.
logging.getLogger("odrive").setLevel(logging.ERROR)


@pytest.fixture
def channel() -> str:
    return f"ddmr-interop-{next(_channels)}"


class LengthGuard(can.Listener):
    """Records every data frame whose length is not its DBC's (the client's defect)."""

    def __init__(self) -> None:
        self.bad: list[str] = []

    def on_message_received(self, msg: can.Message) -> None:
        if msg.is_remote_frame:
            return
        try:
            m = DBC.get_message_by_frame_id(msg.arbitration_id)
        except KeyError:
            self.bad.append(f"unknown id {msg.arbitration_id:#x}")
            return
        if len(msg.data) != m.length:
            self.bad.append(f"{m.name}: {len(msg.data)} bytes, DBC says {m.length}")


@contextlib.contextmanager
def emulator_on(channel: str) -> Iterator[tuple[Emulator, LengthGuard]]:
    """The emulator as ``ddmr emulate`` builds it (default config), and a guard."""
    bus = can.Bus(interface="virtual", channel=channel)
    emu = Emulator(bus, make_config())
    th = emu.run_in_thread()
    guard_bus = can.Bus(interface="virtual", channel=channel)
    guard = LengthGuard()
    notifier = can.Notifier(guard_bus, [guard])
    try:
        yield emu, guard
    finally:
        emu.stop()
        th.join(5)
        notifier.stop()
        guard_bus.shutdown()
        bus.shutdown()


async def until(ok: Callable[[], bool], what: str, bound: float = 5.0) -> None:
    """Polls ``ok`` (event-loop friendly) until true, failing after ``bound`` s."""
    end = time.monotonic() + bound
    while not ok():
        if time.monotonic() > end:
            raise AssertionError(f"gave up waiting for {what}")
        await asyncio.sleep(0.01)


def heartbeat(drv: ODriveCAN) -> dict:
    assert drv._last_heartbeat is not None
    return drv._last_heartbeat.data


@pytest.mark.slow
def test_odrive_can_client_drives_the_emulator(channel: str) -> None:
    with emulator_on(channel) as (emu, guard):
        asyncio.run(_drive_with_the_client(channel, emu))
    assert guard.bad == []


async def _drive_with_the_client(channel: str, emu: Emulator) -> None:
    drv = ODriveCAN(axis_id=0, can_bus=can.Bus(interface="virtual", channel=channel))
    feedback: list[dict] = []
    drv.feedback_callback = lambda msg, _drv: feedback.append(msg.data)
    feeding = {"on": True, "vel": 0.0}

    async def feed_watchdog() -> None:
        # Like odrive-can's own watchdog example: setpoints at 50 Hz.
        while True:
            if feeding["on"]:
                drv.set_input_vel(feeding["vel"])
            await asyncio.sleep(0.02)

    feeder = asyncio.create_task(feed_watchdog())
    try:
        await asyncio.wait_for(drv.start(), 5)
        drv.check_alive()
        drv.check_errors()
        assert drv.axis_state == "IDLE"
        axis = emu.left  # node 0

        # Arm: what odrive-can's velocity example sends.
        drv.clear_errors()
        drv.set_linear_count(0)  # Set_Absolute_Position
        drv.set_controller_mode("VELOCITY_CONTROL", "VEL_RAMP")
        await drv.set_axis_state("CLOSED_LOOP_CONTROL")
        assert axis.armed and axis.input_mode == 2

        # Velocity: the encoder feedback follows the command.
        feeding["vel"] = 1.0
        await until(lambda: feedback and feedback[-1]["Vel_Estimate"] == 1.0, "vel 1.0")
        n = len(feedback)
        await until(lambda: len(feedback) > n + 5, "more estimates")
        pos = [f["Pos_Estimate"] for f in feedback[n:]]
        assert all(b >= a for a, b in itertools.pairwise(pos)) and pos[-1] > pos[0]

        # Limits: the drive clamps the setpoint to vel_limit.
        drv.set_limits(velocity_limit=1.5, current_limit=5.0)
        feeding["vel"] = 3.0
        await until(lambda: feedback[-1]["Vel_Estimate"] == 1.5, "vel clamped to 1.5")
        assert axis.vel_limit == 1.5 and axis.current_limit == 5.0

        # Requests, answered on the same id.
        bus = await drv.get_bus_voltage_current()
        assert bus["Bus_Voltage"] == pytest.approx(24.0)
        # (Not get_encoder_estimates: see the module's note.)
        temps = await drv._request("Get_Temperature")
        assert temps["FET_Temperature"] == pytest.approx(35.0)
        iq = await drv.get_iq()
        assert set(iq) == {"Iq_Setpoint", "Iq_Measured"}

        # Estop: disarms with ESTOP_REQUESTED, reported in the heartbeat.
        drv._send_message("Estop")  # odrive-can has no method for it
        await until(lambda: heartbeat(drv)["Axis_State"] == "IDLE", "estop")
        assert heartbeat(drv)["Axis_Error"] == "ESTOP_REQUESTED"
        with pytest.raises(DriveError, match="ESTOP_REQUESTED"):
            drv.check_errors()

        # Clear errors and arm again.
        drv.clear_errors()
        await until(lambda: heartbeat(drv)["Axis_Error"] == "NONE", "errors cleared")
        await drv.set_axis_state("CLOSED_LOOP_CONTROL")

        # Watchdog: silence disarms the axis with WATCHDOG_TIMER_EXPIRED.
        feeding["on"] = False
        await until(lambda: heartbeat(drv)["Axis_Error"] == "WATCHDOG_TIMER_EXPIRED", "watchdog")
        assert heartbeat(drv)["Axis_State"] == "IDLE"
        assert axis.axis_error == AxisError.WATCHDOG_TIMER_EXPIRED
        await until(lambda: feedback[-1]["Vel_Estimate"] == 0.0, "wheel stopped")

        assert drv._msg_task is not None and not drv._msg_task.done()  # the client lives
        assert axis.refused == 0
    finally:
        feeder.cancel()
        drv.stop()


# ddmr's runner against odrive-can's mock ----------------------------------------


class MockAxes:
    """Two ODriveCANMock axes served by an asyncio loop in a thread."""

    def __init__(self, channel: str, nodes: tuple[int, int]) -> None:
        self.channel = channel
        self.nodes = nodes
        self.mocks: list[ODriveCANMock] = []
        self.ready = threading.Event()
        self._loop: asyncio.AbstractEventLoop | None = None
        self._tasks: list[asyncio.Task] = []
        self._thread = threading.Thread(target=lambda: asyncio.run(self._main()), daemon=True)

    async def _main(self) -> None:
        self._loop = asyncio.get_running_loop()
        for node in self.nodes:
            m = ODriveCANMock(node, can.Bus(interface="virtual", channel=self.channel))
            self.mocks.append(m)
            # The mock's own main() sends encoder estimates at 100 ms (a defect):
            # ODrive's default is 10 ms.
            self._tasks += [
                asyncio.create_task(m.heartbeat_loop()),
                asyncio.create_task(m.encoder_loop(delay=0.01)),
                asyncio.create_task(m.message_handler()),
            ]
        self.ready.set()
        with contextlib.suppress(asyncio.CancelledError):
            await asyncio.gather(*self._tasks)

    def __enter__(self) -> MockAxes:
        self._thread.start()
        assert self.ready.wait(5)
        return self

    def __exit__(self, *exc: object) -> None:
        assert self._loop is not None
        # All at once: the first cancel ends the gather, and the loop may be
        # closed before a second call_soon_threadsafe gets to it.
        tasks = list(self._tasks)
        self._loop.call_soon_threadsafe(lambda: [t.cancel() for t in tasks])
        self._thread.join(5)
        for m in self.mocks:
            m.notifier.stop()
            m.bus.shutdown()


@pytest.mark.slow
def test_the_runner_drives_two_odrive_can_mocks_end_to_end(channel: str) -> None:
    cfg = RunConfig(
        trajectory=preset("figure-eight"),
        law=Gains.scheduled(0.9, 85.0),
        duration=3.0,
        left_node=0,
        right_node=1,
        startup_timeout=10.0,  # the mock takes 0.5 s per Set_Axis_State, one at a time
    )
    with MockAxes(channel, (0, 1)) as axes:
        bus = can.Bus(interface="virtual", channel=channel)
        try:
            s = run(bus, cfg)
        finally:
            bus.shutdown()
        left, right = (m.odrive for m in axes.mocks)
        # Stopped: zero setpoints, then IDLE (the mock applies it after 0.5 s).
        end = time.monotonic() + 5
        while time.monotonic() < end and not all(a.axis_state == "IDLE" for a in (left, right)):
            time.sleep(0.05)
        assert left.axis_state == right.axis_state == "IDLE"
        assert left.model.setpoint == right.model.setpoint == 0.0
    assert s.ok, s.reason
    assert s.steps + s.timing.skipped == cfg.steps
    assert s.counters.malformed == 0
    # The wheels turned as commanded (the mock integrates its velocity).
    assert left._accum_pos != 0.0 and right._accum_pos != 0.0
    assert s.final_pose != cfg.start
