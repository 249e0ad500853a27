"""Cost of one call of each array primitive, for a single row and for a batch.

A single call is what a user's own loop pays (one pose, one step); the
batch shows the per-row cost once the per-call overhead is spread. Each
figure is the best of ``--repeat`` timeit runs of ``--number`` calls.

``--against PYTHON`` also runs this script under another interpreter (a
virtualenv with another build of ddmr, e.g. the commit before a change) and
prints both side by side, alternating the two so that the machine's load
falls on both alike:

    python benches/primitives.py --against /tmp/venv-before/bin/python
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import timeit
from collections.abc import Callable

import numpy as np

import ddmr


def cases() -> dict[str, Callable[[], object]]:
    robot = ddmr.Robot.turtlebot3_burger()
    q, q_ref, u, w = (0.1, 0.2, 0.3), (0.5, 0.4, 0.2), (0.1, 0.5), (3.0, 2.5)
    n = 1000
    rng = np.random.default_rng(1)
    qs, q_refs = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    us, ws = rng.normal(size=(n, 2)), rng.normal(size=(n, 2))
    vs = rng.normal(size=n)
    return {
        "unicycle_rk4 (one row)": lambda: ddmr.unicycle_rk4(q, 0.1, 0.2, 0.01),
        "unicycle_rk4 (one row, float32)": lambda: ddmr.unicycle_rk4(
            q, 0.1, 0.2, 0.01, dtype=np.float32
        ),
        "tracking_error (one row)": lambda: ddmr.tracking_error(q_ref, q),
        "body_to_wheels (one row)": lambda: ddmr.body_to_wheels(robot, u),
        "wheels_to_body (one row)": lambda: ddmr.wheels_to_body(robot, w),
        "unicycle_rk4 (1000 rows)": lambda: ddmr.unicycle_rk4(qs, vs, vs, 0.01),
        "tracking_error (1000 rows)": lambda: ddmr.tracking_error(q_refs, qs),
        "wheels_to_body (1000 rows)": lambda: ddmr.wheels_to_body(robot, ws),
        "body_to_wheels (1000 rows)": lambda: ddmr.body_to_wheels(robot, us),
    }


def measure(number: int, repeat: int) -> dict[str, float]:
    """Best time per call, in µs."""
    return {
        name: min(timeit.repeat(fn, number=number, repeat=repeat)) / number * 1e6
        for name, fn in cases().items()
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--number", type=int, default=2000, help="calls per timing (default 2000)")
    ap.add_argument("--repeat", type=int, default=5, help="best of this many (default 5)")
    ap.add_argument("--rounds", type=int, default=3, help="alternations with --against")
    ap.add_argument("--against", help="another Python whose ddmr to time side by side")
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = ap.parse_args()

    if not args.against:
        out = measure(args.number, args.repeat)
        if args.json:
            print(json.dumps(out))
        else:
            for name, us in out.items():
                print(f"{name:36s} {us:10.2f} µs")
        return 0

    cmd = [args.against, __file__, "--json", f"--number={args.number}", f"--repeat={args.repeat}"]
    this: dict[str, float] = {}
    other: dict[str, float] = {}
    for _ in range(args.rounds):
        mine = measure(args.number, args.repeat)
        theirs = json.loads(subprocess.run(cmd, check=True, capture_output=True).stdout)
        for name in mine:
            this[name] = min(this.get(name, float("inf")), mine[name])
            other[name] = min(other.get(name, float("inf")), theirs[name])
    print(f"| call | {args.against} | {sys.executable} | ratio |")
    print("|---|---:|---:|---:|")
    for name in this:
        before, after = other[name], this[name]
        print(f"| {name} | {before:.2f} µs | {after:.2f} µs | {before / after:.1f}× |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
