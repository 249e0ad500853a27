"""Loop timing of the 100 Hz controller on this host, over python-can's virtual bus.

By default the emulator runs in the same process (a thread), as in ``ddmr
run --interface virtual --emulate``; the figures are the controller loop's
own: period jitter |actual period − 10 ms| (p50, p99, max), tick lateness,
and overruns. Not a test: timing depends on the machine and its load, so the
figures carry the load average seen during the run.

    python benches/loop_timing.py --duration 60                  # idle host
    python benches/loop_timing.py --duration 60 --realtime       # SCHED_FIFO
    python benches/loop_timing.py --duration 60 --load           # one core kept busy
    python benches/loop_timing.py --duration 60 --separate       # emulator in its own process
    python benches/loop_timing.py --duration 60 --drive-dynamics # ODrive's velocity loop emulated

``--separate`` runs ``ddmr emulate`` in a child process on python-can's
``udp_multicast`` bus (the host's loopback), the only bus two processes
share without SocketCAN; it needs ``msgpack``.

``--emulator-cost`` measures instead what the emulator's catch-up of one
encoder period (ten 1 ms ticks of both axes and the plant) costs the thread
that runs it, with and without drive dynamics: the time it keeps the GIL
from the controller, apart from the core's stretches where it releases it.

    python benches/loop_timing.py --emulator-cost
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time

import can

from ddmr import Gains
from ddmr.can.presets import preset
from ddmr.can.realtime import PRIORITY, request_realtime
from ddmr.can.runner import RunConfig, run
from firmware_sim import Emulator, make_config
from firmware_sim.drive import DriveConfig

#: python-can's default multicast group (IPv6 link-local) and port.
MULTICAST = "ff15:7079:7468:6f6e:6d61:6e64:6d61:6e64"


def busy_core() -> subprocess.Popen:
    """A process spinning on CPU 0 until killed: one core kept busy."""
    child = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(child.pid, {0})
    return child


def separate_emulator(duration: float, realtime: bool) -> subprocess.Popen:
    """``ddmr emulate`` in its own process on the multicast bus."""
    code = (
        "import sys; from ddmr.cli import main; "
        "import ddmr.can.bus as b; b.INTERFACES = (*b.INTERFACES, 'udp_multicast'); "
        "sys.exit(main(sys.argv[1:]))"
    )
    argv = [sys.executable, "-c", code, "emulate", "--interface", "udp_multicast"]
    argv += ["--channel", MULTICAST, "--duration", str(duration + 15)]
    return subprocess.Popen(argv + (["--realtime"] if realtime else []))


def emulator_cost(periods: int = 3000) -> dict[str, float]:
    """Median µs of wall time per ``Emulator.advance`` over 10 ms, both axes
    armed in PASSTHROUGH, the command changing every 20 ms."""
    import statistics

    from ddmr.can.drivers.odrive.protocol import AxisState, ControlMode, InputMode

    out = {}
    for name, kw in (("ideal shafts", {}), ("drive dynamics", {"drive": DriveConfig()})):
        bus = can.Bus(interface="virtual", channel="bench-cost")
        try:
            emu = Emulator(bus, make_config(watchdog_timeout=0.0, vel_limit=5.0, **kw))
        finally:
            bus.shutdown()
        for ax, v in ((emu.right, 1.0), (emu.left, 0.8)):
            ax.axis_state = AxisState.CLOSED_LOOP_CONTROL
            ax.control_mode = ControlMode.VELOCITY_CONTROL
            ax.input_mode = InputMode.PASSTHROUGH
            ax.input_vel = v
        emu.start_clock(0.0)
        times = []
        for k in range(1, periods + 1):
            if k % 2 == 0:
                emu.right.input_vel = 1.0 + 0.01 * (k % 7)
            t = time.perf_counter()
            emu.advance(k * 0.01)
            times.append(time.perf_counter() - t)
        out[f"{name}: µs per 10 ms (median)"] = statistics.median(times) * 1e6
    return out


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--duration", type=float, default=60.0, help="s (60)")
    p.add_argument("--rate", type=float, default=100.0, help="Hz (100)")
    p.add_argument("--realtime", action="store_true", help=f"SCHED_FIFO {PRIORITY}")
    p.add_argument("--load", action="store_true", help="keep one core busy meanwhile")
    p.add_argument("--separate", action="store_true", help="the emulator in its own process")
    p.add_argument(
        "--drive-dynamics",
        action="store_true",
        help="the emulated axes run ODrive's velocity loop (same process only)",
    )
    p.add_argument("--json", action="store_true", help="print the figures as JSON")
    p.add_argument(
        "--emulator-cost", action="store_true", help="the emulator's cost per 10 ms, then exit"
    )
    args = p.parse_args()
    if args.emulator_cost:
        print(json.dumps(emulator_cost()))
        return 0

    realtime = None
    if args.realtime:
        why = request_realtime()
        realtime = why is None
        if why:
            print(f"loop_timing: --realtime: SCHED_FIFO {why}", file=sys.stderr)
    busy = busy_core() if args.load else None
    children = [busy] if busy else []
    try:
        if args.separate:
            children.append(separate_emulator(args.duration, args.realtime))
            bus = can.Bus(interface="udp_multicast", channel=MULTICAST)
            emu = th = emu_bus = None
        else:
            emu_bus = can.Bus(interface="virtual", channel="bench")
            drive = {"drive": DriveConfig()} if args.drive_dynamics else {}
            emu = Emulator(emu_bus, make_config(**drive))
            th = emu.run_in_thread()
            bus = can.Bus(interface="virtual", channel="bench")
        # The figure-eight, repeated: its period is 60 s.
        cfg = RunConfig(
            trajectory=preset("figure-eight"),
            law=Gains.scheduled(0.9, 85.0),
            duration=args.duration,
            rate=args.rate,
            startup_timeout=15.0,
        )
        load_before = os.getloadavg()
        try:
            s = run(bus, cfg)
        finally:
            load_after = os.getloadavg()
            if emu is not None:
                emu.stop()
                th.join(5)
                emu_bus.shutdown()
            bus.shutdown()
    finally:
        for c in children:
            c.terminate()
            c.wait(10)
    t = s.timing
    us = 1e6
    figures = {
        "duration_s": args.duration,
        "rate_hz": args.rate,
        "emulator": "separate process" if args.separate else "same process",
        "realtime": realtime,
        "busy_core": args.load,
        "drive_dynamics": args.drive_dynamics,
        "ticks": t.ticks,
        "overruns": t.overruns,
        "skipped": t.skipped,
        "jitter_p50_us": t.jitter_p50 * us,
        "jitter_p99_us": t.jitter_p99 * us,
        "jitter_max_us": t.jitter_max * us,
        "lateness_p50_us": t.lateness_p50 * us,
        "lateness_p99_us": t.lateness_p99 * us,
        "lateness_max_us": t.lateness_max * us,
        "mean_period_ms": t.mean_period * 1e3,
        "final_drift_us": t.drift * us,
        "loadavg_1min_before_after": (load_before[0], load_after[0]),
        "reason": s.reason,
        "date_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime()),
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
    }
    if args.json:
        print(json.dumps(figures))
    else:
        print(s.describe())
        print(f"mean period {t.mean_period * 1e3:.4f} ms, last tick {t.drift * us:.0f} µs late")
        print(f"load average (1 min) {load_before[0]:.2f} before, {load_after[0]:.2f} after")
    return 0 if s.ok else 1


if __name__ == "__main__":
    sys.exit(main())
