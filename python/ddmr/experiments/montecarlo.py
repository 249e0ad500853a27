"""Monte-Carlo sweeps: seeded draws of a robot's uncertainties, scored in batches.

Run ``j`` of a sweep over ``G`` gain points is draw ``j // G`` scored with
gain point ``j % G``: every gain point meets the same draws (common random
numbers), which is what makes gain points comparable with few draws.

Draw ``i`` comes from its own stream, ``PCG64(SeedSequence(seed,
spawn_key=(i,)))`` — the ``i``-th child that ``SeedSequence(seed).spawn``
would give, built directly so that no task has to spawn the ones before
it. A run therefore depends on ``(seed, i)`` alone: not on the chunking,
the worker it ran on or how many runs the sweep holds, so the first ``k``
runs of a sweep of ``N`` are a sweep of ``k``.

What is drawn is what the batch scorer can simulate: the plant's wheel
radius and separation (Gaussian relative errors of the controller's model), the
start pose (Gaussian offsets), and encoder noise (a seed per run for the
scorer's own Gaussian counts). Drive dynamics (current and velocity loops,
ramps) are not in the batch scorer, so they are not drawn here.
"""

from __future__ import annotations

import contextlib
import csv
import math
import os
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ddmr import _core, outputs
from ddmr._args import real, step_count
from ddmr._core import Gains, Robot, Trajectory
from ddmr.batch import run_checked, start_rows
from ddmr.experiments import extras
from ddmr.experiments.batch import Encoders, Run

__all__ = [
    "MAX_RUNS",
    "Spreads",
    "Sweep",
    "build_runs",
    "draw",
    "score",
    "summary",
    "sweep",
    "write",
]

#: Most runs (draws × gain points) in one sweep: its result table, about
#: 250 bytes a run, must fit in the memory of the machine that gathers it.
MAX_RUNS = 10_000_000

#: The largest relative σ of the wheel radius and separation. The plant's
#: radius is ``r·(1 + σ·z)``: at σ = 0.1 it would take a draw of z < −10
#: (probability 8e-24) to make it non-positive.
MAX_SCALE_SIGMA = 0.1

#: Columns of the draws, in the order each stream yields them.
DRAW_NAMES = ("radius_scale", "separation_scale", "dx0", "dy0", "dtheta0", "encoder_seed")


@dataclass(frozen=True)
class Spreads:
    """The uncertainty of each run; zero (or None) leaves a quantity nominal.

    ``radius_error`` and ``separation_error`` are relative standard
    deviations: the plant's wheel radius is ``r·(1 + σ·z)`` with
    ``z ~ N(0, 1)``, its separation likewise with its own ``z``. (Not
    log-normal: NumPy picks an ``exp`` kernel by CPU, and nothing promises
    the same last bits from each; ``1 + σ·z`` is IEEE arithmetic, the same
    bits on every worker of a mixed cluster.) ``offset_position`` (m) and
    ``offset_heading`` (rad) are the σ of Gaussian offsets of the start
    pose's x, y and θ.
    ``encoder_cpr`` closes the loop through encoders of that many counts a
    turn (None: the true pose), with Gaussian noise of σ ``encoder_noise``
    counts a reading.
    """

    radius_error: float = field(
        default=0.0, metadata={"help": "relative σ of the wheel radius", "metavar": "σ"}
    )
    separation_error: float = field(
        default=0.0, metadata={"help": "relative σ of the wheel separation", "metavar": "σ"}
    )
    offset_position: float = field(
        default=0.0, metadata={"help": "σ of the start's x and y, m", "metavar": "M"}
    )
    offset_heading: float = field(
        default=0.0, metadata={"help": "σ of the start's θ, rad", "metavar": "RAD"}
    )
    encoder_cpr: float | None = field(
        default=None,
        metadata={
            "help": "feedback through encoders of this many counts a turn",
            "default_help": "the true pose",
            "metavar": "C",
        },
    )
    encoder_noise: float = field(
        default=0.0, metadata={"help": "σ of each encoder reading, counts", "metavar": "COUNTS"}
    )

    def __post_init__(self) -> None:
        for name in ("radius_error", "separation_error"):
            v = real(name, getattr(self, name))
            if not 0 <= v <= MAX_SCALE_SIGMA:
                raise ValueError(f"{name} must be in [0, {MAX_SCALE_SIGMA}], got {v!r}")
        units = (("offset_position", "m"), ("offset_heading", "rad"), ("encoder_noise", "counts"))
        for name, unit in units:
            v = real(name, getattr(self, name))
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be finite and >= 0 {unit}, got {v!r}")
        if self.encoder_cpr is None:
            if self.encoder_noise:
                raise ValueError("encoder_noise needs encoder_cpr (encoders to be noisy)")
        else:
            cpr = real("encoder_cpr", self.encoder_cpr)
            if not (math.isfinite(cpr) and cpr >= 1):
                raise ValueError(f"encoder_cpr must be finite and >= 1, got {cpr!r}")


