"""``ddmr parity``: the Rust core against the NumPy reference, bit for bit.

With the default ``--math libm`` every array of every run and every output
of every primitive must be bit-identical; the first difference is printed
with its step, field and both bit patterns, and the command exits 1. With
``--math platform`` the reference uses NumPy's own sin/cos/atan2, and the
command checks the largest position deviation of each run against a
tolerance instead (1e-9 m for float64 over the default 60 s).

Runs are named TRAJECTORY/LAW, spelt as on the rest of the command line
(``figure-eight/pole-placement``); ``--only`` takes either spelling.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ddmr.reference.sim import Run

import argparse
import math
import time

#: Largest position deviation (m) allowed in platform mode, per dtype.
PLATFORM_TOLERANCE = {"float64": 1e-9, "float32": 1e-5}


def _dtypes(choice: str) -> list[str]:
    return ["float64", "float32"] if choice == "both" else [choice]


def _runs(args: argparse.Namespace, duration: float) -> list[tuple[str, Run]]:
    """The standard runs whose name contains ``--only``; none is an error, not a pass."""
    from ddmr import parity
    from ddmr._args import step_count
    from ddmr.commands.flags import name

    step_count(duration, args.dt)  # before the first run, not inside it
    runs = [(name(n), r) for n, r in parity.standard_runs(duration, args.dt)]
    chosen = [(n, r) for n, r in runs if args.only in n]
    if not chosen:
        trajectories = ", ".join(name(t) for t in parity.standard_trajectories())
        laws = ", ".join(name(g) for g in parity.standard_laws())
        raise ValueError(
            f"--only {args.only!r} matches no run; runs are TRAJECTORY/LAW with "
            f"TRAJECTORY one of {trajectories} and LAW one of {laws}"
        )
    return chosen


def _bitwise(args: argparse.Namespace) -> int:
    import numpy as np

    from ddmr import parity

    duration = 600.0 if args.duration is None else args.duration
    t0 = time.perf_counter()
    comparisons = steps = checks = failures = 0
    runs = _runs(args, duration)
    print(
        f"ddmr parity: Rust core vs NumPy reference (libm route), bit for bit; "
        f"{len(runs)} runs of {duration:g} s at dt = {args.dt:g} s"
    )
    for dtype in _dtypes(args.dtype):
        for c in parity.check_runs(runs, dtype):
            print(c)
            comparisons += c.comparisons
            steps += c.steps
            checks += 1
            failures += not c.identical
        if args.rows:
            rng = np.random.default_rng(args.seed)
            for name, kwargs in parity.random_cases(rng, args.rows, dtype):
                c = parity.check_primitive(name, dtype, **kwargs)
                print(c)
                comparisons += c.comparisons
                checks += 1
                failures += not c.identical
    took = time.perf_counter() - t0
    verdict = "all bit-identical" if not failures else f"{failures} DIFFER"
    print(
        f"{checks} checks, {steps} run steps, {comparisons} bitwise comparisons: "
        f"{verdict} ({took:.1f} s)"
    )
    return 1 if failures else 0


def _platform(args: argparse.Namespace) -> int:
    from ddmr import parity, reference

    duration = 60.0 if args.duration is None else args.duration
    runs = _runs(args, duration)
    print(
        f"ddmr parity --math platform: reference with NumPy's sin/cos/atan2; "
        f"{len(runs)} runs of {duration:g} s at dt = {args.dt:g} s"
    )
    failures = 0
    for dtype in _dtypes(args.dtype):
        tol = PLATFORM_TOLERANCE[dtype] if args.tolerance is None else args.tolerance
        refs = reference.simulate_many([r for _, r in runs], dtype=dtype, math="platform")
        worst = 0.0
        for (name, run), (res, _err) in zip(runs, refs):
            core, _ = parity.run_core(run, dtype)
            d = parity.max_deviation(core, res)
            ok = len(core) == len(res) and d["position"] <= tol
            failures += not ok
            worst = max(worst, d["position"])
            print(
                f"{dtype:8} {name:34} max |dx|,|dy| {d['position']:.3g} m, "
                f"|dtheta| {d['heading']:.3g} rad, |de| {d['e']:.3g}  "
                f"{'ok' if ok else 'EXCEEDS'} (tolerance {tol:g} m)"
            )
        print(f"{dtype}: largest position deviation {worst:.3g} m")
    return 1 if failures else 0


def main(args: argparse.Namespace) -> int:
    if args.tolerance is not None:
        if args.math != "platform":
            raise ValueError("--tolerance applies to --math platform only")
        if not (math.isfinite(args.tolerance) and args.tolerance >= 0):
            raise ValueError(f"tolerance must be finite and >= 0 m, got {args.tolerance!r}")
    return _platform(args) if args.math == "platform" else _bitwise(args)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    from ddmr.commands.flags import add_timing, name, nonnegative_int

    p = sub.add_parser(
        "parity",
        help="check that the Rust core computes exactly what the NumPy reference says",
        # The module's docstring without its reST markup: what a terminal shows.
        description=(__doc__ or "").replace("``", ""),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--dtype",
        choices=("float64", "float32", "both"),
        default="both",
        help="the scalar the core and the reference compute in (default: %(default)s)",
    )
    add_timing(p, None, "600 = 60 000 steps; 60 with --math platform")
    p.add_argument(
        "--math",
        choices=("libm", "platform"),
        default="libm",
        help="the reference's transcendentals: the core's libm (bitwise) or NumPy's (tolerance)",
    )
    p.add_argument(
        "--rows",
        type=nonnegative_int,
        default=1000,
        help="random rows per primitive for the single-step checks (0 skips them)",
    )
    p.add_argument("--seed", type=nonnegative_int, default=0, help="seed of the random rows")
    p.add_argument(
        "--only",
        type=name,
        default="",
        help="only runs whose name (TRAJECTORY/LAW, e.g. figure-eight/pole-placement) "
        "contains this text",
    )
    p.add_argument(
        "--tolerance", type=float, default=None, help="platform mode: allowed deviation (m)"
    )
    p.set_defaults(func=main)
