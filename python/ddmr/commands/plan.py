"""``ddmr plan``: waypoints planned into a timed path for a robot."""

from __future__ import annotations

import argparse

from ddmr.commands.flags import output_file
from ddmr.commands.reports import add_robot, sim_robot

__all__ = ["register"]


def _plan(args: argparse.Namespace) -> int:
    """Plans ``WAYPOINTS.csv`` (columns x, y) with the robot's wheel limit and
    writes the timed path (t, x, y, theta, v, w) that every ``--trajectory``
    takes; the file is complete or absent."""
    from ddmr import pathfile, trajectories

    if args.output.exists() and not args.overwrite:
        raise ValueError(f"output {str(args.output)!r} exists: --overwrite replaces it")
    who = sim_robot(args)
    table = pathfile.read(args.waypoints)
    if table.timed:
        raise ValueError(
            f"trajectory file {args.waypoints!r} is already a timed path (it has t): "
            "plan takes waypoints (columns x, y)"
        )
    path = trajectories.from_csv(
        args.waypoints, who.robot, max_speed=args.max_speed, max_accel=args.max_accel
    )
    trajectories.to_csv(path, args.output, overwrite=args.overwrite)
    p = path.params
    print(who.summary())
    print(
        f"wrote {args.output}: {len(p['t'])} samples over {p['t'][-1]:.3g} s, "
        f"peak {abs(p['v']).max():.3g} m/s, peak turn {abs(p['w']).max():.3g} rad/s"
    )
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "plan",
        help="plan waypoints (x, y) into a timed path the robot's wheels allow",
        description=(
            "A smooth path through the waypoints (a cubic spline), timed from rest to "
            "rest so that both wheels stay within 0.8 of the robot's wheel limit, "
            "written as a path file for --trajectory."
        ),
    )
    p.add_argument("waypoints", metavar="WAYPOINTS.csv", help="a CSV with columns x,y (m)")
    add_robot(p, "the TurtleBot3 Burger")
    p.add_argument("-o", "--output", type=output_file, required=True, help="the path file to write")
    p.add_argument("--overwrite", action="store_true", help="replace an existing output file")
    p.add_argument(
        "--max-speed", type=float, default=None, help="m/s (default: 0.8 of the robot's top speed)"
    )
    p.add_argument(
        "--max-accel",
        type=float,
        default=None,
        help="m/s² (default: the max speed reached in 1 s)",
    )
    p.set_defaults(func=_plan)