@dataclass(frozen=True)
class Sweep:
    """A Monte-Carlo sweep: the nominal setup, its gain points, spreads and seed.

    It pickles as plain numbers (the core's objects do not pickle), so a
    Dask worker rebuilds it from a few hundred bytes and draws its own runs.
    """

    trajectory: Trajectory
    gains: tuple[Gains, ...]
    robot: Robot
    q0: tuple[float, float, float]
    spreads: Spreads
    seed: int
    draws: int
    duration: float
    dt: float = _core.DEFAULT_TS

    def __post_init__(self) -> None:
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed must be an int >= 0, got {self.seed!r}")
        if isinstance(self.draws, bool) or not isinstance(self.draws, int) or self.draws < 1:
            raise ValueError(f"draws must be an int >= 1, got {self.draws!r}")
        if not self.gains or not all(isinstance(g, Gains) for g in self.gains):
            raise ValueError("gains must hold at least one ddmr.Gains")
        if self.runs > MAX_RUNS:
            raise ValueError(
                f"a Monte-Carlo sweep must hold at most {MAX_RUNS} runs (draws × gain points), "
                f"got {self.draws} × {len(self.gains)} = {self.runs}"
            )

    @property
    def runs(self) -> int:
        return self.draws * len(self.gains)

    def __reduce__(self) -> tuple[Callable[..., Sweep], tuple[Any, ...]]:
        t = self.trajectory
        r = self.robot
        return (
            _rebuild,
            (
                (t.kind, t.params),
                tuple((g.kind, g.params) for g in self.gains),
                (r.wheel_radius, r.half_track, r.max_wheel_speed),
                self.q0,
                self.spreads,
                self.seed,
                self.draws,
                self.duration,
                self.dt,
            ),
        )


def _rebuild(
    trajectory: tuple[str, dict[str, Any]],
    gains: tuple[tuple[str, dict[str, float]], ...],
    robot: tuple[float, float, float | None],
    q0: tuple[float, float, float],
    spreads: Spreads,
    seed: int,
    draws: int,
    duration: float,
    dt: float,
) -> Sweep:
    kind, params = trajectory
    traj = _core.sampled_path(**params) if kind == "sampled" else Trajectory.make(kind, **params)
    laws = tuple(Gains.make(k, **p) for k, p in gains)
    return Sweep(traj, laws, Robot(*robot), q0, spreads, seed, draws, duration, dt)


def stream(seed: int, i: int) -> np.random.Generator:
    """Draw ``i``'s generator: ``SeedSequence(seed).spawn(i + 1)[i]``, without the spawning."""
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(i,))))


def draw(seed: int, start: int, stop: int, spreads: Spreads) -> dict[str, np.ndarray]:
    """The draws ``start .. stop-1``: scales, start-pose offsets and encoder seeds.

    Every stream yields the same six numbers in the same order whatever the
    spreads (five standard normals, then a 64-bit seed), so turning one
    spread on leaves the others' draws as they were.
    """
    n = stop - start
    z = np.empty((n, 5))
    seeds = np.empty(n, dtype=np.uint64)
    for k in range(n):
        g = stream(seed, start + k)
        z[k] = g.standard_normal(5)
        seeds[k] = g.integers(0, 2**64, dtype=np.uint64)
    s = spreads
    return {
        "radius_scale": 1.0 + s.radius_error * z[:, 0],
        "separation_scale": 1.0 + s.separation_error * z[:, 1],
        "dx0": s.offset_position * z[:, 2],
        "dy0": s.offset_position * z[:, 3],
        "dtheta0": s.offset_heading * z[:, 4],
        "encoder_seed": seeds,
    }


