"""Running many configurations at once, with a progress bar if tqdm is installed."""

from __future__ import annotations

import numbers
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ddmr import _core
from ddmr._args import dtype_name, flag, step_count
from ddmr._core import Gains, Law, Robot, Trajectory
from ddmr.batch import start_rows
from ddmr.experiments import extras
from ddmr.metrics import METRIC_NAMES, Metrics, settle_band
from ddmr.simulation import check_runs

__all__ = ["Encoders", "Run", "run_batch", "run_starts"]


@dataclass(frozen=True)
class Encoders:
    """Close the loop through wheel encoders and odometry, not the true pose.

    Each wheel's position is read every step as
    ``floor(turns·cpr + noise_counts·z)`` counts, z a seeded standard normal
    (a run repeats exactly): :class:`ddmr.encoder.Encoder`, the encoder
    ``ddmr emulate``'s axes count with. The core's odometry, with the
    controller's robot model, turns the readings into the pose the
    controller sees. Metrics still compare the true pose.
    """

    cpr: float = 8192.0
    noise_counts: float = 0.0
    seed: int = 0


@dataclass(frozen=True)
class Run:
    """One configuration: what to track, how, with which robot, from where."""

    trajectory: Trajectory
    law: Gains | Law
    robot: Robot
    q0: tuple[float, float, float]
    plant: Robot | None = None
    encoders: Encoders | None = None

    def spec(self) -> _core.RunSpec:
        """The run as the binding takes it (converted and checked once)."""
        enc = self.encoders
        if enc is None:
            return _core.RunSpec(self.trajectory, self.law, self.robot, self.q0, self.plant)
        return _core.RunSpec(
            self.trajectory,
            self.law,
            self.robot,
            self.q0,
            self.plant,
            encoder_cpr=float(enc.cpr),
            encoder_noise_counts=float(enc.noise_counts),
            encoder_seed=int(enc.seed),
        )


def _specs(runs: Sequence[Run], start: int) -> list[_core.RunSpec]:
    out = []
    for i, r in enumerate(runs, start):
        try:
            out.append(r.spec())
        except ValueError as e:
            # The binding names the encoder's own argument (cpr, noise_counts).
            where = "encoders." if str(e).startswith(("cpr ", "noise_counts ")) else ": "
            raise ValueError(f"runs[{i}].{where}{e}".replace(".: ", ": ")) from None
    return out


#: Updates of run_batch's progress bar, at least (when there are as many runs).
BAR_STEPS = 50


def run_batch(
    runs: Sequence[Run],
    duration: float,
    dt: float = _core.DEFAULT_TS,
    dtype: object = np.float64,
    progress: bool = False,
    chunk: int = 500,
    settle_frac: float = 0.02,
    settle_floor: float = 1e-9,
) -> dict[str, Any]:
    """Simulates and scores every run; returns metric arrays, one row a run.

    Runs go to Rust ``chunk`` at a time (each chunk on all cores without the
    GIL) so that a progress bar can move; results are the same for any
    chunk size. The settling band is ``max(settle_frac·peak, settle_floor)``
    of each error signal. Without tqdm (the ``experiments`` extra) there is
    no bar, and nothing else changes. ``duration/dt`` may give at most
    :data:`ddmr._args.MAX_STEPS` steps (a ``ValueError`` beyond); scratch
    memory that does not fit is a ``MemoryError``; Ctrl-C stops the batch
    with a ``KeyboardInterrupt``.
    """
    check_runs(runs)
    duration, dt, steps = step_count(duration, dt)
    settle_frac, settle_floor = settle_band(settle_frac, settle_floor)
    d = dtype_name(dtype)
    progress = flag("progress", progress)
    if isinstance(chunk, bool) or not isinstance(chunk, numbers.Integral) or chunk < 1:
        raise ValueError(f"chunk must be an int >= 1, got {chunk!r}")
    bar = None
    if progress and extras.installed("tqdm"):
        from tqdm import tqdm

        # A bar that moves: at least BAR_STEPS updates, however few the runs
        # (each chunk costs one call's dispatch, some µs); it stays when
        # done, saying how many runs took how long.
        chunk = min(chunk, max(1, -(-len(runs) // BAR_STEPS)))
        bar = tqdm(total=len(runs), unit="run")
    parts = []
    for start in range(0, len(runs), chunk):
        part = _specs(runs[start : start + chunk], start)
        parts.append(_core.simulate_batch(part, steps + 1, dt, d, settle_frac, settle_floor))
        if bar is not None:
            bar.update(len(part))
    if bar is not None:
        bar.close()
    out: dict[str, Any] = {}
    for name in (*METRIC_NAMES, "error"):
        cols = [p[name] for p in parts]
        out[name] = [e for c in cols for e in c] if name == "error" else np.concatenate(cols)
    return out


def run_starts(
    template: Run,
    starts: object,
    duration: float,
    dt: float = _core.DEFAULT_TS,
    dtype: object = np.float64,
    settle_frac: float = 0.02,
    settle_floor: float = 1e-9,
) -> dict[str, Any]:
    """:func:`run_batch` of one run ``template`` from each row of ``starts``.

    ``starts`` is an ``(N, 3)`` array of finite start poses (x, y, θ); the
    template's own ``q0`` is not used. The result is :func:`run_batch`'s for
    ``[dataclasses.replace(template, q0=tuple(s)) for s in starts]``, bit for
    bit, at a fraction of its per-run cost: the template is converted once,
    no ``Run`` or ``RunSpec`` is made per start, and the whole batch is one
    call into the core, one parallel region on all cores (no chunks, so no
    progress bar): :func:`ddmr.simulate_batch`'s, which takes the set-up as
    arguments and can keep the poses. Raises ``ValueError`` naming ``starts`` for another shape,
    no rows, or a NaN or infinite element.
    """
    check_runs([template])
    a = start_rows(starts)
    duration, dt, steps = step_count(duration, dt)
    settle_frac, settle_floor = settle_band(settle_frac, settle_floor)
    d = dtype_name(dtype)
    t = _core.simulate_starts(template.spec(), a, steps + 1, dt, d, settle_frac, settle_floor)
    # run_batch's columns in run_batch's order (a CSV of either reads alike).
    return {name: t[name] for name in (*METRIC_NAMES, "error")}


def row(table: dict[str, Any], i: int) -> Metrics:
    """Row ``i`` of a :func:`run_batch` result as :class:`ddmr.metrics.Metrics`."""
    return Metrics.from_row(table, i)
