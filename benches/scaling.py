"""Time and peak memory as a run grows longer and a batch grows larger (10² to 10⁶).

- ``simulate``: one run of n steps (Klančar's figure-eight, scheduled gains).
  Its result holds 18 float64 values and one flag per sample (145 B), so
  memory should grow as 145·n bytes and time linearly in n.
- ``run_batch``: n scored runs of 100 steps each; per run it keeps 18 metrics
  (plus per-chunk buffers of the settling signal), so memory should grow by
  about 18·8 B per run and time linearly.

Each point runs in a fresh subprocess, so that its peak resident memory
(``ru_maxrss``) is its own; the baseline is the same subprocess doing
nothing but importing ddmr. The plot goes to ``docs/img/bench-scaling.png``.

    python benches/scaling.py [--max 1000000] [--plot docs/img/bench-scaling.png] [--json]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

CHILD = r"""
import json, resource, sys, time
import numpy as np
import ddmr
from ddmr import Gains, Robot, trajectories
from ddmr.experiments.batch import Run, run_batch
kind, n = sys.argv[1], int(sys.argv[2])
traj = trajectories.klancar_figure_eight()
law, robot = Gains.scheduled(0.9, 85.0), Robot(0.033, 0.08)
FIELDS = ("t", "q", "q_ref", "u_ref", "e", "u_cmd", "wheel", "u", "saturated")
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
t0 = time.perf_counter()
if kind == "simulate":
    res = ddmr.simulate(traj, law, robot=robot, q0=(1.1, 0.8, 0.0), duration=n * 0.01)
    size = sum(np.asarray(getattr(res, f)).nbytes for f in FIELDS)
elif kind == "batch":
    runs = [Run(traj, law, robot, (1.1, 0.8, 0.0))] * n
    out = run_batch(runs, duration=1.0, chunk=min(n, 10_000))
    size = sum(np.asarray(v).nbytes for v in out.values() if hasattr(v, "nbytes"))
elif kind != "none":
    raise SystemExit(f"unknown kind {kind}")
else:
    size = 0
elapsed = time.perf_counter() - t0
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
out = {"kind": kind, "n": n, "s": elapsed, "peak_kib": peak, "base_kib": base}
print(json.dumps({**out, "result_bytes": size}))
"""


def measure(kind: str, n: int) -> dict:
    out = subprocess.run(
        [sys.executable, "-c", CHILD, kind, str(n)], capture_output=True, text=True, check=True
    )
    return json.loads(out.stdout)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max", type=int, default=1_000_000, help="largest n (default 10^6)")
    ap.add_argument("--plot", type=Path, help="write the log-log plot here (PNG)")
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = ap.parse_args()

    sizes = [n for n in (10**2, 10**3, 10**4, 10**5, 10**6) if n <= args.max]
    rows = []
    idle = measure("none", 0)["peak_kib"]
    for kind in ("simulate", "batch"):
        for n in sizes:
            r = measure(kind, n)
            r["extra_mib"] = (r["peak_kib"] - idle) / 1024
            r["per_item_ns"] = r["s"] / n * 1e9
            rows.append(r)
    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        head = ("kind", "n", "time s", "ns/item", "peak-idle MiB", "result MiB")
        print("{:9} {:>8} {:>9} {:>9} {:>14} {:>11}".format(*head))
        for r in rows:
            print(
                f"{r['kind']:9} {r['n']:>8} {r['s']:9.3f} {r['per_item_ns']:9.0f} "
                f"{r['extra_mib']:14.1f} {r['result_bytes'] / 2**20:11.1f}"
            )
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, (ax_t, ax_m) = plt.subplots(1, 2, figsize=(10, 4))
        for kind, label in (
            ("simulate", "simulate: n steps"),
            ("batch", "run_batch: n runs × 100 steps"),
        ):
            pts = [r for r in rows if r["kind"] == kind]
            ns = [r["n"] for r in pts]
            ax_t.loglog(ns, [r["s"] for r in pts], "o-", label=label)
            ax_m.loglog(
                ns, [max(r["extra_mib"], 1e-2) for r in pts], "o-", label=f"{label}: peak − idle"
            )
            ax_m.loglog(
                ns,
                [max(r["result_bytes"] / 2**20, 1e-2) for r in pts],
                "--",
                label=f"{label}: result arrays",
            )
        ax_t.set_xlabel("n")
        ax_t.set_ylabel("time (s)")
        ax_t.set_title("time")
        ax_m.set_xlabel("n")
        ax_m.set_ylabel("MiB")
        ax_m.set_title("peak resident memory above an idle process")
        for ax in (ax_t, ax_m):
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=7)
        fig.tight_layout()
        args.plot.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(args.plot, dpi=110)
        print(f"wrote {args.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