def build_runs(
    sw: Sweep, d: dict[str, np.ndarray], first_draw: int, start: int, stop: int
) -> list[Run]:
    """Runs ``start .. stop-1`` from the draws ``d`` (whose first row is draw ``first_draw``)."""
    g_count = len(sw.gains)
    r = sw.robot
    enc = sw.spreads.encoder_cpr
    x0, y0, th0 = sw.q0
    out = []
    for j in range(start, stop):
        k, g = j // g_count - first_draw, j % g_count
        plant = Robot(
            r.wheel_radius * float(d["radius_scale"][k]),
            r.half_track * float(d["separation_scale"][k]),
            r.max_wheel_speed,
        )
        q0 = (x0 + float(d["dx0"][k]), y0 + float(d["dy0"][k]), th0 + float(d["dtheta0"][k]))
        e = None
        if enc is not None:
            e = Encoders(float(enc), float(sw.spreads.encoder_noise), int(d["encoder_seed"][k]))
        out.append(Run(sw.trajectory, sw.gains[g], r, q0, plant, e))
    return out


def score_batch(
    sw: Sweep, d: dict[str, np.ndarray], first_draw: int, start: int, stop: int
) -> dict[str, Any]:
    """:func:`run_batch` of :func:`build_runs`'s runs, bit for bit, through
    :func:`ddmr.simulate_batch`'s path: one call a gain point.

    The runs of a gain point share the trajectory, the law and the nominal
    robot; what a draw changes (the start, the plant's wheel radius and
    half track, the encoder noise seed) goes in as arrays, so that no
    ``Run`` is built a draw and each call is one parallel region. The
    starts and the plant's sizes are the same IEEE products and sums as
    :func:`build_runs`', so the table has its bits.
    """
    g_count = len(sw.gains)
    j = np.arange(start, stop)
    k, g = j // g_count - first_draw, j % g_count
    x0, y0, th0 = sw.q0
    starts = np.column_stack((x0 + d["dx0"][k], y0 + d["dy0"][k], th0 + d["dtheta0"][k]))
    starts = start_rows(starts)
    r = sw.robot
    sizes = np.column_stack(
        (r.wheel_radius * d["radius_scale"][k], r.half_track * d["separation_scale"][k])
    )
    _, dt, steps = step_count(sw.duration, sw.dt)
    cpr = sw.spreads.encoder_cpr
    encoder = None if cpr is None else (float(cpr), float(sw.spreads.encoder_noise))
    seeds = d["encoder_seed"][k]
    out: dict[str, Any] = {}
    errors: list[str | None] = [None] * len(j)
    for gi in range(g_count):
        rows = np.flatnonzero(g == gi)
        if rows.size == 0:
            continue
        part = run_checked(
            starts[rows],
            sw.trajectory,
            sw.gains[gi],
            r,
            r,
            steps,
            dt,
            "float64",
            plants=np.ascontiguousarray(sizes[rows]),
            encoder=encoder,
            encoder_seeds=None if encoder is None else np.ascontiguousarray(seeds[rows]),
        )
        for i, e in zip(rows, part.error):
            errors[i] = e
        for name, col in part.metrics.items():
            if name not in out:
                out[name] = np.empty((len(j), *col.shape[1:]), dtype=col.dtype)
            out[name][rows] = col
    out["error"] = errors
    return out


