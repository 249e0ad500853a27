"""``ddmr sweep --monte-carlo N``: its options, their checks, and the summary printed.

The gain grid, reference, robot and limits are the grid sweep's own options; each
gain point meets the same ``N`` draws. ``--cluster local`` or
``--scheduler ADDRESS`` sends the batches to Dask instead of this process;
the table is the same either way.
"""

from __future__ import annotations

import argparse
import os
import time
import warnings
from collections.abc import Callable
from typing import Any

from ddmr._core import Gains, Robot, Trajectory
from ddmr.commands.flags import (
    add_fields,
    field_values,
    nonnegative_int,
    option_fields,
    output_file,
    positive_int,
)
from ddmr.commands.reports import robot_words
from ddmr.experiments import montecarlo as mc
from ddmr.experiments import report

__all__ = ["add_arguments", "check", "command"]

#: The Monte-Carlo options that are not :class:`~ddmr.experiments.montecarlo.Spreads`
#: fields → their default when --monte-carlo is given (None there: a default
#: that depends on other options). Every one defaults to None while parsing,
#: so that only options a user gave are told apart from those left out.
DEFAULTS: dict[str, Any] = {
    "seed": 0,
    "fail_above": 0.01,
    "chunk": 10_000,
    "cluster": None,
    "scheduler": None,
    "workers": None,
    "output": None,
}

#: Grid-sweep outputs that a Monte-Carlo sweep writes with --output instead.
GRID_ONLY = ("csv", "json", "markdown", "plots")


def _flag(dest: str) -> str:
    return "--" + dest.replace("_", "-")


def add_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group(
        "Monte-Carlo sweeps",
        "N seeded draws of the uncertainties given below, scored for every gain point of "
        "the grid. No spread is drawn by default: give at least one (e.g. --radius-error "
        "0.02 --offset-position 0.05)",
    )
    g.add_argument("--monte-carlo", type=positive_int, metavar="N", help="draws per gain point")
    g.add_argument("--seed", type=nonnegative_int, help="seed of every draw (default: 0)")
    add_fields(p, mc.Spreads, unset=True, group=g)
    g.add_argument(
        "--fail-above",
        type=float,
        metavar="M",
        help="a run fails beyond this final error (default: 0.01)",
    )
    g.add_argument(
        "--chunk",
        type=positive_int,
        metavar="RUNS",
        help="runs per batch, a Dask task (default: 10000)",
    )
    g.add_argument("--cluster", choices=("local",), help="run the batches on a Dask LocalCluster")
    g.add_argument(
        "--workers", type=positive_int, metavar="N", help="LocalCluster worker processes (cores)"
    )
    g.add_argument(
        "--scheduler", metavar="ADDRESS", help="run on this Dask scheduler (or its scheduler file)"
    )
    g.add_argument(
        "--output", type=output_file, metavar="FILE", help="every run's row as .csv or .npz"
    )


#: The Spreads fields that are drawn at random (the encoders' resolution is not).
_RANDOM = tuple(f for f in option_fields(mc.Spreads) if f != "encoder_cpr")


def _draws_anything(spreads: mc.Spreads) -> bool:
    """Whether any draw differs from the nominal run."""
    return any(getattr(spreads, f) for f in _RANDOM)


def check(args: argparse.Namespace) -> None:
    """What cannot go together, as a ValueError naming the options; Dask if asked for.

    Fills in the Monte-Carlo defaults, so that only options a user gave
    are told apart from those left out.
    """
    options = [*option_fields(mc.Spreads), *DEFAULTS]
    given = [d for d in options if getattr(args, d) is not None]
    if args.monte_carlo is None:
        if given:
            raise ValueError(f"{_flag(given[0])} applies to --monte-carlo")
        return
    if args.paper:
        raise ValueError("--monte-carlo sweeps a gain grid, not --paper")
    for d in GRID_ONLY:
        if getattr(args, d) is not None:
            raise ValueError(f"{_flag(d)} does not apply to --monte-carlo (use --output)")
    if args.cluster and args.scheduler:
        raise ValueError("--cluster local and --scheduler exclude each other")
    if args.workers is not None and args.cluster != "local":
        raise ValueError("--workers applies to --cluster local")
    if args.output is not None and args.output.suffix not in (".csv", ".npz"):
        raise ValueError(f"output must end in .csv or .npz, got {str(args.output)!r}")
    for d, v in DEFAULTS.items():
        if getattr(args, d) is None:
            setattr(args, d, v)
    mc.fail_threshold(args.fail_above)
    args.spreads = mc.Spreads(**field_values(args, mc.Spreads, unset=True))
    if args.cluster or args.scheduler:
        from ddmr.experiments import cluster

        cluster.require("--cluster" if args.cluster else "--scheduler")
    if args.cluster and args.workers is None:
        args.workers = os.cpu_count() or 1


