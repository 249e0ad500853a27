"""A Monte-Carlo sweep through Dask against the same sweep in one process.

The sweep (what ``ddmr sweep --monte-carlo`` runs): the circle reference
(r = 1 m, 0.2 m/s) from the grid sweep's start pose, eq. (17) gains
(ζ = 0.7, ω_n = 2), 5 s at 100 Hz (501 samples a run), every uncertainty
the batch scorer supports drawn per run (wheel radius and separation σ =
2 % log-normal, start offsets σ = 5 cm and 0.1 rad, 8192-count encoders
with 1 count of noise), seed 2026, batches of 10⁴ runs.

1. ``--rounds`` rounds of ``--round-runs`` runs, each first on a
   ``LocalCluster`` of ``--workers`` processes (one thread each; each batch
   still uses every core the process may), then in this process (each batch
   by ``run_batch`` on every core: the local threaded batch). Interleaved,
   so that the load of other users weighs on both alike; the ratio is the
   median over rounds.
2. The whole sweep on the cluster, timed from the first task submitted to
   the last row gathered (the cluster's start is timed apart), and then in
   this process.
3. The first 10⁴ runs of the cluster's sweep against a separate local sweep
   of 10⁴ runs, and all of it against (2), column by column, bit for bit.

It also splits a local batch's time between drawing the runs (Python:
one ``SeedSequence`` stream a run) and scoring them (Rust), and prints the
load average before and after (the figures depend on what else runs).

    python benches/montecarlo_dask.py [--runs 1000000] [--workers 2] [--chunk 10000]
        [--rounds 3] [--round-runs 100000] [--no-local]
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


def timed(f):
    t0 = time.perf_counter()
    out = f()
    return out, time.perf_counter() - t0


def load() -> str:
    return "load average " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1_000_000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--chunk", type=int, default=10_000)
    ap.add_argument("--prefix", type=int, default=10_000)
    ap.add_argument("--rounds", type=int, default=3, help="interleaved Dask/local rounds")
    ap.add_argument("--round-runs", type=int, default=100_000)
    ap.add_argument("--no-local", action="store_true", help="skip the local run of all --runs")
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

    rounds = []
    t0 = time.perf_counter()
    with cluster.client(workers=a.workers) as c:
        up = time.perf_counter() - t0
        dask_map = cluster.dask_mapper(c, progress=True)
        # Interleaved, so that the other users' load swings hit both alike.
        small = make(a.round_runs)
        for _ in range(a.rounds):
            t_d = timed(lambda: mc.sweep(small, a.chunk, dask_map))[1]
            t_l = timed(lambda: mc.sweep(small, a.chunk, mc.local(progress=True)))[1]
            rounds.append((t_d, t_l))
            print(
                f"round of {a.round_runs}: Dask {a.round_runs / t_d:.0f} runs/s, "
                f"this process {a.round_runs / t_l:.0f} runs/s; {load()}"
            )
        dask, t_dask = timed(lambda: mc.sweep(sw, a.chunk, dask_map))
    ratios = sorted(t_l / t_d for t_d, t_l in rounds)
    print(f"Dask / local throughput, median of {a.rounds} rounds: {ratios[len(ratios) // 2]:.2f}")
    print(
        f"Dask LocalCluster, {a.workers} workers, {a.runs} runs: {t_dask:.1f} s, "
        f"{a.runs / t_dask:.0f} runs/s (cluster start {up:.1f} s, not counted); {load()}"
    )
    here = None
    if not a.no_local:
        here, t_here = timed(lambda: mc.sweep(sw, a.chunk, mc.local(progress=True)))
        rate = a.runs / t_here
        print(f"this process, {a.runs} runs: {t_here:.1f} s, {rate:.0f} runs/s; {load()}")

    k = min(a.prefix, a.runs)
    first = mc.sweep(make(k), a.chunk)
    ok, cols = same(dask, first, k)
    print(f"first {k} runs of the Dask sweep vs a local sweep of {k}: {ok}/{cols} columns equal")
    ok_all = cols
    if here is not None:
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
