"""Many closed-loop runs of one set-up at once: :func:`simulate_batch`.

The set-up (trajectory, law, robot, plant, duration, dt) is checked and
converted once; only the start pose changes from run to run, so a batch is
an ``(N, 3)`` array of starts and one call into the core, which scores the
runs in one parallel region on a thread pool that outlives the call.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ddmr import _core
from ddmr._args import dtype_name, flag, radians, step_count
from ddmr._core import Gains, Law, Robot, Trajectory
from ddmr._typing import DTypeName, FloatArray
from ddmr.metrics import METRIC_NAMES, Metrics, settle_band
from ddmr.simulation import check_kinds

__all__ = ["BatchResult", "run_checked", "simulate_batch", "start_rows"]


@dataclass(frozen=True)
class BatchResult:
    """N runs that differ only in their start pose; row ``i`` is run ``i``.

    A run the core stopped (a step it refused) has NaN in its rows from
    there on and its reason in ``error``; the others have ``None`` there.
    """

    final_pose: FloatArray  #: (N, 3) pose (x, y, θ) at the last sample, ``q[:, -1]``
    final_error: FloatArray  #: (N, 3) tracking error (e1, e2, e3) at the last sample
    metrics: dict[str, FloatArray]  #: :data:`ddmr.metrics.METRIC_NAMES` → (N,) or (N, 3)
    error: list[str | None]  #: why run i stopped early, or None
    t: FloatArray  #: (steps+1,) sample times, s, as ``ddmr.simulate``'s ``t``
    q: FloatArray | None = None  #: (N, steps+1, 3) every pose, with ``poses=True``
    dt: float = _core.DEFAULT_TS

    def __len__(self) -> int:
        return len(self.final_pose)

    def row(self, i: int) -> Metrics:
        """Run ``i``'s figures of merit as one :class:`ddmr.metrics.Metrics`."""
        return Metrics.from_row(self.metrics, i)


def start_rows(starts: object) -> np.ndarray:
    """``starts`` as a C-ordered (N, 3) float64 array of finite rows, N >= 1.

    A ValueError names ``starts`` (and the first bad row) otherwise.
    """
    try:
        a = None if isinstance(starts, (str, bytes)) else np.asarray(starts)
    except (TypeError, ValueError):  # ragged rows
        a = None
    # Numbers only: NumPy would read "1.5" as 1.5.
    a = a.astype(np.float64) if a is not None and a.dtype.kind in "iuf" else None
    if a is None or a.ndim != 2 or a.shape[1] != 3 or a.shape[0] < 1:
        got = f"shape {a.shape}" if a is not None else type(starts).__name__
        raise ValueError(f"starts must be an (N, 3) array of numbers with N >= 1, got {got}")
    bad = ~np.isfinite(a).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"starts[{i}] must be finite, got {a[i].tolist()}")
    return np.ascontiguousarray(a)


def worker_count(workers: object, runs: int) -> int | None:
    """``workers`` checked (None, or an int >= 1), at most one a run."""
    if workers is None:
        return None
    if isinstance(workers, bool) or not isinstance(workers, numbers.Integral):
        raise TypeError(f"workers must be an int >= 1 or None, got {type(workers).__name__}")
    if workers < 1:
        raise ValueError(f"workers must be an int >= 1 or None, got {workers!r}")
    return min(int(workers), runs)