def command(
    args: argparse.Namespace,
    trajectory: Trajectory,
    q0: tuple[float, float, float],
    robot: Robot,
    gains: list[tuple[float, float]],
    make: Callable[[float, float], Gains],
    names: tuple[str, str],
) -> int:
    """Runs the sweep (after :func:`check`) and prints one summary row per gain point."""
    sw = mc.Sweep(
        trajectory,
        tuple(make(a, b) for a, b in gains),
        robot,
        q0,
        args.spreads,
        args.seed,
        args.monte_carlo,
        args.duration,
        args.dt,
    )
    progress = not args.no_progress
    if args.cluster or args.scheduler:
        from ddmr.experiments import cluster

        with cluster.client(args.scheduler, args.workers) as c:
            n = len(c.scheduler_info()["workers"])
            where = f"Dask at {c.scheduler.address} ({n} workers)"
            t0 = time.perf_counter()  # the runs only, not the cluster's start
            table = mc.sweep(sw, args.chunk, cluster.dask_mapper(c, progress))
            elapsed = time.perf_counter() - t0
    else:
        where = "this process"
        t0 = time.perf_counter()
        table = mc.sweep(sw, args.chunk, mc.local(progress))
        elapsed = time.perf_counter() - t0
    if args.output is not None:  # before printing: `ddmr sweep ... | head` must not lose it
        mc.write(args.output, table)
    if args.monte_carlo > 1 and not _draws_anything(args.spreads):
        # Said once the runs are done, so that a bad argument is the only line.
        flags = ", ".join(_flag(f) for f in _RANDOM)
        warnings.warn(
            f"no spread is given, so all {args.monte_carlo} draws are the same run "
            f"(give one of {flags})",
            UserWarning,
            stacklevel=2,
        )
    steps = round(args.duration / args.dt) + 1
    print(
        f"{sw.draws} draws × {len(sw.gains)} gain points = {sw.runs} runs × {steps} samples "
        f"(seed {sw.seed}, reference {args.trajectory}, {robot_words(args, robot)}) on {where} "
        f"in {elapsed:.2f} s ({sw.runs / elapsed:.0f} runs/s)"
    )
    rows = []
    for (a, b), s in zip(gains, mc.summary(table, len(gains), args.fail_above)):
        f, r = s["final_position"], s["rms_position"]
        rows.append(
            (a, b, s["failure_rate"], f["mean"], f["p50"], f["p95"], f["p99"], f["max"],
             r["mean"], r["p95"])
        )  # fmt: skip
    headers = (
        *names,
        f"share failed (final > {args.fail_above:g} m)",
        "final pos mean [m]",
        "p50",
        "p95",
        "p99",
        "max",
        "rms pos mean [m]",
        "p95",
    )
    print(report.text_table(headers, rows, keys=2))
    if args.output is not None:
        print(f"wrote {args.output}")
    return 0


def gain_points(
    args: argparse.Namespace,
) -> tuple[list[tuple[float, float]], Callable[[float, float], Gains], tuple[str, str]]:
    """The grid sweep's gain points, their constructor and the names of its two axes."""
    make: Callable[[float, float], Gains]
    if args.law == "pole-placement":
        axes, make, names = (args.zeta, args.omega_n), Gains.pole_placement, ("zeta", "omega_n")
    else:
        axes, make, names = (args.zeta, args.g), Gains.scheduled, ("zeta", "g")
    return [(a, b) for a in axes[0] for b in axes[1]], make, names
