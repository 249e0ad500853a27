"""Closed-loop simulation: the Rust core's controller driving an RK4 unicycle.

The whole loop runs in Rust with the GIL released; Python checks the
arguments, the binding fills a :class:`SimResult` (or raises
:class:`~ddmr.errors.SimulationError` with the part that was run).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ddmr import _core
from ddmr._args import MAX_STEPS, dtype_name, finite_tuple, radians, real, step_count
from ddmr._core import Gains, Law, Robot, Trajectory
from ddmr._typing import FloatArray
from ddmr.errors import SimulationError

if TYPE_CHECKING:  # only for annotations: metrics.py imports this module
    from ddmr.metrics import Metrics

__all__ = ["MAX_SAMPLES", "MAX_STEPS", "SimResult", "SimulationError", "WheelArrays", "simulate"]

#: Upper bound on samples in one run: :data:`ddmr._args.MAX_STEPS` steps and
#: the sample after the last one.
MAX_SAMPLES = MAX_STEPS + 1


class WheelArrays(NamedTuple):
    """A wheel pair of arrays, right wheel first (the column order of ``wheel``)."""

    right: FloatArray
    left: FloatArray


@dataclass(frozen=True)
class SimResult:
    """One closed-loop run, sampled at ``t_k = k·dt``, ``k = 0 … n``.

    Row ``k`` of every array belongs to ``t[k]``: the pose ``q`` there, the
    reference, the error, and the command decided there and held over
    ``[t[k], t[k+1])``.
    """

    t: FloatArray  #: (n+1,) time, s
    q: FloatArray  #: (n+1, 3) pose (x, y, θ); θ not wrapped
    q_ref: FloatArray  #: (n+1, 3) reference pose
    u_ref: FloatArray  #: (n+1, 2) reference speeds (v_r, ω_r)
    e: FloatArray  #: (n+1, 3) tracking error (e1, e2, e3), eq. (10)
    u_cmd: FloatArray  #: (n+1, 2) the law's (v, ω) demand, before saturation
    wheel: FloatArray  #: (n+1, 2) wheel commands, right first (θ̇_R, θ̇_L), rad/s, after saturation
    u: FloatArray  #: (n+1, 2) body speeds (v, ω) the plant's wheels produce
    saturated: FloatArray  #: (n+1,) whether the wheel limit scaled the command
    dt: float = field(default=0.01)

    @property
    def position_error(self) -> FloatArray:
        """Distance to the reference, ``sqrt(e1² + e2²)`` (m), in float64.

        Written as the core's metrics write it (not ``hypot``), so that
        ``max(position_error)`` equals ``metrics().max_position`` exactly.
        """
        e = self.e.astype(np.float64)
        return np.sqrt(e[:, 0] * e[:, 0] + e[:, 1] * e[:, 1])

    @property
    def wheels(self) -> WheelArrays:
        """The wheel commands by name: ``.right`` and ``.left`` (rad/s), views of ``wheel``."""
        return WheelArrays(self.wheel[:, 0], self.wheel[:, 1])

    @property
    def time_saturated(self) -> float:
        """Time during which the wheel-speed limit was active (s).

        Sample k's command is held over ``[t[k], t[k+1])``; the last sample's
        command is never applied within the run, so it does not count.
        """
        return float(np.count_nonzero(self.saturated[:-1])) * self.dt

    @property
    def final_error(self) -> FloatArray:
        """The tracking error at the last sample."""
        return self.e[-1, :]

    def __len__(self) -> int:
        return len(self.t)

    def metrics(self, settle_frac: float = 0.02) -> Metrics:
        """Figures of merit of this run (:func:`ddmr.metrics.metrics`)."""
        from ddmr.metrics import metrics

        return metrics(self, settle_frac=settle_frac)


def check_kinds(
    *,
    trajectory: object,
    law: object,
    robot: object = None,
    plant: object = None,
    prefix: str = "",
) -> None:
    """TypeError naming the first argument that is not the ddmr class it must be."""
    if not isinstance(trajectory, Trajectory):
        raise TypeError(
            f"{prefix}trajectory must be a ddmr.Trajectory, got {type(trajectory).__name__}"
        )
    if not isinstance(law, (Gains, Law)):
        raise TypeError(f"{prefix}law must be a ddmr.Gains or a ddmr.Law, got {type(law).__name__}")
    for name, r in (("robot", robot), ("plant", plant)):
        if r is not None and not isinstance(r, Robot):
            raise TypeError(f"{prefix}{name} must be a ddmr.Robot or None, got {type(r).__name__}")


def _finite_float(v: object) -> bool:
    return type(v) is float and v - v == 0.0  # NaN and ±inf give NaN


def check_runs(runs: object) -> None:
    """The runs of a batch, field by field; errors name ``runs[i].field``."""
    if isinstance(runs, (str, bytes)) or not isinstance(runs, Sequence):
        raise TypeError(f"runs must be a sequence of Run, got {type(runs).__name__}")
    if not runs:
        raise ValueError("runs must hold at least one Run")
    fields = ("trajectory", "law", "robot", "plant", "q0", "encoders", "spec")
    for i, r in enumerate(runs):
        at = f"runs[{i}]"
        if not all(hasattr(r, f) for f in fields):
            raise TypeError(f"{at} must be a ddmr.experiments.batch.Run, got {type(r).__name__}")
        check_kinds(trajectory=r.trajectory, law=r.law, plant=r.plant, prefix=f"{at}.")
        if not isinstance(r.robot, Robot):
            raise TypeError(f"{at}.robot must be a ddmr.Robot, got {type(r.robot).__name__}")
        q0 = r.q0
        # The common case without finite_tuple's general (and slow, some µs a
        # run) conversion; anything else gets it, and its message.
        if not (type(q0) is tuple and len(q0) == 3 and all(_finite_float(v) for v in q0)):
            finite_tuple(f"{at}.q0", q0, 3)
        enc = r.encoders
        if enc is None:
            continue
        # Types here; ranges (cpr >= 1, noise >= 0) the binding checks.
        real(f"{at}.encoders.cpr", enc.cpr)
        real(f"{at}.encoders.noise_counts", enc.noise_counts)
        seed = enc.seed
        if isinstance(seed, bool) or not isinstance(seed, numbers.Integral):
            raise TypeError(f"{at}.encoders.seed must be an int, got {type(seed).__name__}")
        if not 0 <= int(seed) < 2**64:
            raise ValueError(f"{at}.encoders.seed must be in [0, 2**64), got {seed!r}")


def simulate(
    trajectory: Trajectory,
    law: Gains | Law,
    robot: Robot | None = None,
    q0: Sequence[float] = (0.0, 0.0, 0.0),
    duration: float = 10.0,
    dt: float = _core.DEFAULT_TS,
    *,
    plant: Robot | None = None,
    dtype: object = np.float64,
) -> SimResult:
    """Simulates the closed loop from ``q0`` for ``duration`` seconds.

    Args:
        trajectory: the reference, from :mod:`ddmr.trajectories`.
        law: the paper's law with these :class:`ddmr.Gains`, or any
            :class:`ddmr.Law` (see :mod:`ddmr.controllers`).
        robot: the robot the controller assumes; TurtleBot3 Burger by default.
        q0: initial pose (x, y, θ) in m, m, rad (a UserWarning if |θ| > 2π:
            degrees by mistake?).
        duration: simulated time (s); the run has ``round(duration/dt)``
            steps and one more sample at the end.
        dt: control period and RK4 step (s), the firmware's Ts.
        plant: the robot the wheels really belong to, if it differs from
            ``robot`` (e.g. a wheel-radius mismatch).
        dtype: ``np.float64`` or ``np.float32`` (the microcontroller's type).

    Raises:
        TypeError, ValueError: an argument is of the wrong kind or out of
            range (the message starts with its name); ``duration/dt`` may
            give at most :data:`MAX_STEPS` steps.
        MemoryError: the run's arrays do not fit in memory.
        SimulationError: the core refused a step; ``.result`` keeps the
            samples recorded before it.
        KeyboardInterrupt: Ctrl-C (or another signal whose handler raised)
            stopped the run; the exception's ``.result`` is a
            :class:`SimResult` of the samples recorded before it. It stays a
            ``KeyboardInterrupt``, not a ``SimulationError``, so that
            ``except ValueError`` cannot swallow a user's Ctrl-C.
    """
    check_kinds(trajectory=trajectory, law=law, robot=robot, plant=plant)
    robot = Robot.turtlebot3_burger() if robot is None else robot
    duration, dt, steps = step_count(duration, dt)
    # A tuple of three finite floats, the common case, without finite_tuple's
    # general conversion (some µs, a fifth of a short run's call); anything
    # else gets it, and its message.
    if not (type(q0) is tuple and len(q0) == 3 and all(_finite_float(v) for v in q0)):
        q0 = finite_tuple("q0", q0, 3)
    if abs(q0[2]) > 2 * math.pi:
        radians("q0[2] (heading)", q0[2])
    d = dtype_name(dtype)
    # The binding raises SimulationError (and sets a KeyboardInterrupt's
    # .result) itself, with the samples recorded before the stop.
    return _core.simulate(trajectory, law, robot, q0, steps + 1, dt, d, plant)
