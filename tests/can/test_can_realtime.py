"""The loop's collector pause and the opt-in real-time priority.

Truths: the interpreter's own ``gc`` state before, during and after a run
(also one ended by a fault or an exception), and the kernel's answer to
``sched_setscheduler`` in a process that is refused the privilege.
"""

from __future__ import annotations

import ctypes
import gc
import itertools
import os
import re
import resource
import subprocess
import sys
import threading
from contextlib import contextmanager

import can
import pytest

from ddmr import Gains
from ddmr.can.presets import preset
from ddmr.can.realtime import GcPause, request_realtime
from ddmr.can.runner import RunConfig, RunError, run
from ddmr.can.supervision import Fault
from firmware_sim import Emulator, make_config

linux_only = pytest.mark.skipif(
    not hasattr(os, "sched_setscheduler"), reason="SCHED_FIFO is Linux's"
)


@contextmanager
def emulated(channel: str):
    emu_bus = can.Bus(interface="virtual", channel=channel)
    emu = Emulator(emu_bus, make_config())
    th = emu.run_in_thread()
    bus = can.Bus(interface="virtual", channel=channel)
    try:
        yield bus
    finally:
        emu.stop()
        th.join(5)
        bus.shutdown()
        emu_bus.shutdown()


def config(duration: float = 0.3, **kw) -> RunConfig:
    return RunConfig(
        trajectory=preset("figure-eight"), law=Gains.scheduled(0.9, 85.0), duration=duration, **kw
    )


def gc_state() -> tuple[bool, int, tuple[int, ...]]:
    return gc.isenabled(), gc.get_freeze_count(), gc.get_threshold()


def test_the_collector_is_paused_during_a_run_and_restored_after_it():
    before = gc_state()
    seen = []
    with emulated("realtime-gc-ok") as bus:
        s = run(bus, config(0.6), status=lambda _line: seen.append(gc_state()))
    assert s.ok, s.reason
    assert seen and all(not enabled and frozen > 0 for enabled, frozen, _ in seen)
    assert gc_state() == before


def test_the_collector_is_restored_after_a_fault_and_after_an_exception():
    before = gc_state()
    stop = threading.Event()
    with emulated("realtime-gc-fault") as bus:
        s = run(bus, config(5.0), status=lambda _line: stop.set(), stop=stop)
    assert s.fault == Fault.INTERRUPTED
    assert gc_state() == before

    def boom(_line: str) -> None:
        raise RuntimeError("status display failed")

    # A status line that fails is a side task: dropped, the run goes on.
    with emulated("realtime-gc-status") as bus:
        s = run(bus, config(1.0), status=boom)
    assert s.ok and s.notes == ("status line stopped: RuntimeError: status display failed",)
    assert gc_state() == before

    # An exception that is not a side task's (the bus's own) escapes, and
    # the collector is restored all the same.
    with emulated("realtime-gc-raise") as bus, pytest.raises(RuntimeError):
        calls = itertools.count()
        recv = bus.recv

        def failing_recv(timeout: float | None = None) -> can.Message | None:
            if next(calls) == 200:
                raise RuntimeError("the bus failed")
            return recv(timeout)

        bus.recv = failing_recv  # type: ignore[method-assign]
        run(bus, config(5.0))
    assert gc_state() == before

    # No drive answers: start-up fails before the pause began.
    bus = can.Bus(interface="virtual", channel="realtime-gc-nobody")
    try:
        with pytest.raises(RunError):
            run(bus, config(startup_timeout=0.2, startup_retries=1))
    finally:
        bus.shutdown()
    assert gc_state() == before


def test_a_collector_the_caller_disabled_and_froze_stays_so():
    gc.disable()
    gc.freeze()
    try:
        frozen = gc.get_freeze_count()
        with GcPause():
            assert not gc.isenabled()
        assert not gc.isenabled() and gc.get_freeze_count() >= frozen
    finally:
        gc.unfreeze()
        gc.enable()


def test_a_run_leaves_no_cycles_for_the_paused_collector():
    # With the collector off, reference counting alone must free what each
    # tick makes; the cycles a run leaves do not grow with its length.
    def cycles(duration: float, channel: str) -> int:
        gc.collect()
        with emulated(channel) as bus:
            s = run(bus, config(duration))
        assert s.ok, s.reason
        return gc.collect()

    short, long = cycles(0.5, "realtime-cycles-a"), cycles(2.0, "realtime-cycles-b")
    # 150 more ticks of the loop and 1500 of the emulator: no more cycles.
    assert long <= short + 50, (short, long)


def _refused() -> None:
    """In the child: no RLIMIT_RTPRIO allowance, and (as root) no CAP_SYS_NICE."""
    resource.setrlimit(resource.RLIMIT_RTPRIO, (0, 0))
    if os.geteuid() == 0:
        libc = ctypes.CDLL(None, use_errno=True)
        PR_CAPBSET_DROP, CAP_SYS_NICE = 24, 23
        if libc.prctl(PR_CAPBSET_DROP, CAP_SYS_NICE, 0, 0, 0) != 0:
            os._exit(97)


@linux_only
@pytest.mark.parametrize(
    "argv",
    [
        ["run", "--interface", "virtual", "--emulate", "--duration", "0.5", "--quiet"],
        ["emulate", "--interface", "virtual", "--channel", "rt-alone", "--duration", "0.3"],
    ],
    ids=["run", "emulate"],
)
def test_realtime_without_permission_is_one_line_and_the_run_goes_on(argv):
    r = subprocess.run(
        [sys.executable, "-m", "ddmr", *argv, "--realtime"],
        preexec_fn=_refused,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 0, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if "--realtime" in ln]
    assert lines == [
        f"ddmr {argv[0]}: --realtime: SCHED_FIFO not permitted (needs root, "
        "CAP_SYS_NICE or an RLIMIT_RTPRIO allowance); running at normal priority"
    ]
    assert "Traceback" not in r.stderr
    if argv[0] == "run":
        # Every one of the 0.5 s run's 50 deadlines is stepped, or (on a
        # loaded machine, a whole period late) skipped and counted.
        steps = int(re.search(r"run finished after (\d+) steps", r.stdout)[1])
        skipped = int(re.search(r"skipped (\d+);", r.stdout)[1])
        assert steps + skipped == 50, r.stdout


@linux_only
def test_realtime_where_permitted_is_sched_fifo_for_the_thread():
    code = (
        "import os; from ddmr.can.realtime import request_realtime, PRIORITY; "
        "why = request_realtime(); "
        "print(why if why else (os.sched_getscheduler(0) == os.SCHED_FIFO, "
        "os.sched_getparam(0).sched_priority == PRIORITY))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).stdout
    if out.startswith("not permitted"):
        pytest.skip("this process may not use SCHED_FIFO")
    assert out.strip() == "(True, True)"


def test_a_bad_priority_is_refused_by_name():
    with pytest.raises(ValueError, match=r"^priority must be an integer in 1..=99, got 0"):
        request_realtime(0)
