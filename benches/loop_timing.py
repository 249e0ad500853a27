"""Loop timing of the 100 Hz controller on this host, over python-can's virtual bus.

The emulator runs in the same process (a thread), as in ``ddmr run
--interface virtual --emulate``; the figures are the controller loop's own:
period jitter |actual period − 10 ms| (p50, p99, max), tick lateness, and
overruns. Not a test: timing depends on the machine and its load.

    python benches/loop_timing.py --duration 60
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys

import can

from ddmr import Gains
from ddmr.can.presets import preset
from ddmr.can.runner import RunConfig, run
from firmware_sim import Emulator, make_config


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--duration", type=float, default=60.0, help="s (60)")
    p.add_argument("--rate", type=float, default=100.0, help="Hz (100)")
    p.add_argument("--json", action="store_true", help="print the figures as JSON")
    args = p.parse_args()

    emu_bus = can.Bus(interface="virtual", channel="bench")
    emu = Emulator(emu_bus, make_config())
    th = emu.run_in_thread()
    bus = can.Bus(interface="virtual", channel="bench")
    # The figure-eight, repeated: its period is 60 s.
    cfg = RunConfig(
        trajectory=preset("figure-eight"),
        law=Gains.scheduled(0.9, 85.0),
        duration=args.duration,
        rate=args.rate,
    )
    try:
        s = run(bus, cfg)
    finally:
        emu.stop()
        th.join(5)
        bus.shutdown()
        emu_bus.shutdown()
    t = s.timing
    us = 1e6
    figures = {
        "duration_s": args.duration,
        "rate_hz": args.rate,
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
        "reason": s.reason,
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
    }
    if args.json:
        print(json.dumps(figures))
    else:
        print(s.describe())
        print(f"mean period {t.mean_period * 1e3:.4f} ms, last tick {t.drift * us:.0f} µs late")
    return 0 if s.ok else 1


if __name__ == "__main__":
    sys.exit(main())
