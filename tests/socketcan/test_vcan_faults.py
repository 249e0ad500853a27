"""The key rows of the fault matrix (docs/fault-matrix.md) on a real
SocketCAN bus: ``ddmr run`` as its own process, the drives either as
``ddmr emulate`` (another process) or, where the fault must be injected into
their encoder stream, as the emulator in this process behind a filter.

Detection times (injection to both axes IDLE, the emulator's clock) are
reported, not asserted: UML's clock is the host's, shared with other work.
"""

from __future__ import annotations

import signal
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import can
import numpy as np
import pytest

from ddmr import outputs
from ddmr.can.drivers.odrive.protocol import AxisError, AxisState, decode
from ddmr.can.supervision import Fault
from firmware_sim import Emulator, make_config

from .helpers import columns, ddmr, stop, wait_for_heartbeats

pytestmark = pytest.mark.vcan


class FrozenEncoders:
    """The emulator's bus with its Get_Encoder_Estimates for ``nodes`` lost
    once :attr:`frozen` is set; heartbeats and replies still go out."""

    def __init__(self, bus: can.BusABC, nodes: tuple[int, ...]):
        self.bus = bus
        self.nodes = nodes
        self.frozen = threading.Event()
        self.t_frozen = float("nan")

    def freeze(self) -> None:
        self.t_frozen = time.monotonic()
        self.frozen.set()

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        if self.frozen.is_set():
            d = decode(msg)
            if d.name == "Get_Encoder_Estimates" and d.node in self.nodes:
                return
        self.bus.send(msg, timeout)

    def recv(self, timeout: float | None = None) -> can.Message | None:
        return self.bus.recv(timeout)


@contextmanager
def emulator_here(
    channel: str, nodes: tuple[int, ...]
) -> Iterator[tuple[Emulator, FrozenEncoders]]:
    bus = can.Bus(interface="socketcan", channel=channel)
    filt = FrozenEncoders(bus, nodes)
    # The drives' watchdog is not what these tests are about; at its 0.2 s
    # default one stall of the guest's slow syscalls ends a run before the
    # fault under test is injected.
    emu = Emulator(filt, make_config(watchdog_timeout=1.0))  # type: ignore[arg-type]
    idle: dict[int, float] = {}
    for node, ax in emu.axes.items():
        inner = ax._request_state

        def wrapped(state: int, t: float, node: int = node, inner=inner) -> None:
            inner(state, t)
            if state == AxisState.IDLE:
                idle.setdefault(node, t)

        ax._request_state = wrapped  # type: ignore[method-assign]
    emu.idle_at = idle  # type: ignore[attr-defined]
    th = emu.run_in_thread()
    try:
        yield emu, filt
    finally:
        emu.stop()
        th.join(5)
        bus.shutdown()


def wait_rows(path: Path, n: int, proc, out: Path, timeout: float = 60.0) -> None:
    """Until the run's log has ``n`` rows: while the run goes on, it grows as
    ``path.part`` (ddmr.outputs), and takes the name ``path`` at the end."""
    end = time.monotonic() + timeout
    live = (outputs.partial_path(path), path)
    while time.monotonic() < end and proc.poll() is None:
        if any(p.exists() and p.read_text().count("\n") > n for p in live):
            return
        time.sleep(0.05)
    raise AssertionError(f"{path} never reached {n} rows: {out.read_text()}")


def test_frozen_encoder_stream_stops_the_controller_over_vcan(
    tmp_path: Path, channel: str, report
) -> None:
    run_log, out = tmp_path / "run.csv", tmp_path / "run.out"
    stale = 20  # the default
    with emulator_here(channel, nodes=(1,)) as (emu, filt):
        wait_for_heartbeats(channel, (0, 1))
        ctl = ddmr(
            "run", "--interface", "socketcan", "--channel", channel, "--trajectory", "line",
            "--duration", "30", "--quiet", "--log", str(run_log),
            log=out,
        )  # fmt: skip
        try:
            wait_rows(run_log, 100, ctl, out)
            filt.freeze()
            rc = ctl.wait(60)
        finally:
            stop(ctl)
        time.sleep(0.1)
        states = (emu.left.axis_state, emu.right.axis_state)
        speeds = (emu.left.vel, emu.right.vel)
        idle_at = dict(emu.idle_at)  # type: ignore[attr-defined]
    text = out.read_text()
    assert rc == Fault.STALE_FEEDBACK, text
    assert "Traceback" not in text
    assert "ddmr run: stopped: no encoder estimate from right (node 1)" in text
    assert "both axes zeroed and IDLE (confirmed by their heartbeats)" in text
    assert states == (AxisState.IDLE, AxisState.IDLE) and speeds == (0.0, 0.0)
    rows = columns(run_log)
    assert rows["status"][-1] == Fault.STALE_FEEDBACK
    # In ticks, not time (a loaded controller may still be reading frames
    # sent before the freeze): the row that took the last estimate, then
    # stale − 1 steps on the same position; the stale-th empty tick stops.
    pos = rows["pos_right"][:-1]
    held = int(np.argmax(pos[::-1] != pos[-1]))
    assert held == stale, (held, pos[-30:])
    report(
        "stale_feedback_vcan",
        injection_to_idle_s=max(idle_at.values()) - filt.t_frozen,
        steps_on_the_last_estimate=held,
        stale_ticks=stale,
    )


