"""``ddmr sweep``: the paper's tables, a gain grid, or a Monte-Carlo sweep of it."""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ddmr import closed_loop_poles, desired_poles, simulate, trajectories
from ddmr._args import step_count
from ddmr._core import Gains, Robot, Trajectory
from ddmr.commands import montecarlo
from ddmr.commands.flags import add_timing, name, positive_int
from ddmr.commands.reports import (
    NO_PROGRESS,
    add_outputs,
    add_robot,
    check,
    path_file,
    robot_words,
    sim_robot,
    write,
    write_markdown,
)
from ddmr.experiments import paper, report
from ddmr.experiments.batch import Run, run_batch

__all__ = ["MAX_GRID", "MAX_RANGE", "paper_findings", "register"]

#: Most values in one a:b:n range, and most runs in one sweep grid: beyond
#: them the grid alone would not fit in memory (and would run for hours).
MAX_RANGE = 100_000
MAX_GRID = 1_000_000


def _range(text: str) -> list[float]:
    """``a:b:n`` (n values from a to b) or ``x,y,z``."""
    try:
        if ":" in text:
            a, b, n = text.split(":")
            if not 1 <= int(n) <= MAX_RANGE:
                raise ValueError
            values: list[float] = np.linspace(float(a), float(b), int(n)).tolist()
            return values
        return [float(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a:b:n (n values from a to b, 1 <= n <= {MAX_RANGE}) "
            f"or a comma list, got {text!r}"
        ) from None


# --- ddmr sweep --paper ---------------------------------------------------------------

PAPER_HEADERS = (
    "table",
    "ζ",
    "ω_n",
    "gains",
    "k1, k2, k3",
    "paper Δx, Δy, Δθ",
    "ours Δx, Δy, Δθ",
    "paper Δt [s]",
    "ours t_s e3 [s]",
    "ours t_s pos [s]",
    "final pos err [m]",
)


def _paper_rows(records: list[dict[str, Any]]) -> list[list[Any]]:
    return [
        [
            r["table"],
            r["zeta"],
            r["omega_n"],
            r["variant"],
            (r["k1"], r["k2"], r["k3"]),
            r["paper_mean_error"],
            tuple(r["mean_world"]),
            r["paper_delta_t"],
            r["settling_heading"],
            r["settling_position"],
            r["final_position"],
        ]
        for r in records
    ]


def _paper_plots(args: argparse.Namespace) -> list[tuple[str, Path]]:
    from ddmr.experiments import plots

    out = args.plots
    ref = trajectories.constant(paper.V_R, paper.W_R, start=(0.0, 0.0, 0.0))
    robot = Robot(0.033, 0.080)
    row = next(r for r in paper.TABLE1 if r.zeta == 0.6)
    variants = {
        "paper gains (2.4, 0.8, 2.4)": Gains.explicit(*row.k),
        "eq. (17), ζ = 0.6, ω_n = 2": Gains.pole_placement(0.6, 2.0),
        "scheduled, ζ = 0.6, g = 1": Gains.scheduled(0.6, 1.0),
    }
    runs = {
        k: simulate(ref, g, robot=robot, q0=paper.START, duration=args.duration, dt=args.dt)
        for k, g in variants.items()
    }
    what = (
        f"the paper's arc (v_r = {paper.V_R:g} m/s, ω_r = {paper.W_R:g} rad/s) from the "
        f"origin, the robot starting at ({paper.START[0]:g} m, {paper.START[1]:g} m, "
        f"{paper.START[2]:g} rad)\n"
        f"r = 0.033 m, b = 0.08 m, no wheel limit, {args.duration:g} s; "
        "the paper's gains beside eq. (17)'s and the scheduled ones (ζ = 0.6)"
    )
    figs = [
        ("x–y paths, ζ = 0.6, ω_n = 2", plots.paths(runs, out / "paper-paths.png", what)),
        ("Tracking errors, ζ = 0.6, ω_n = 2", plots.errors(runs, out / "paper-errors.png", what)),
        (
            "Wheel speeds (r = 0.033 m, b = 0.08 m)",
            plots.wheels(runs, out / "paper-wheels.png", None, what),
        ),
    ]
    sets = [(f"eq. (17), ζ = {r.zeta}", desired_poles(r.zeta, 2.0)) for r in paper.TABLE1[::2]]
    sets.append(
        (
            "paper gains (2.4, 0.8, 2.4)",
            closed_loop_poles(Gains.explicit(*row.k), paper.V_R, paper.W_R),
        )
    )
    title = (
        f"closed-loop poles of the error model at (v_r, ω_r) = ({paper.V_R:g} m/s, "
        f"{paper.W_R:g} rad/s), ω_n = 2 rad/s"
    )
    figs.append(("Closed-loop poles, ω_n = 2", plots.poles(sets, out / "paper-poles.png", title)))
    return figs


def _sweep_paper(args: argparse.Namespace) -> int:
    check(args)
    t0 = time.perf_counter()
    records = paper.reproduce(duration=args.duration, dt=args.dt)
    elapsed = time.perf_counter() - t0
    rows = _paper_rows(records)
    print("Reproduction of Nurmaini et al. (2017), Tables 1 and 2. Interpretation of open points:")
    for k, v in paper.INTERPRETATION.items():
        print(f"  - {k}: {v}")
    print()
    print(report.text_table(PAPER_HEADERS, rows, keys=4))
    print(f"\n{len(records)} runs in {elapsed:.2f} s")
    meta = {"interpretation": paper.INTERPRETATION, "duration": args.duration, "dt": args.dt}
    write(args, records, meta)
    figs = _paper_plots(args) if args.plots else []
    if args.markdown:
        md = ["## How the open points are read", ""]
        md += [f"- **{k}**: {v}" for k, v in paper.INTERPRETATION.items()]
        md += ["", "## Tables 1 and 2: the paper's figures beside ours", ""]
        md += [report.markdown_table(PAPER_HEADERS, rows), ""]
        md += [paper_findings(records, args.duration), ""]
        write_markdown(args.markdown, "Reproducing the paper's Tables 1 and 2", md, figs)
    return 0


def paper_findings(records: list[dict[str, Any]], duration: float) -> str:
    """What agrees with the paper and what cannot, with this run's figures."""

    def span(variant: str, key: str) -> str:
        vals = [r[key] for r in records if r["variant"] == variant]
        return f"{report.fmt(min(vals))} to {report.fmt(max(vals))}"

    return f"""## What agrees and what cannot

- **Convergence with eq. (17) gains** agrees with the paper's claim: the
  position error after {duration:g} s is {span("eq. (17)", "final_position")} m
  and the heading error settles (2 % band) in
  {span("eq. (17)", "settling_heading")} s over the rows.
- **The paper's stated gains** (k2 = 0.8 in every row) settle the heading in
  {span("paper gains", "settling_heading")} s, but leave a slow cross-track
  mode: with k2·|v_r| = 0.008 s⁻² the position error is still
  {span("paper gains", "final_position")} m after {duration:g} s.
- **The scheduled form with the tables' g = 1** gives gains of order 0.01–0.04
  at (v_r, ω_r) = (0.01, 0.02): the robot barely turns in {duration:g} s
  (final position error {span("scheduled g=1", "final_position")} m).
- **The gains themselves** cannot agree: neither eq. (17)
  (k2 = (ω_n² − ω_r²)/|v_r| ≈ 400 at v_r = 0.01) nor the scheduled form
  (k2 = g·|v_r| = 0.01) gives the tables' k2 = 0.8, and Table 2's ω_n = 5 row
  lists k1 = k3 = 0.8 where 2ζω_n = 6.
- **The signed mean errors** cannot agree in detail: the paper's signs flip
  from row to row (+, −, −, +, +, −, + over ζ = 0.2 … 0.8) while the gains
  change monotonically; ours change monotonically with ζ for each gain
  form. Every such mean also depends on the run's length, which the paper
  does not give.
- **"Average Δt"** cannot be matched: the paper's 0.025–0.28 s are far below
  any settling time these poles allow (about 4/(ζω_n) = 3.3 s for ζ = 0.6,
  ω_n = 2); our settling times are of that order.
"""


# --- ddmr sweep (grid) ------------------------------------------------------------------


#: ``--trajectory NAME``: the sweep's references, each with its start pose.
#: The grid sweep's named references, each with the start pose it is swept
#: from (their names are ``ddmr run``'s and ``ddmr compare``'s for the same
#: kind of path, sized here for the paper's study; a test keeps them so).
SWEEP_REFERENCES: dict[str, Callable[[], tuple[Trajectory, tuple[float, float, float]]]] = {
    "paper": lambda: (trajectories.constant(paper.V_R, paper.W_R), paper.START),
    "circle": lambda: (trajectories.circle(1.0, 0.2), (1.1, -0.1, 1.7)),
    "figure-eight": lambda: (trajectories.figure_eight(period=60.0), (1.1, 0.8, 0.0)),
    "lemniscate": lambda: (trajectories.lemniscate(a=1.0, period=60.0), (1.1, 0.1, 1.8)),
}
REFERENCES = tuple(SWEEP_REFERENCES)


def _reference(name: str) -> tuple[Trajectory, tuple[float, float, float]]:
    return SWEEP_REFERENCES[name]()


def _trajectory(text: str) -> str:
    """A reference's name (either spelling), or a path file."""
    if trajectories.is_path_file(text):
        return text
    if name(text) not in REFERENCES:
        raise argparse.ArgumentTypeError(
            f"invalid choice: {text!r} (choose from {', '.join(REFERENCES)}, or a path file)"
        )
    return name(text)


def _chosen(
    args: argparse.Namespace, robot: Robot
) -> tuple[Trajectory, tuple[float, float, float]]:
    return path_file(args, robot, REFERENCES) or _reference(args.trajectory)


def _sweep_grid(args: argparse.Namespace) -> int:
    robot = _robot(args)
    ref, q0 = _chosen(args, robot)
    check(args)
    sizes = (len(args.zeta), len(args.omega_n if args.law == "pole-placement" else args.g))
    grid, make, names = montecarlo.gain_points(args)
    if len(grid) > MAX_GRID:
        raise ValueError(
            f"the grid {names[0]} × {names[1]} must hold at most {MAX_GRID} runs, "
            f"got {sizes[0]} × {sizes[1]} = {len(grid)}"
        )
    runs = [Run(ref, make(a, b), robot, q0) for a, b in grid]
    t0 = time.perf_counter()
    table = run_batch(runs, args.duration, args.dt, progress=not args.no_progress)
    elapsed = time.perf_counter() - t0
    steps = round(args.duration / args.dt) + 1
    print(
        f"{len(runs)} runs × {steps} samples ({args.law}, reference {args.trajectory}, "
        f"{robot_words(args, robot)}) in {elapsed:.2f} s"
    )
    records = []
    for i, (a, b) in enumerate(grid):
        rec: dict[str, Any] = {names[0]: a, names[1]: b}
        for k, col in table.items():
            v = col[i]
            rec[k] = v.tolist() if hasattr(v, "tolist") else v
        records.append(rec)
    for metric in ("rms_position", "settling_position", "itae_position", "final_position"):
        best = sorted(records, key=lambda r: _key(r[metric]))[: args.top]
        extra = [k for k in ("rms_position", "time_saturated") if k != metric]
        print(f"\nbest {args.top} by {metric}:")
        print(
            report.text_table(
                (*names, metric, *extra),
                [(r[names[0]], r[names[1]], r[metric], *(r[k] for k in extra)) for r in best],
            )
        )
    meta = {"gains": args.law, "reference": args.trajectory, "limits": _limits(args)}
    meta["robot"] = sim_robot(args).label
    write(args, records, meta)
    return 0


def _key(v: Any) -> float:
    return float("inf") if v is None or (isinstance(v, float) and np.isnan(v)) else float(v)


def _limits(args: argparse.Namespace) -> str:
    """``--limits``; by default the robot's own when ``--robot`` names one,
    else none (the paper's study: a Burger's geometry, no wheel limit)."""
    if args.limits is not None:
        return str(args.limits)
    return "robot" if args.robot is not None else "none"


def _robot(args: argparse.Namespace) -> Robot:
    """The robot of ``--robot`` (default: the Burger), with its wheel limit
    unless ``--limits none``."""
    robot = sim_robot(args).robot
    return robot if _limits(args) == "robot" else robot.unlimited()


def _sweep(args: argparse.Namespace) -> int:
    montecarlo.check(args)
    if args.monte_carlo is not None:
        step_count(args.duration, args.dt)
        robot = _robot(args)
        ref, q0 = _chosen(args, robot)
        return montecarlo.command(args, ref, q0, robot, *montecarlo.gain_points(args))
    return _sweep_paper(args) if args.paper else _sweep_grid(args)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("sweep", help="reproduce the paper's tables, or sweep a gain grid")
    p.add_argument("--paper", action="store_true", help="reproduce Tables 1 and 2")
    p.add_argument(
        "--law",
        type=name,
        choices=("pole-placement", "scheduled"),
        default="pole-placement",
        help="the paper's law with eq. (17) gains from (ζ, ω_n), or Klančar's scheduled "
        "gains from (ζ, g) (default: %(default)s)",
    )
    p.add_argument("--zeta", type=_range, default=_range("0.2:0.8:7"), help="a:b:n or list")
    p.add_argument("--omega-n", type=_range, default=_range("2"), help="a:b:n or list")
    p.add_argument("--g", type=_range, default=_range("1"), help="a:b:n or list")
    p.add_argument(
        "--trajectory",
        type=_trajectory,
        metavar="NAME|FILE",
        default="paper",
        help=f"one of {', '.join(REFERENCES)}, or a path file (CSV: t,x,y[,theta,v,w]) "
        "(default: %(default)s)",
    )
    add_robot(p, "the TurtleBot3 Burger")
    p.add_argument(
        "--limits",
        choices=("none", "robot"),
        default=None,
        help="the robot's wheel limit, or none (default: the robot's with --robot, else none, "
        "as the paper)",
    )
    add_timing(p, duration=20.0)
    p.add_argument("--top", type=positive_int, default=5, help="rows in each best-of table")
    p.add_argument("--no-progress", action="store_true", help=NO_PROGRESS)
    add_outputs(p)
    montecarlo.add_arguments(p)
    p.set_defaults(func=_sweep)
