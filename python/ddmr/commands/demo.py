"""``ddmr demo``: the controller converging, in a few printed tables.

Three runs on a TurtleBot3 Burger model: the paper's scenario, a
figure-eight slow enough for the Burger's wheel limits, and Klančar's
original (faster) figure-eight, where saturation keeps the robot on its arc.
"""

from __future__ import annotations

import argparse

import numpy as np

from ddmr import Gains, Robot, simulate, trajectories
from ddmr.simulation import SimResult

CHECKPOINTS = (0.0, 0.5, 1.0, 2.0, 3.0, 5.0, 10.0, 20.0, 30.0, 60.0)


def _table(title: str, res: SimResult) -> str:
    lines = [title, f"{'t [s]':>7} {'e1 [m]':>11} {'e2 [m]':>11} {'e3 [rad]':>11} {'|e| [m]':>10}"]
    pos = res.position_error
    for tc in CHECKPOINTS:
        if tc > res.t[-1] + 1e-9:
            break
        k = round(tc / res.dt)
        e1, e2, e3 = res.e[k]
        lines.append(f"{tc:7.1f} {e1:11.3e} {e2:11.3e} {e3:11.3e} {pos[k]:10.3e}")
    lines.append(
        f"  time saturated {res.time_saturated:.2f} s, "
        f"peak wheel speed {np.abs(res.wheel).max():.2f} rad/s"
    )
    return "\n".join(lines)


def run() -> list[tuple[str, SimResult]]:
    """The demo's three runs: (title, result)."""
    slow_eight = trajectories.figure_eight(period=60.0)
    klancar = trajectories.figure_eight(period=30.0)
    scheduled = Gains.scheduled(0.9, 85.0)
    cases = [
        (
            "Paper scenario: reference (v_r, w_r) = (0.01 m/s, 0.02 rad/s) from (0, 0, 0); "
            "robot starts at (0, 0, 0.78); pole placement zeta = 0.6, omega_n = 2",
            trajectories.constant(0.01, 0.02, start=(0, 0, 0)),
            Gains.pole_placement(0.6, 2.0),
            (0.0, 0.0, 0.78),
            20.0,
        ),
        (
            "Figure-eight, period 60 s (peak 0.16 m/s), from (1.1, 0.8, 0); "
            "scheduled gains zeta = 0.9, g = 85",
            slow_eight,
            scheduled,
            (1.1, 0.8, 0.0),
            60.0,
        ),
        (
            "Klancar's figure-eight, period 30 s (peak 0.33 m/s > Burger's 0.22 m/s): "
            "the wheel limit scales both wheels, keeping the curvature",
            klancar,
            scheduled,
            (1.1, 0.8, 0.0),
            30.0,
        ),
    ]
    burger = Robot.turtlebot3_burger()
    return [
        (title, simulate(ref, gains, robot=burger, q0=q0, duration=duration))
        for title, ref, gains, q0, duration in cases
    ]


def main(_args: argparse.Namespace | None = None) -> int:
    for title, res in run():
        print(_table(title, res))
        print()
    return 0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("demo", help="show the controller converging on three references")
    p.set_defaults(func=main)