def score(sw: Sweep, start: int, stop: int) -> dict[str, Any]:
    """Runs ``start .. stop-1`` of ``sw``, drawn from the seed and scored in one batch.

    A Dask task is this call: it needs the sweep (a few hundred bytes) and
    two integers, and returns the runs' rows: ``run``, ``gain`` (the gain
    point's index), the draws and every metric.
    """
    g_count = len(sw.gains)
    first, last = start // g_count, (stop - 1) // g_count + 1
    d = draw(sw.seed, first, last, sw.spreads)
    table = score_batch(sw, d, first, start, stop)
    j = np.arange(start, stop)
    out: dict[str, Any] = {"run": j, "gain": j % g_count}
    out.update({k: v[j // g_count - first] for k, v in d.items()})
    out.update(table)
    return out


def concat(parts: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Row blocks of :func:`score`, in order, as one table."""
    out: dict[str, Any] = {}
    for k in parts[0]:
        if k == "error":
            out[k] = [e for p in parts for e in p[k]]
        else:
            out[k] = np.concatenate([p[k] for p in parts])
    return out


def blocks(runs: int, chunk: int) -> list[tuple[int, int]]:
    """``[start, stop)`` of each batch of at most ``chunk`` runs."""
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise ValueError(f"chunk must be an int >= 1, got {chunk!r}")
    return [(a, min(a + chunk, runs)) for a in range(0, runs, chunk)]


#: How a sweep's batches run: ``mapper(sweep, blocks)`` returns the blocks'
#: tables in the order of ``blocks`` (``ddmr.experiments.cluster`` gives one
#: on Dask).
Mapper = Callable[[Sweep, Sequence[tuple[int, int]]], list[dict[str, Any]]]


def local(progress: bool = False) -> Mapper:
    """Each batch in this process, one after another (each on every core)."""

    def run(sw: Sweep, parts: Sequence[tuple[int, int]]) -> list[dict[str, Any]]:
        with bar(sw.runs, progress) as b_:
            out = []
            for a, b in parts:
                out.append(score(sw, a, b))
                b_.update(b - a)
        return out

    return run


def sweep(sw: Sweep, chunk: int = 10_000, mapper: Mapper | None = None) -> dict[str, Any]:
    """Every run of ``sw`` in run order: one row a run (see :func:`score`)."""
    parts = blocks(sw.runs, chunk)
    return concat((mapper or local())(sw, parts))


#: The metrics :func:`summary` gives percentiles of.
SUMMARY_METRICS = ("final_position", "rms_position", "max_position", "final_heading", "rms_heading")
PERCENTILES = (50, 95, 99)


def fail_threshold(fail_above: object) -> float:
    """``fail_above``, checked: a distance in metres, finite and > 0."""
    v = real("fail_above", fail_above)
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"fail_above must be finite and > 0 m, got {v!r}")
    return v


def summary(table: dict[str, Any], gains: int, fail_above: float) -> list[dict[str, Any]]:
    """Per gain point: failures and the mean, percentiles and max of each metric.

    A run fails when the scorer refused it or its final position error is
    not within ``fail_above`` metres (NaN included); the statistics are over
    the runs that did not fail to finish (NaN rows left out), so one refused
    run does not turn every figure into NaN.
    """
    fail_above = fail_threshold(fail_above)
    refused = np.array([e is not None for e in table["error"]], dtype=bool)
    out = []
    for g in range(gains):
        rows = table["gain"] == g
        final = table["final_position"][rows]
        fails = refused[rows] | ~(final <= fail_above)
        s: dict[str, Any] = {"runs": int(rows.sum()), "failures": int(fails.sum())}
        s["failure_rate"] = s["failures"] / s["runs"]
        ok = rows & ~refused
        for m in SUMMARY_METRICS:
            v = table[m][ok]
            v = v[~np.isnan(v)]
            if not v.size:
                v = np.array([math.nan])
            s[m] = {"mean": float(v.mean())}
            qs = np.percentile(v, PERCENTILES)
            s[m].update((f"p{p}", float(q)) for p, q in zip(PERCENTILES, qs))
            s[m]["max"] = float(v.max())
        out.append(s)
    return out


def columns(table: dict[str, Any]) -> dict[str, np.ndarray]:
    """The table as flat named columns (3-vectors split into ``_x, _y, _θ``-like ``_1 .. _3``)."""
    out: dict[str, np.ndarray] = {}
    for k, v in table.items():
        if k == "error":
            out[k] = np.array(["" if e is None else e for e in v])
        elif np.ndim(v) == 2:
            for c in range(v.shape[1]):
                out[f"{k}_{c + 1}"] = v[:, c]
        else:
            out[k] = v
    return out


def write(path: str | os.PathLike[str], table: dict[str, Any]) -> None:
    """Every run's row to ``.csv`` (floats as ``repr``: they read back exactly) or ``.npz``."""
    path = Path(path)
    cols = columns(table)
    if path.suffix == ".npz":
        arrays: dict[str, Any] = cols
        # Under a temporary name until complete: an interrupted or full-disk
        # write leaves no file that np.load would fail on (ddmr.outputs).
        with outputs.replacing(path) as tmp:
            np.savez_compressed(tmp, **arrays)
        return
    if path.suffix != ".csv":
        raise ValueError(f"output must end in .csv or .npz, got {str(path)!r}")
    names = list(cols)
    with outputs.writing(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(names)
        w.writerows(zip(*(cols[n].tolist() for n in names)))


@contextlib.contextmanager
def bar(total: int, progress: bool) -> Iterator[Any]:
    """A tqdm bar of ``total`` runs, or one that shows nothing (no tqdm, or not asked for)."""
    if progress and extras.installed("tqdm"):
        from tqdm import tqdm

        with tqdm(total=total, unit="run", leave=False) as b:
            yield b
    else:
        yield _NoBar()


class _NoBar:
    def update(self, n: int) -> None:
        pass
