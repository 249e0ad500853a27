"""``ddmr compare``: every tracking law on the standard references, ranked."""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from ddmr import simulate, trajectories
from ddmr._core import Trajectory
from ddmr.commands.flags import add_timing
from ddmr.commands.reports import (
    NO_PROGRESS,
    SimRobot,
    add_outputs,
    add_robot,
    check,
    path_file,
    sim_robot,
    write,
    write_markdown,
)
from ddmr.experiments import compare as cmp
from ddmr.experiments import compare_text, report

__all__ = ["register"]


COMPARE_HEADERS = (
    "reference",
    "condition",
    "offset",
    "law",
    "rms pos [m]",
    "max pos [m]",
    "final pos [m]",
    "ITAE pos",
    "rms e3 [rad]",
    "t_s pos [s]",
    "t_sat [s]",
    "peak θ̇ [rad/s]",
)


def _compare_rows(records: list[dict[str, Any]]) -> list[list[Any]]:
    keys = ("rms_position", "max_position", "final_position", "itae_position", "rms_heading")
    return [
        [r["reference"], r["condition"], r["offset"], r["law"]]
        + [r[k] for k in keys]
        + [r["settling_position"], r["time_saturated"], r["peak_wheel_speed"]]
        for r in records
    ]


def _compare_plots(
    args: argparse.Namespace, who: SimRobot, refs: dict[str, Trajectory] | None = None
) -> list[tuple[str, Path]]:
    from ddmr.experiments import plots

    figs = []
    for ref_name, ref in (cmp.references() if refs is None else refs).items():
        off = cmp.OFFSETS[0]
        q0 = cmp.offset_start(ref, off)
        runs = {
            name: simulate(ref, law, robot=who.robot, q0=q0, duration=args.duration, dt=args.dt)
            for name, law in cmp.laws(ref).items()
        }
        # What every figure shows: the reference, the robot and its limit, the start.
        what = (
            f"{trajectories.describe(ref)}\n{who.label} limits, start offset "
            f"(along, left, heading) = ({off[0]:g} m, {off[1]:g} m, {off[2]:g} rad), "
            f"{len(runs)} laws, {args.duration:g} s"
        )
        caption = f"{ref_name}, {who.label} limits"
        out = args.plots / f"compare-{ref_name}"
        figs.append((f"{caption}: paths", plots.paths(runs, f"{out}-paths.png", what)))
        figs.append((f"{caption}: errors", plots.errors(runs, f"{out}-errors.png", what)))
        figs.append(
            (
                f"{caption}: wheel speeds",
                plots.wheels(runs, f"{out}-wheels.png", who.robot.max_wheel_speed, what),
            )
        )
    return figs


def _unconverged(records: list[dict[str, Any]], tol: float = 0.01) -> str:
    """The (law, reference, condition) cases ending more than ``tol`` metres off."""
    bad: dict[tuple[str, str, str], list[float]] = {}
    for r in records:
        if not r["final_position"] <= tol:
            bad.setdefault((r["law"], r["reference"], r["condition"]), []).append(
                r["final_position"]
            )
    if not bad:
        return f"Every run ends within {tol:g} m of its reference."
    lines = [f"Runs ending more than {tol:g} m from the reference (final error per offset):", ""]
    for (law, ref, cond), errs in sorted(bad.items()):
        lines.append(f"- {law} on the {ref}, {cond}: " + ", ".join(f"{e:.3g} m" for e in errs))
    return "\n".join(lines)


def _compare(args: argparse.Namespace) -> int:
    check(args)
    who = sim_robot(args)
    if who.robot.max_wheel_speed is None:
        raise ValueError(
            f"robot {who.label!r} has no max_wheel_speed: the comparison's limited "
            "conditions need a wheel limit"
        )
    path = path_file(args, who.robot)
    refs = {Path(args.trajectory).stem: path[0]} if path else None
    print(who.summary())
    t0 = time.perf_counter()
    records = cmp.run(
        args.duration,
        args.dt,
        progress=not args.no_progress,
        refs=refs,
        robot=who.robot,
        label=who.label,
    )
    elapsed = time.perf_counter() - t0
    rows = _compare_rows(records)
    print(report.text_table(COMPARE_HEADERS, rows, keys=4))
    print(f"\n{len(records)} runs of {args.duration:g} s in {elapsed:.2f} s")
    rankings = {m: cmp.ranking(records, m) for m in cmp.RANKED}
    for m, ranked in rankings.items():
        scenarios = len(records) // len(ranked)
        print(f"\nranking by {m} (mean rank over {scenarios} scenarios, median value):")
        for i, (law, rank, med) in enumerate(ranked, 1):
            print(f"  {i}. {law:<18} rank {rank:4.2f}   median {report.fmt(med)}")
    meta = {"duration": args.duration, "dt": args.dt, "offsets": cmp.OFFSETS}
    write(args, records, meta)
    figs = _compare_plots(args, who, refs) if args.plots else []
    if args.markdown:
        setup = compare_text.setup_markdown(who.robot, who.label, who.phrase)
        md = [setup, "", "## Rankings", ""]
        for m, ranked in rankings.items():
            places = (f"{i}. {law} ({rank:.2f})" for i, (law, rank, _) in enumerate(ranked, 1))
            md += [f"**{m}**: " + ", ".join(places), ""]
        md += ["## Runs that do not converge", ""]
        md += [_unconverged(records), ""]
        md += ["## Every run", "", report.markdown_table(COMPARE_HEADERS, rows), ""]
        title = "The paper's law beside the classic tracking laws"
        write_markdown(args.markdown, title, md, figs)
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    c = sub.add_parser("compare", help="every tracking law on circle, figure-eight, lemniscate")
    add_timing(c, duration=60.0)
    c.add_argument("--no-progress", action="store_true", help=NO_PROGRESS)
    c.add_argument(
        "--trajectory",
        metavar="FILE",
        default=None,
        help="a path file (CSV: t,x,y[,theta,v,w], or waypoints x,y planned for the robot) "
        "instead of the standard references",
    )
    add_robot(c, "the TurtleBot3 Burger")
    add_outputs(c)
    c.set_defaults(func=_compare)
