"""The batched scorer against the NumPy reference vectorised over the same batch.

``ddmr.experiments.batch.run_batch`` simulates and scores each run in Rust;
``ddmr.reference.simulate_many`` steps all runs of the batch as one set of
``(B,)`` NumPy arrays, which amortises NumPy's per-call overhead across the
batch (its best case). Both get the same runs: a gain grid (ζ × g of the
scheduled law) on Klančar's figure-eight, TurtleBot3 Burger, 100 Hz.
The two are timed round by round, interleaved, in one process; the table
gives medians. Before timing, the batch's metrics are checked equal, bit for
bit, to ``ddmr.metrics`` of ``ddmr.simulate`` for a few runs of the grid.

    python benches/batch_throughput.py [--runs 2000] [--steps 500] [--repeat 3] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time

import numpy as np

import ddmr
from ddmr import Gains, Robot, reference, trajectories
from ddmr.experiments.batch import Run, run_batch
from ddmr.metrics import metrics

Q0 = (1.1, 0.8, 0.0)
DT = 0.01


def grid(n: int) -> list[tuple[float, float]]:
    side = int(np.ceil(np.sqrt(n)))
    pts = [(z, g) for z in np.linspace(0.3, 1.0, side) for g in np.linspace(10.0, 100.0, side)]
    return [(float(z), float(g)) for z, g in pts[:n]]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=2000)
    ap.add_argument("--steps", type=int, default=500)
    ap.add_argument("--repeat", type=int, default=3, help="rounds (default 3); medians")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    traj = trajectories.klancar_figure_eight()
    burger = Robot.turtlebot3_burger()
    pts = grid(args.runs)
    duration = args.steps * DT
    runs = [Run(traj, Gains.scheduled(z, g), burger, Q0) for z, g in pts]
    ref_runs = [
        reference.Run(traj, Gains.scheduled(z, g), burger, Q0, duration, DT) for z, g in pts
    ]

    table = run_batch(runs, duration, dt=DT)
    for i in (0, len(runs) // 2, len(runs) - 1):
        one = ddmr.simulate(traj, runs[i].law, robot=burger, q0=Q0, duration=duration, dt=DT)
        m = metrics(one)
        if m.iae_position != table["iae_position"][i] or m.max_heading != table["max_heading"][i]:
            print(f"run {i}: batch metrics differ from ddmr.simulate's", file=sys.stderr)
            return 1

    times: dict[str, list[float]] = {"run_batch": [], "reference.simulate_many": []}
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        run_batch(runs, duration, dt=DT)
        times["run_batch"].append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        reference.simulate_many(ref_runs)
        times["reference.simulate_many"].append(time.perf_counter() - t0)
    run_steps = len(runs) * (args.steps + 1)
    rows = {k: statistics.median(v) / run_steps * 1e9 for k, v in times.items()}
    ratio = rows["reference.simulate_many"] / rows["run_batch"]
    if args.json:
        meta = {
            "python": platform.python_version(),
            "cpus": os.cpu_count(),
            "runs": len(runs),
            "steps": args.steps,
        }
        print(json.dumps({"meta": meta, "ns_per_run_step": rows, "ratio": ratio}, indent=2))
        return 0
    print(f"{len(runs)} runs x {args.steps + 1} samples, medians of {args.repeat}")
    for k, v in rows.items():
        print(f"{k:26} {v:9.1f} ns per run-step")
    print(f"run_batch is {ratio:.1f}x the reference")
    return 0


if __name__ == "__main__":
    sys.exit(main())
