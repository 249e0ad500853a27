"""A Monte-Carlo sweep through Dask against the same sweep in one process.

The sweep (what ``ddmr sweep --monte-carlo`` runs): the circle reference
(r = 1 m, 0.2 m/s) from the grid sweep's start pose, eq. (17) gains
(ζ = 0.7, ω_n = 2), 5 s at 100 Hz (501 samples a run), every uncertainty
the batch scorer supports drawn per run (wheel radius and separation σ =
2 % log-normal, start offsets σ = 5 cm and 0.1 rad, 8192-count encoders
with 1 count of noise), seed 2026, batches of 10⁴ runs.

1. The whole sweep on a ``LocalCluster`` of ``--workers`` processes (one
   thread each; each batch still uses every core the process may), timed
   from the first task submitted to the last row gathered; the cluster's
   start is timed apart.
2. The same sweep in this process: each batch by ``run_batch`` on every
   core (the local threaded batch), one after another.
3. The first 10⁴ runs of (1) against a separate local sweep of 10⁴ runs,
   and all of (1) against (2), column by column, bit for bit.

It also splits a local batch's time between drawing the runs (Python:
one ``SeedSequence`` stream a run) and scoring them (Rust), and prints the
load average before and after (the figures depend on what else runs).

    python benches/montecarlo_dask.py [--runs 1000000] [--workers 2] [--chunk 10000]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from ddmr import Gains, Robot, trajectories
from ddmr.experiments import cluster
from ddmr.experiments import montecarlo as mc
from ddmr.experiments.batch import run_batch

SPREADS = mc.Spreads(
    radius_error=0.02,
    separation_error=0.02,
    offset_position=0.05,
    offset_heading=0.1,
    encoder_cpr=8192,
    encoder_noise=1.0,
)


def make(draws: int) -> mc.Sweep:
    return mc.Sweep(
        trajectory=trajectories.circle(1.0, 0.2),
        gains=(Gains.pole_placement(0.7, 2.0),),
        robot=Robot(0.033, 0.080),
        q0=(1.1, -0.1, 1.7),
        spreads=SPREADS,
        seed=2026,
        draws=draws,
        duration=5.0,
        dt=0.01,
    )


def same(a: dict, b: dict, n: int) -> tuple[int, int]:
    """(columns bit-identical over the first n rows, columns compared)."""
    ok = 0
    for k in b:
        if k == "error":
            ok += a[k][:n] == b[k][:n]
        else:
            ok += bool(np.array_equal(a[k][:n], b[k][:n], equal_nan=True))
    return ok, len(b)


def load() -> str:
    return "load average " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1_000_000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--chunk", type=int, default=10_000)
    ap.add_argument("--prefix", type=int, default=10_000)
    a = ap.parse_args()
    sw = make(a.runs)
    print(f"{a.runs} runs × 501 samples, batches of {a.chunk}; {os.cpu_count()} cores; {load()}")

    part = mc.score(sw, 0, a.chunk)  # warm-up, and the split of one batch's time
    t0 = time.perf_counter()
    d = mc.draw(sw.seed, 0, a.chunk, sw.spreads)
    runs = mc.build_runs(sw, d, 0, 0, a.chunk)
    t1 = time.perf_counter()
    run_batch(runs, sw.duration, sw.dt, chunk=len(runs))
    t2 = time.perf_counter()
    print(
        f"one batch of {a.chunk}: drawing and building the runs {(t1 - t0) / a.chunk * 1e6:.1f} "
        f"µs/run, scoring {(t2 - t1) / a.chunk * 1e6:.1f} µs/run "
        f"({(t2 - t1) / a.chunk / 500 * 1e9:.0f} ns per run-step)"
    )
    del part, runs

    t0 = time.perf_counter()
    with cluster.client(workers=a.workers) as c:
        up = time.perf_counter() - t0
        t0 = time.perf_counter()
        dask = mc.sweep(sw, a.chunk, cluster.dask_mapper(c, progress=True))
        t_dask = time.perf_counter() - t0
    print(
        f"Dask LocalCluster, {a.workers} workers: {t_dask:.1f} s, {a.runs / t_dask:.0f} runs/s "
        f"(cluster start {up:.1f} s, not counted); {load()}"
    )

    t0 = time.perf_counter()
    here = mc.sweep(sw, a.chunk, mc.local(progress=True))
    t_here = time.perf_counter() - t0
    rate = a.runs / t_here
    print(f"this process, run_batch per batch: {t_here:.1f} s, {rate:.0f} runs/s; {load()}")
    print(f"Dask / local throughput: {t_here / t_dask:.2f}")

    k = min(a.prefix, a.runs)
    first = mc.sweep(make(k), a.chunk)
    ok, cols = same(dask, first, k)
    print(f"first {k} runs of the Dask sweep vs a local sweep of {k}: {ok}/{cols} columns equal")
    ok_all, _ = same(dask, here, a.runs)
    print(f"all {a.runs} runs, Dask vs this process: {ok_all}/{cols} columns equal")
    s = mc.summary(dask, 1, 0.01)[0]
    f = s["final_position"]
    print(
        f"final position error: mean {f['mean']:.4g} m, p50 {f['p50']:.4g}, p95 {f['p95']:.4g}, "
        f"p99 {f['p99']:.4g}, max {f['max']:.4g}; failed (> 1 cm) {s['failure_rate']:.4f}"
    )
    if ok != cols or ok_all != cols:
        raise SystemExit("the Dask sweep differs from the local one")


if __name__ == "__main__":
    main()
