"""The closed loop, mirroring ``sim::Simulation::step``: ``ddmr.simulate`` in NumPy.

At step k: t_k = k·Ts in float64 with Ts exactly as given (a product, as
``Controller::clock``; the record's t is that rounded once to the dtype),
the reference sampled from that clock (``Trajectory::sample_clock``), the command
decided at (t_k, q_k), the plant's body speeds from the wheel commands
through the plant's own robot, and q_{k+1} = RK4(q_k, u_k, Ts).

The reference and the linear law's gains depend on t alone, so they are
sampled for all steps at once on the time grid; the state is stepped one
period at a time. The runs of one dtype and one kind of law step as one set
of ``(B,)`` arrays: every operation is elementwise, so each run's bits are
those it has alone.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ddmr import _args
from ddmr._typing import BoolArray, FloatArray, Values
from ddmr.errors import SimulationError
from ddmr.reference import controller, integrate, kinematics, ltv, trajectory
from ddmr.reference import gains as gains_mod
from ddmr.reference import math as rmath
from ddmr.reference.params import (
    BURGER,
    GainParams,
    LawParams,
    RobotParams,
    TrajectoryParams,
    cast,
    finite,
    positive,
    stack_laws,
    stack_robots,
)
from ddmr.reference.vectors import GainSet, Pose, RefPoint, WheelSpeeds
from ddmr.simulation import SimResult

__all__ = ["Run", "simulate", "simulate_many"]

#: ``ddmr.simulate``'s default control period (s); ``controller::DEFAULT_TS``.
DEFAULT_TS = 0.01


@dataclass(frozen=True)
class Run:
    """The arguments of one ``ddmr.simulate`` call."""

    trajectory: Any
    law: Any
    robot: Any = None
    q0: Sequence[float] = (0.0, 0.0, 0.0)
    duration: float = 10.0
    dt: float = DEFAULT_TS
    plant: Any = None


@dataclass(frozen=True)
class _Prepared:
    """One run's parameters in its dtype, validated as the core does."""

    samples: int
    dt: float
    ts: np.floating
    robot: RobotParams
    plant: RobotParams
    law: LawParams
    trajectory: TrajectoryParams
    q0: tuple[np.floating[Any], ...]


#: One run's outcome: its result and the refusal ``ddmr.simulate`` would raise.
Outcome = tuple[SimResult, SimulationError | None]


def _prepare(run: Run, t: type[np.floating[Any]]) -> _Prepared:
    # ddmr.simulate's own argument checks, then the core's casts and checks.
    _, dt, steps = _args.step_count(run.duration, run.dt)
    q0 = _args.finite_tuple("q0", run.q0, 3)
    robot = RobotParams.of(BURGER if run.robot is None else run.robot, t)
    plant = robot if run.plant is None else RobotParams.of(run.plant, t)
    law = LawParams.of(run.law, t)
    traj = TrajectoryParams.of(run.trajectory, t)
    ts = positive("dt", cast(dt, t))
    q0t = tuple(finite(n, cast(v, t)) for n, v in zip(("q0.x", "q0.y", "q0.theta"), q0))
    return _Prepared(steps + 1, dt, ts, robot, plant, law, traj, q0t)


def simulate_many(
    runs: Sequence[Run], dtype: object = np.float64, math: str = "libm"
) -> list[tuple[SimResult, SimulationError | None]]:
    """Runs every ``Run`` in ``dtype`` as one batch.

    Returns, per run, the result and the :class:`~ddmr.SimulationError`
    ``ddmr.simulate`` would have raised (``None`` if the run completed); the
    result then holds the samples before the failing step, as the error's.
    """
    t = _args.DTYPES[_args.dtype_name(dtype)]
    prep = [_prepare(r, t) for r in runs]
    if not prep:
        return []
    n = max(p.samples for p in prep)
    # One batch per kind of law, so that each step evaluates one formula.
    out: dict[int, Outcome] = {}
    kinds: dict[str, list[int]] = {}
    for i, p in enumerate(prep):
        kinds.setdefault(p.law.kind, []).append(i)
    with rmath.backend(math), np.errstate(all="ignore"):
        for idx in kinds.values():
            for i, res in zip(idx, _run([prep[i] for i in idx], n, t)):
                out[i] = res
    return [out[i] for i in range(len(prep))]