def simulate_batch(
    starts: Sequence[Sequence[float]] | np.ndarray,
    trajectory: Trajectory,
    law: Gains | Law,
    robot: Robot | None = None,
    duration: float = 10.0,
    dt: float = _core.DEFAULT_TS,
    *,
    plant: Robot | None = None,
    dtype: object = np.float64,
    poses: bool = False,
    workers: int | None = None,
    settle_frac: float = 0.02,
    settle_floor: float = 1e-9,
) -> BatchResult:
    """:func:`ddmr.simulate` from each row of ``starts``, all in one call.

    Run ``i`` is ``ddmr.simulate(trajectory, law, robot, tuple(starts[i]),
    duration, dt, plant=plant, dtype=dtype)``, bit for bit: its last pose
    and error, its metrics (:func:`ddmr.metrics.metrics` of that run) and,
    with ``poses=True``, its ``q``. The arguments are checked once for the
    whole batch, not once a run, and the runs are simulated in Rust on all
    cores with the GIL released once; Ctrl-C stops the batch with a
    ``KeyboardInterrupt``.

    Args:
        starts: ``(N, 3)`` array of start poses (x, y, θ) in m, m, rad.
        trajectory, law, robot, duration, dt, plant, dtype: as for
            :func:`ddmr.simulate`.
        poses: also keep every run's poses, ``q`` of shape
            ``(N, steps+1, 3)`` (24 bytes a run and sample in float64).
        workers: at most this many threads score the batch (default: all
            of the pool's, one a core, or ``RAYON_NUM_THREADS``); any
            number gives the same bits.
        settle_frac, settle_floor: the settling band,
            ``max(settle_frac·peak, settle_floor)`` of each error signal.

    Raises:
        TypeError, ValueError: an argument is of the wrong kind or out of
            range (the message starts with its name, and for ``starts``
            with the first bad row).
        MemoryError: the poses or scratch memory do not fit.
        KeyboardInterrupt: Ctrl-C (or another signal whose handler raised).

    Example::

        >>> import numpy as np, ddmr
        >>> starts = np.array([[0.0, 0.0, 0.0], [0.0, -0.1, 0.2]])
        >>> res = ddmr.simulate_batch(
        ...     starts, ddmr.trajectories.line(0.1), ddmr.Gains.pole_placement(0.6, 2.0),
        ...     duration=20.0, poses=True)
        >>> res.q.shape
        (2, 2001, 3)
        >>> bool(np.all(res.metrics["final_position"] < 1e-3))
        True
        >>> one = ddmr.simulate(ddmr.trajectories.line(0.1), ddmr.Gains.pole_placement(0.6, 2.0),
        ...                     q0=(0.0, -0.1, 0.2), duration=20.0)
        >>> bool(np.array_equal(res.q[1], one.q))
        True
    """
    check_kinds(trajectory=trajectory, law=law, robot=robot, plant=plant)
    robot = Robot.turtlebot3_burger() if robot is None else robot
    a = start_rows(starts)
    wound = np.abs(a[:, 2]) > 2 * math.pi
    if wound.any():
        i = int(np.flatnonzero(wound)[0])
        radians(f"starts[{i}, 2] (heading)", float(a[i, 2]))
    duration, dt, steps = step_count(duration, dt)
    d = dtype_name(dtype)
    poses = flag("poses", poses)
    n_workers = worker_count(workers, len(a))
    settle_frac, settle_floor = settle_band(settle_frac, settle_floor)
    return run_checked(
        a, trajectory, law, robot, plant, steps, dt, d, poses, n_workers, settle_frac, settle_floor
    )


def run_checked(
    starts: np.ndarray,
    trajectory: Trajectory,
    law: Gains | Law,
    robot: Robot,
    plant: Robot | None,
    steps: int,
    dt: float,
    dtype: DTypeName,
    poses: bool = False,
    workers: int | None = None,
    settle_frac: float = 0.02,
    settle_floor: float = 1e-9,
    *,
    plants: np.ndarray | None = None,
    encoder: tuple[float, float] | None = None,
    encoder_seeds: np.ndarray | None = None,
) -> BatchResult:
    """:func:`simulate_batch` of arguments it has already checked (``starts``
    from :func:`start_rows`, ``steps`` from ``step_count``, ``dtype`` a
    name), without its warning on wound headings: for callers that checked
    their set-up once for many batches (a Monte-Carlo sweep's chunks).

    What a Monte-Carlo draw changes comes as arrays, one row a run:
    ``plants`` (N, 2), each run's plant wheel radius and half track (the
    wheel limit of ``plant``); ``encoder`` (counts a turn, noise in counts)
    closes every loop through encoders, with ``encoder_seeds`` (N,) uint64
    their noise seeds. Each is converted and checked in the binding (a
    ``ValueError`` naming it and the row).
    """
    if encoder is None:
        template = _core.RunSpec(trajectory, law, robot, (0.0, 0.0, 0.0), plant)
    else:
        cpr, noise = encoder
        template = _core.RunSpec(
            trajectory,
            law,
            robot,
            (0.0, 0.0, 0.0),
            plant,
            encoder_cpr=cpr,
            encoder_noise_counts=noise,
        )
    out: dict[str, Any] = _core.simulate_starts(
        template,
        starts,
        steps + 1,
        dt,
        dtype,
        settle_frac,
        settle_floor,
        poses,
        workers,
        plants,
        encoder_seeds,
    )
    # Controller::time_of: the f64 clock k·dt, rounded to the run's dtype.
    t = (np.arange(steps + 1, dtype=np.float64) * dt).astype(dtype)
    return BatchResult(
        final_pose=out["final_pose"],
        final_error=out["final_error"],
        metrics={name: out[name] for name in METRIC_NAMES},
        error=list(out["error"]),
        t=t,
        q=out.get("q"),
        dt=dt,
    )
