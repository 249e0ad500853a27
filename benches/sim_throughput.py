"""Closed-loop simulation speed: the Rust core against the NumPy reference.

Both compute the same bits (see docs/parity.md); this measures what each
costs, side by side in one process, so that the ratio means something on a
noisy machine. Figures go to BENCHMARKS.md.

    python benches/sim_throughput.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

import ddmr
from ddmr import Gains, Robot, reference, trajectories
from ddmr.experiments.batch import Run, run_batch


def best_of(repeat: int, fn) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="best of this many (default 5)")
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = ap.parse_args()

    traj = trajectories.figure_eight(period=60.0)
    gains = Gains.scheduled(0.9, 85.0)
    burger = Robot.turtlebot3_burger()
    q0 = (1.1, 0.8, 0.0)
    duration = 60.0
    steps = round(duration / 0.01) + 1
    rows = []
    for dtype in (np.float64, np.float32):
        core = best_of(
            args.repeat,
            lambda d=dtype: ddmr.simulate(
                traj, gains, robot=burger, q0=q0, duration=duration, dtype=d
            ),
        )
        ref = best_of(
            max(1, args.repeat // 2),
            lambda d=dtype: reference.simulate(
                traj, gains, robot=burger, q0=q0, duration=duration, dtype=d
            ),
        )
        rows.append(
            {
                "what": f"one 60 s run, {np.dtype(dtype).name}",
                "core_ns_per_step": core / steps * 1e9,
                "reference_ns_per_step": ref / steps * 1e9,
                "ratio": ref / core,
            }
        )
    grid = [
        Run(traj, Gains.scheduled(z, g), burger, q0)
        for z in np.linspace(0.3, 1, 50)
        for g in np.linspace(10, 100, 20)
    ]
    batch = best_of(max(1, args.repeat // 2), lambda: run_batch(grid, duration))
    rows.append(
        {
            "what": f"batch of {len(grid)} scored 60 s runs, float64, all cores",
            "core_ns_per_step": batch / (len(grid) * steps) * 1e9,
            "reference_ns_per_step": None,
            "ratio": None,
        }
    )
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    print(f"{'what':<52} {'core ns/step':>13} {'NumPy ref ns/step':>18} {'ratio':>7}")
    for r in rows:
        ref = "-" if r["reference_ns_per_step"] is None else f"{r['reference_ns_per_step']:.0f}"
        ratio = "-" if r["ratio"] is None else f"{r['ratio']:.0f}x"
        print(f"{r['what']:<52} {r['core_ns_per_step']:>13.0f} {ref:>18} {ratio:>7}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
