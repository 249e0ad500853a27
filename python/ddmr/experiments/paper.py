"""The experiment of Nurmaini et al. (2017), section 5, and its Tables 1–2.

The paper leaves several points open; :data:`INTERPRETATION` states how this
reproduction settles each, and every report prints it. The paper's own
figures are transcribed in :data:`TABLE1` and :data:`TABLE2`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ddmr import trajectories
from ddmr._core import Gains, Robot
from ddmr.experiments.batch import Run, run_batch

__all__ = ["INTERPRETATION", "TABLE1", "TABLE2", "PaperRow", "reproduce"]

#: Start pose of the robot (section 5).
START = (0.0, 0.0, 0.78)
#: "initial linear velocity 0.01 m/s and angular velocity 0.02 rad/s".
V_R, W_R = 0.01, 0.02
G = 1.0

INTERPRETATION = {
    "reference": "driven by constant (v_r, w_r) = (0.01 m/s, 0.02 rad/s) from (0, 0, 0); "
    "the robot starts at (0, 0, 0.78)",
    "model": "the kinematic unicycle, eq. (9), RK4 with the command held over each step; "
    "no wheel-speed limit (the paper states none)",
    "sample time": "dt = 0.01 s (not given in the paper)",
    "duration": "20 s by default (not given; the signed means shrink as it grows)",
    "average error": "the signed mean over all samples of (x_r - x, y_r - y, wrap(th_r - th)), "
    "the world frame the tables' Δx, Δy, Δθ name; the robot-frame mean of (e1, e2, e3) "
    "is in the CSV/JSON output",
    "average Δt": "undefined in the paper; read as a time to steady state, reported as the "
    "2 % settling time of |e3| and of the position error (entry for good into 2 % of each "
    "signal's peak)",
    "gains": "each row three ways: the paper's stated (k1, k2, k3); eq. (17) pole placement "
    "from (zeta, omega_n), whose k2 = (omega_n^2 - w_r^2)/|v_r| is about 400 here; and the "
    "scheduled form with the tables' g = 1",
}


@dataclass(frozen=True)
class PaperRow:
    """One row of the paper's tables, as printed."""

    table: str
    zeta: float
    omega_n: float
    k: tuple[float, float, float]
    mean_error: tuple[float, float, float]  #: "Average of error" Δx, Δy, Δθ
    delta_t: float  #: "Average of Δt" (equal for e1, e2, e3 in every row)


TABLE1 = [
    PaperRow("1", 0.2, 2, (0.8, 0.8, 0.8), (2.8e-3, 1.4e-3, -3e-3), 7e-2),
    PaperRow("1", 0.3, 2, (1.2, 0.8, 1.2), (-4e-3, -2e-3, 4.9e-3), 2.8e-1),
    PaperRow("1", 0.4, 2, (1.6, 0.8, 1.6), (-3e-3, -1e-3, 4e-3), 2.4e-1),
    PaperRow("1", 0.5, 2, (2.0, 0.8, 2.0), (3e-4, 7e-5, -2e-4), 3.3e-2),
    PaperRow("1", 0.6, 2, (2.4, 0.8, 2.4), (4e-4, 1e-4, -4e-4), 2.5e-2),
    PaperRow("1", 0.7, 2, (2.8, 0.8, 2.8), (-7.3e-4, -2.1e-4, 7.7e-4), 8.7e-2),
    PaperRow("1", 0.8, 2, (3.2, 0.8, 3.2), (1e-4, 2e-5, -9.6e-5), 3.6e-2),
]

TABLE2 = [
    PaperRow("2", 0.6, 5, (0.8, 0.8, 0.8), (1.2e-3, 1.7e-4, -9.3e-4), 3.5e-2),
    PaperRow("2", 0.6, 2, (2.4, 0.8, 2.4), (4e-4, 1e-4, -4e-4), 2.5e-2),
    PaperRow("2", 0.6, 1, (1.2, 0.8, 1.2), (2e-4, 8e-5, -2e-4), 5e-2),
]

#: The gain variants each paper row is run with.
VARIANTS = ("paper gains", "eq. (17)", "scheduled g=1")


def _gains(row: PaperRow, variant: str) -> Gains:
    if variant == "paper gains":
        return Gains.explicit(*row.k)
    if variant == "eq. (17)":
        return Gains.pole_placement(row.zeta, row.omega_n)
    return Gains.scheduled(row.zeta, G)


def reproduce(duration: float = 20.0, dt: float = 0.01) -> list[dict[str, Any]]:
    """Runs every row of Tables 1 and 2 with every gain variant.

    Returns one record a (row, variant): the paper's figures beside ours.
    """
    reference = trajectories.constant(V_R, W_R, start=(0.0, 0.0, 0.0))
    robot = Robot(0.033, 0.080)  # no wheel limit; r and b do not enter the unicycle
    cases = [(row, v) for row in (*TABLE1, *TABLE2) for v in VARIANTS]
    runs = [Run(reference, _gains(row, v), robot, START) for row, v in cases]
    table = run_batch(runs, duration, dt)
    records = []
    for i, (row, variant) in enumerate(cases):
        k = _gains(row, variant).at(V_R, W_R)
        records.append(
            {
                "table": row.table,
                "zeta": row.zeta,
                "omega_n": row.omega_n,
                "variant": variant,
                "k1": k[0],
                "k2": k[1],
                "k3": k[2],
                "paper_k": row.k,
                "paper_mean_error": row.mean_error,
                "paper_delta_t": row.delta_t,
                **{name: _plain(table[name][i]) for name in table},
            }
        )
    return records


def _plain(v: Any) -> Any:
    if hasattr(v, "tolist"):
        return v.tolist()
    return v