def _run(prep: list[_Prepared], n: int, t: type[np.floating[Any]]) -> list[Outcome]:
    ts: FloatArray = np.array([p.ts for p in prep], dtype=t)
    # Controller::clock: t_k = (k as f64)·Ts, Ts the float64 dt; time_of
    # rounds it once to T.
    clock = np.arange(n, dtype=np.float64)[None, :] * np.array([p.dt for p in prep])[:, None]
    times = clock.astype(t)
    refs = [trajectory.sample_clock(p.trajectory, clock[b]) for b, p in enumerate(prep)]
    ref_cols = [np.stack(c) for c in zip(*(_flat_ref(r) for r in refs))]  # (B, n) each
    law = stack_laws([p.law for p in prep])
    k_cols = None
    if law.kind == "linear":  # Gains::at depends on (v_r, ω_r) alone: sampled up front
        ks = [gains_mod.gains_at(_gains(p.law), r.v, r.w) for p, r in zip(prep, refs)]
        k_cols = [np.stack(c) for c in zip(*ks)]
    elif law.kind == "ltv":  # so does the LTV table's K(v_r, ω_r)
        mats = [ltv.gain_at(p.law.values, r.v, r.w) for p, r in zip(prep, refs)]
        k_mats = [[np.stack([m[i][j] for m in mats]) for j in range(3)] for i in range(2)]
    robot = stack_robots([p.robot for p in prep])
    plant = stack_robots([p.plant for p in prep])
    q = Pose(*(np.array([p.q0[i] for p in prep], dtype=t) for i in range(3)))

    names = ("q", "e", "u_cmd", "wheel", "u")
    log: dict[str, list[tuple[Values, ...]]] = {name: [] for name in names}
    saturated: list[BoolArray] = []
    for k in range(n):
        x_r, y_r, th_r, v_r, w_r = (c[:, k] for c in ref_cols)
        ref = RefPoint(Pose(x_r, y_r, th_r), v_r, w_r)
        gains_k: Any = None if k_cols is None else GainSet(*(c[:, k] for c in k_cols))
        if law.kind == "ltv":
            gains_k = tuple(tuple(c[:, k] for c in row) for row in k_mats)
        cmd = controller.decide(robot, ref, law, q, gains_k)
        u = kinematics.wheels_to_body(plant, cmd.wheel)
        log["q"].append(q)
        log["e"].append(cmd.e)
        log["u_cmd"].append(cmd.u_cmd)
        log["wheel"].append(cmd.wheel)
        log["u"].append(u)
        saturated.append(cmd.saturated)
        q = integrate.rk4_step(kinematics.unicycle, q, u, ts)

    # (B, n, cols) arrays; copying values changes no bits.
    arrays = {name: _stack_log(log[name]) for name in names}
    arrays["t"] = times
    arrays["q_ref"] = np.stack(ref_cols[:3], axis=-1)
    arrays["u_ref"] = np.stack(ref_cols[3:], axis=-1)
    arrays["saturated"] = np.stack(saturated, axis=1)
    # Controller::step refuses the first non-finite pose, time or wheel command.
    wheel = arrays["wheel"]
    codes = controller.fault_codes(
        Pose(*(arrays["q"][..., i] for i in range(3))),
        times,
        WheelSpeeds(wheel[..., 0], wheel[..., 1]),
    )
    out = []
    for b, p in enumerate(prep):
        bad = np.flatnonzero(codes[b, : p.samples])
        stop = int(bad[0]) if bad.size else p.samples
        fields = {name: a[b, :stop] for name, a in arrays.items()}
        res = SimResult(**fields, dt=p.dt)
        err = None
        if bad.size:
            cause = controller.fault_error(int(codes[b, stop]))
            err = SimulationError(f"step {stop}: {cause}", stop, res, cause)
        out.append((res, err))
    return out


def _gains(law: LawParams) -> GainParams:
    """The linear law's gain form (``LawParams.of`` always sets it for that law)."""
    if law.gains is None:
        raise ValueError(f"a {law.kind!r} law has no gain form")
    return law.gains


def _stack_log(steps: list[tuple[Values, ...]]) -> FloatArray:
    """Per-step tuples of ``(B,)`` components as one ``(B, n, cols)`` array."""
    return np.stack([np.stack(comp, axis=1) for comp in zip(*steps)], axis=-1)


def _flat_ref(r: RefPoint) -> tuple[Values, ...]:
    return (r.pose.x, r.pose.y, r.pose.theta, r.v, r.w)


def simulate(
    trajectory: Any,
    law: Any,
    robot: Any = None,
    q0: Sequence[float] = (0.0, 0.0, 0.0),
    duration: float = 10.0,
    dt: float = DEFAULT_TS,
    *,
    plant: Any = None,
    dtype: object = np.float64,
    math: str = "libm",
) -> SimResult:
    """``ddmr.simulate`` in NumPy: same arguments, same :class:`~ddmr.SimResult`.

    ``math`` picks the transcendentals (:mod:`ddmr.reference.math`):
    ``"libm"`` is bit-identical to the core, ``"platform"`` uses NumPy's.

    Raises:
        ParameterError: an argument is out of range.
        SimulationError: a step was refused; ``.result`` keeps the samples before it.
    """
    [(res, err)] = simulate_many(
        [Run(trajectory, law, robot, q0, duration, dt, plant)],
        dtype=dtype,
        math=math,
    )
    if err is not None:
        raise err
    return res