@pytest.mark.parametrize(
    "sigs", [(signal.SIGHUP,), (signal.SIGTERM, signal.SIGINT)], ids=["hup", "term-then-int"]
)
def test_signals_stop_both_drives_over_vcan(tmp_path: Path, channel: str, sigs, report) -> None:
    """``ddmr emulate`` and ``ddmr run`` as two processes; the signal(s) go to
    the controller; the emulator's ground-truth log shows both axes IDLE and
    still, with no watchdog involved (it is off)."""
    gt_log, run_log = tmp_path / "truth.csv", tmp_path / "run.csv"
    emu = ddmr(
        "emulate", "--interface", "socketcan", "--channel", channel, "--watchdog-timeout", "0",
        "--log", str(gt_log), log=tmp_path / "emulate.out",
    )  # fmt: skip
    try:
        wait_for_heartbeats(channel, (0, 1))
        ctl = ddmr(
            "run", "--interface", "socketcan", "--channel", channel, "--trajectory", "circle",
            "--duration", "60", "--quiet", "--log", str(run_log), log=tmp_path / "run.out",
        )  # fmt: skip
        try:
            wait_rows(run_log, 100, ctl, tmp_path / "run.out")
            t_sig = time.monotonic()
            for k, sig in enumerate(sigs):
                if k:
                    time.sleep(0.002)
                ctl.send_signal(sig)
            rc = ctl.wait(60)
        finally:
            stop(ctl)
        time.sleep(0.3)
    finally:
        stop(emu)
    text = (tmp_path / "run.out").read_text()
    assert rc == 130, text
    assert "Traceback" not in text
    assert "fault: INTERRUPTED (exit status 130)" in text
    assert "both axes zeroed and IDLE (confirmed by their heartbeats)" in text
    g = columns(gt_log)
    idle = (g["state_left"] == AxisState.IDLE) & (g["state_right"] == AxisState.IDLE)
    after = g["t"] > t_sig
    assert idle[-1] and g["w_left"][-1] == 0 and g["w_right"][-1] == 0
    assert not (int(g["error_left"][-1]) & AxisError.WATCHDOG_TIMER_EXPIRED)
    t_idle = g["t"][np.argmax(idle & after)]
    report(
        f"signal_{'_'.join(signal.Signals(s).name for s in sigs)}_vcan",
        signal_to_idle_s=float(t_idle - t_sig),
    )


def test_a_killed_controller_is_stopped_by_the_drive_watchdog_over_vcan(
    tmp_path: Path, channel: str, report
) -> None:
    """SIGKILL leaves no shutdown to run: the drives' own watchdog is the
    safeguard (the run's velocity commands are what feed it)."""
    timeout = 0.2
    gt_log, run_log = tmp_path / "truth.csv", tmp_path / "run.csv"
    emu = ddmr(
        "emulate", "--interface", "socketcan", "--channel", channel,
        "--watchdog-timeout", str(timeout), "--log", str(gt_log), log=tmp_path / "emulate.out",
    )  # fmt: skip
    try:
        wait_for_heartbeats(channel, (0, 1))
        ctl = ddmr(
            "run", "--interface", "socketcan", "--channel", channel, "--trajectory", "line",
            "--duration", "60", "--quiet", "--log", str(run_log), log=tmp_path / "run.out",
        )  # fmt: skip
        try:
            wait_rows(run_log, 100, ctl, tmp_path / "run.out")
            t_kill = time.monotonic()
            ctl.send_signal(signal.SIGKILL)
            ctl.wait(10)
        finally:
            stop(ctl)
        time.sleep(timeout + 0.5)
    finally:
        stop(emu)
    g = columns(gt_log)
    before = g["t"] < t_kill
    # The premise: both wheels were turning when the controller died.
    assert np.all(g["w_left"][before][-10:] != 0) and np.all(g["w_right"][before][-10:] != 0)
    stopped = (g["w_left"] == 0) & (g["w_right"] == 0) & ~before
    assert stopped.any(), "the wheels never stopped"
    for side in ("left", "right"):
        assert g[f"state_{side}"][-1] == AxisState.IDLE
        assert int(g[f"error_{side}"][-1]) & AxisError.WATCHDOG_TIMER_EXPIRED
    t_stop = float(g["t"][np.argmax(stopped)])
    report("kill_vcan", kill_to_stop_s=t_stop - t_kill, timeout_s=timeout)
    # The last frame was sent before the kill, so the axes disarm `timeout`
    # after the emulator read it, plus one 10 ms log sample. When it read it
    # is up to the host's scheduler (UML stalls processes under load), so the
    # bound here is loose; the firing time to the tick, in the emulator's own
    # time, is asserted on the virtual bus (test_can_virtual.py).
    assert t_stop - t_kill <= timeout + 1.0
