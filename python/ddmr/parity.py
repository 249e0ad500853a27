"""The parity harness: the Rust core and the NumPy reference, compared bit for bit.

Both implementations run on the same inputs; every array they return is
viewed as unsigned integers of its width (``uint64`` for float64, ``uint32``
for float32) and compared element by element. The first difference is
reported with its step (row), field and column, and both values in decimal
and hex, so that a reordered operation points at the formula it broke.

NaN is the one exception: IEEE 754 leaves the sign and payload of a NaN
produced by an invalid operation to the hardware, so every NaN is
canonicalised before comparing; whether a value is NaN is still compared.

Two kinds of checks, both used by ``ddmr parity`` and the test suites:

- primitives (:data:`PRIMITIVES`): each core function on a batch of rows
  against its reference twin;
- whole runs (:func:`check_runs`): ``ddmr.simulate`` against
  :func:`ddmr.reference.simulate_many`, every array of the result.

A new core function joins by adding a :class:`Primitive` (and a reference
twin); a new controller joins by adding runs to :func:`standard_runs`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
from numpy.typing import NDArray

import ddmr
from ddmr import _core
from ddmr.reference import can as r_can
from ddmr.reference import controller as r_controller
from ddmr.reference import gains as r_gains
from ddmr.reference import integrate as r_integrate
from ddmr.reference import kinematics as r_kinematics
from ddmr.reference import law as r_law
from ddmr.reference import math as r_math
from ddmr.reference import odometry as r_odometry
from ddmr.reference import saturation as r_saturation
from ddmr.reference import tracking as r_tracking
from ddmr.reference import trajectory as r_trajectory
from ddmr.reference.params import (
    GainParams,
    LawParams,
    RobotParams,
    TrajectoryParams,
    cast,
    finite,
)
from ddmr.reference.sim import Run, simulate_many
from ddmr.reference.vectors import BodySpeed, Pose, TrackingError, WheelSpeeds, columns, rows
from ddmr.simulation import SimResult, SimulationError

__all__ = [
    "PRIMITIVES",
    "RESULT_FIELDS",
    "Comparison",
    "Difference",
    "Primitive",
    "bits",
    "check_primitive",
    "check_runs",
    "compare_arrays",
    "compare_results",
    "max_deviation",
    "standard_laws",
    "standard_runs",
    "step_digests",
]

#: The arrays of a ``SimResult`` in the order one step computes them, so that
#: of two fields differing at the same step the cause is reported first.
RESULT_FIELDS = ("t", "q", "q_ref", "u_ref", "e", "u_cmd", "wheel", "saturated", "u")

_UINT = {np.dtype(np.float64): np.uint64, np.dtype(np.float32): np.uint32}
_QNAN = {np.dtype(np.float64): np.float64(np.nan), np.dtype(np.float32): np.float32(np.nan)}


def bits(a: NDArray) -> NDArray:
    """The bit patterns of a float array (NaNs canonicalised); other dtypes as they are."""
    a = np.asarray(a)
    if a.dtype not in _UINT:
        return a
    a = np.where(np.isnan(a), _QNAN[a.dtype], a)
    return np.ascontiguousarray(a).view(_UINT[a.dtype])


def _hex(x: object, dtype: np.dtype) -> str:
    if dtype in _UINT:
        width = 16 if dtype == np.float64 else 8
        return f"0x{int(bits(np.asarray([x], dtype))[0]):0{width}x}"
    return repr(x)


@dataclass(frozen=True)
class Difference:
    """Where two results first differ."""

    step: int  #: row index (the step of a run, the row of a batch)
    field: str  #: array name, or ``"<length>"`` / ``"<error>"``
    column: int | None = None
    core: Any = None
    reference: Any = None
    core_bits: str = ""
    reference_bits: str = ""

    def __str__(self) -> str:
        where = self.field if self.column is None else f"{self.field}[{self.column}]"
        if self.field.startswith("<"):
            return (
                f"step {self.step}: {where} differs: "
                f"core {self.core!r}, reference {self.reference!r}"
            )
        return (
            f"step {self.step}, {where}: core {self.core!r} ({self.core_bits}), "
            f"reference {self.reference!r} ({self.reference_bits})"
        )


@dataclass
class Comparison:
    """The outcome of one check."""

    name: str
    dtype: str
    steps: int = 0  #: rows (steps) compared
    comparisons: int = 0  #: element-wise bit comparisons made
    difference: Difference | None = None
    notes: dict = field(default_factory=dict)

    @property
    def identical(self) -> bool:
        return self.difference is None

    def __str__(self) -> str:
        status = "bit-identical" if self.identical else f"DIFFERS at {self.difference}"
        return (
            f"{self.dtype:8} {self.name:34} {self.steps:>7} rows "
            f"{self.comparisons:>9} comparisons  {status}"
        )


def compare_arrays(
    core: Mapping[str, NDArray], reference: Mapping[str, NDArray], fields: Sequence[str]
) -> tuple[Difference | None, int, int]:
    """Compares ``fields`` of two dicts of arrays (rows first) bit for bit.

    Returns the first difference (smallest row; at equal rows, the earliest
    field in ``fields``, then the lowest column), the number of element
    comparisons made and the number of rows.
    """
    first: Difference | None = None
    count = 0
    nrows = 0
    for name in fields:
        a, b = np.atleast_1d(core[name]), np.atleast_1d(reference[name])
        if a.dtype != b.dtype or a.shape[1:] != b.shape[1:]:
            d = Difference(0, f"<{name} dtype/shape>", None, (a.dtype, a.shape), (b.dtype, b.shape))
            return d, count, nrows
        n = min(len(a), len(b))
        nrows = max(nrows, n)
        a2, b2 = a[:n].reshape(n, -1), b[:n].reshape(n, -1)
        count += a2.size
        diff = bits(a2) != bits(b2)
        if diff.any():
            r, c = (int(i) for i in np.argwhere(diff)[0])
            if first is None or r < first.step:
                av, bv = a2[r, c], b2[r, c]
                col = None if a.ndim == 1 else c
                first = Difference(
                    r, name, col, av.item(), bv.item(), _hex(av, a.dtype), _hex(bv, b.dtype)
                )
        if len(a) != len(b) and (first is None or n < first.step):
            first = Difference(n, "<length>", None, len(a), len(b))
    return first, count, nrows


def _result_dict(res: SimResult) -> dict:
    return {name: getattr(res, name) for name in RESULT_FIELDS}


def compare_results(
    name: str,
    core: tuple[SimResult, SimulationError | None],
    reference: tuple[SimResult, SimulationError | None],
    dtype: str,
) -> Comparison:
    """Compares two runs: every array of the result, then the refused step, if any."""
    (cr, ce), (rr, re) = core, reference
    d, count, n = compare_arrays(_result_dict(cr), _result_dict(rr), RESULT_FIELDS)
    c_err = None if ce is None else (ce.step, str(ce))
    r_err = None if re is None else (re.step, str(re))
    if d is None and c_err != r_err:
        d = Difference(len(cr), "<error>", None, c_err, r_err)
    return Comparison(name, dtype, n, count + 1, d)


def _run_core(run: Run, dtype: str) -> tuple[SimResult, SimulationError | None]:
    try:
        res = ddmr.simulate(
            run.trajectory,
            run.gains,
            robot=run.robot,
            q0=run.q0,
            duration=run.duration,
            dt=run.dt,
            plant=run.plant,
            dtype=dtype,
        )
    except SimulationError as e:
        return e.result, e
    return res, None


def check_runs(runs: Sequence[tuple[str, Run]], dtype: str = "float64") -> list[Comparison]:
    """Whole closed-loop runs, core against reference (batched), bit for bit."""
    refs = simulate_many([r for _, r in runs], dtype=dtype)
    return [
        compare_results(name, _run_core(run, dtype), ref, dtype)
        for (name, run), ref in zip(runs, refs)
    ]


def max_deviation(core: SimResult, reference: SimResult) -> dict[str, float]:
    """Largest absolute differences of a run: position (m), heading (rad), every field."""
    out = {}
    for name in (*RESULT_FIELDS[:-2], "u"):
        a = np.asarray(getattr(core, name), np.float64)
        b = np.asarray(getattr(reference, name), np.float64)
        n = min(len(a), len(b))
        out[name] = float(np.max(np.abs(a[:n] - b[:n]))) if n else 0.0
    a, b = core.q.astype(np.float64), reference.q.astype(np.float64)
    n = min(len(a), len(b))
    out["position"] = float(np.max(np.abs(a[:n, :2] - b[:n, :2])))
    out["heading"] = float(np.max(np.abs(a[:n, 2] - b[:n, 2])))
    return out


#: The order of a step's 20 words in :func:`step_digests` (and in ddmr-fw-qemu).
DIGEST_FIELDS = ("t", "q", "q_ref", "u_ref", "e", "u_cmd", "wheel", "u", "saturated")


def step_digests(res: SimResult) -> NDArray:
    """One 64-bit digest per step: h = Σ wᵢ·(2i+1) mod 2⁶⁴ over the step's 20 words.

    wᵢ is the bit pattern of the i-th value (float32 zero-extended, the
    saturated flag as 0/1), in :data:`DIGEST_FIELDS` order. Any single
    changed word changes h (2i+1 is odd). The firmware check
    (``crates/ddmr-fw-qemu``) prints the same digests from a Cortex-M4F, so
    comparing them compares every bit of every step.
    """
    cols = []
    for name in DIGEST_FIELDS:
        a = np.asarray(getattr(res, name))
        a = a.reshape(len(a), -1)
        cols.append(bits(a).astype(np.uint64))
    w = np.concatenate(cols, axis=1)
    odd = (2 * np.arange(w.shape[1], dtype=np.uint64) + 1)[None, :]
    # Integer arithmetic wraps modulo 2**64, in any order.
    return (w * odd).sum(axis=1, dtype=np.uint64)


# --- the standard matrix of whole runs ------------------------------------------


def standard_gains() -> dict[str, Any]:
    """One of each gain form, at values of the paper and of Klančar et al."""
    return {
        "explicit": ddmr.Gains.explicit(2.4, 0.8, 2.4),
        "pole_placement": ddmr.Gains.pole_placement(0.6, 2.0),
        "scheduled": ddmr.Gains.scheduled(0.9, 85.0),
    }


#: The matrix gain of the standard runs: every entry non-zero, so that each
#: product and both sums of a row of K·e show in the bits.
STANDARD_K = ((1.5, 0.3, -0.2), (0.1, 4.0, 2.5))


def standard_laws() -> dict[str, Any]:
    """The three gain forms of the paper's law, then every other law of the core."""
    c = ddmr.controllers
    return {
        **standard_gains(),
        "kanayama": c.kanayama(10.0, 64.0, 16.0),
        "ramsete": c.ramsete(2.0, 0.7),
        "matrix_gain": c.matrix_gain(STANDARD_K),
    }


def standard_trajectories() -> dict[str, tuple[Any, tuple[float, float, float]]]:
    """Every trajectory, each with a start pose that leaves something to correct.

    The arc is the paper's scenario (v_r = 0.01 m/s: large pole-placement k2,
    saturation); the line is driven in reverse (sign(v_r) = −1); the circle
    is clockwise and starts facing almost backwards (|e3| near π); the
    figure-eight is Klančar's, faster than a Burger's wheels (saturation).
    """
    t = ddmr.trajectories
    return {
        "arc": (t.constant(0.01, 0.02, start=(0.0, 0.0, 0.0)), (0.0, 0.0, 0.78)),
        "line": (t.line(-0.15, heading=0.3, start=(0.5, -0.2)), (0.0, 0.0, 0.0)),
        "circle": (t.circle(1.0, 0.2, center=(0.0, 0.0), clockwise=True), (1.2, 0.1, 1.7)),
        "figure_eight": (t.figure_eight(period=30.0), (1.1, 0.8, 0.0)),
        "lemniscate": (t.lemniscate(1.0, period=40.0), (0.9, 0.1, 2.0)),
    }


def standard_runs(duration: float = 600.0, dt: float = 0.01) -> list[tuple[str, Run]]:
    """Every trajectory × every law (3 gain forms + 3 other laws) on a TurtleBot3 Burger.

    Half the runs drive a plant with a 1.5 % larger wheel radius than the
    controller assumes, so the error never settles to exactly zero and the
    plant's own wheel conversion is exercised.
    """
    burger = ddmr.Robot.turtlebot3_burger()
    mismatch = burger.with_wheel_radius(burger.wheel_radius * 1.015)
    out = []
    i = 0
    for tname, (traj, q0) in standard_trajectories().items():
        for gname, gains in standard_laws().items():
            plant = mismatch if i % 2 else None
            out.append((f"{tname}/{gname}", Run(traj, gains, burger, q0, duration, dt, plant)))
            i += 1
    return out


# --- primitives ------------------------------------------------------------------


@dataclass(frozen=True)
class Primitive:
    """A core function and its reference twin; both take the same keyword arguments
    (arrays of the dtype plus ``ddmr`` objects) and return a dict of arrays."""

    name: str
    core: Callable[..., dict]
    reference: Callable[..., dict]


def _flags(x: Sequence[bool]) -> NDArray:
    return np.asarray(x, dtype=bool)


def _core_saturate(robot: Any, wheels: NDArray, dtype: str) -> dict:
    w, s = _core.saturate(robot, wheels, dtype)
    return {"wheels": w, "saturated": _flags(s)}


def _ref_saturate(robot: Any, wheels: NDArray, dtype: str) -> dict:
    r = RobotParams.of(robot, np.dtype(dtype).type)
    w, s = r_saturation.saturate(columns(wheels, WheelSpeeds), r.max_wheel_speed)
    return {"wheels": rows(w), "saturated": _flags(np.broadcast_to(s, len(wheels)))}


def _ref_rk4(q: NDArray, u: NDArray, dt: NDArray, dtype: str) -> dict:
    out = r_integrate.rk4_step(r_kinematics.unicycle, columns(q, Pose), columns(u, BodySpeed), dt)
    return {"q": rows(out)}


def _ref_sample(trajectory: Any, t: NDArray, dtype: str) -> dict:
    p = r_trajectory.sample(TrajectoryParams.of(trajectory, np.dtype(dtype).type), t)
    return {"reference": rows((*p.pose, p.v, p.w))}


def _ref_gains(gains: Any, v_r: NDArray, w_r: NDArray, dtype: str) -> dict:
    k = r_gains.gains_at(GainParams.of(gains, np.dtype(dtype).type), v_r, w_r)
    return {"k": rows(k)}


def _ref_law(law: Any, e: NDArray, v_r: NDArray, w_r: NDArray, dtype: str) -> dict:
    g = LawParams.of(law, np.dtype(dtype).type)
    return {"u": rows(r_law.command(g, columns(e, TrackingError), v_r, w_r))}


def _core_step(robot, law, trajectory, dt, q, t, dtype) -> dict:
    try:
        d = _core.controller_step(robot, law, trajectory, dt, q, t, dtype)
    except ValueError as e:
        return {"error": str(e)}
    d["saturated"] = _flags(d["saturated"])
    return d


def _ref_step(robot, law, trajectory, dt, q, t, dtype) -> dict:
    ft = np.dtype(dtype).type
    try:
        r = RobotParams.of(robot, ft)
        g = LawParams.of(law, ft)
        tr = TrajectoryParams.of(trajectory, ft)
        if not (np.isfinite(ft(dt)) and ft(dt) > 0):
            raise ValueError(f"dt must be finite and > 0, got {dt!r}")
    except ValueError as e:
        return {"error": str(e)}
    cmd, codes = r_controller.step(r, g, tr, columns(q, Pose), t)
    bad = np.flatnonzero(codes)
    if bad.size:
        i = int(bad[0])
        return {"error": f"row {i}: {r_controller.fault_message(int(codes[i]))}"}
    ref = cmd.reference
    return {
        "reference": rows((*ref.pose, ref.v, ref.w)),
        "e": rows(cmd.error),
        "u_cmd": rows(cmd.demand),
        "wheel": rows(cmd.wheels),
        "saturated": _flags(np.broadcast_to(cmd.saturated, len(q))),
    }


def _core_odometry(robot: Any, q0: tuple, positions: NDArray, dtype: str) -> dict:
    try:
        return {"q": _core.odometry_track(robot, q0, positions, dtype)}
    except ValueError as e:
        return {"error": str(e)}


def _ref_odometry(robot: Any, q0: tuple, positions: NDArray, dtype: str) -> dict:
    ft = np.dtype(dtype).type
    try:
        r = RobotParams.of(robot, ft)
        start = Pose(*(finite(n, cast(v, ft)) for n, v in zip(("q0.x", "q0.y", "q0.theta"), q0)))
    except ValueError as e:
        return {"error": str(e)}
    poses, fault = r_odometry.track(r, start, positions)
    if fault is not None:
        return {"error": f"row {fault[0]}: {fault[1]} is not finite (NaN or infinite)"}
    return {"q": np.array([[p.x, p.y, p.theta] for p in poses], dtype=ft).reshape(-1, 3)}


#: A row the codec refused (a speed that is NaN or infinite once in f32).
_REFUSED = (0, b"\0" * 8, False, 0)


def _wires(rows: list) -> dict:
    return {
        "id": np.array([w[0] for w in rows], dtype=np.uint16),
        "data": np.frombuffer(b"".join(w[1] for w in rows), dtype=np.uint8).reshape(-1, 8),
        "rtr": np.array([w[2] for w in rows], dtype=bool),
        "dlc": np.array([w[3] for w in rows], dtype=np.uint8),
    }


def _core_set_input_vel(node: int, wheel_rad_s: NDArray, torque_ff: NDArray, dtype: str) -> dict:
    rows = []
    for w, f in zip(wheel_rad_s, torque_ff):
        try:
            rows.append(_core.can_set_input_vel(node, float(w), float(f), dtype))
        except ValueError:  # the codec refuses non-finite f32 fields
            rows.append(_REFUSED)
    return _wires(rows)


def _ref_set_input_vel(node: int, wheel_rad_s: NDArray, torque_ff: NDArray, dtype: str) -> dict:
    ft = np.dtype(dtype).type
    rows = []
    for w, f in zip(wheel_rad_s, torque_ff):
        try:
            ident, data = r_can.set_input_vel(node, cast(w, ft), float(f))
            rows.append((ident, data, False, 8))
        except ValueError:
            rows.append(_REFUSED)
    return _wires(rows)


def _with_robot(core_fn: str, ref_fn: Callable, out: str) -> tuple[Callable, Callable]:
    def core(robot: Any, x: NDArray, dtype: str) -> dict:
        return {out: getattr(_core, core_fn)(robot, x, dtype)}

    def ref(robot: Any, x: NDArray, dtype: str) -> dict:
        r = RobotParams.of(robot, np.dtype(dtype).type)
        kind = WheelSpeeds if core_fn == "wheels_to_body" else BodySpeed
        return {out: rows(ref_fn(r, columns(x, kind)))}

    return core, ref


_b2w = _with_robot("body_to_wheels", lambda r, u: r_kinematics.body_to_wheels(r, u), "wheels")
_w2b = _with_robot("wheels_to_body", lambda r, w: r_kinematics.wheels_to_body(r, w), "u")

#: Every core primitive the extension exposes, with its reference twin.
PRIMITIVES: dict[str, Primitive] = {
    p.name: p
    for p in [
        Primitive(
            "wrap_angle",
            lambda a, dtype: {"a": _core.wrap_angle(a, dtype)},
            lambda a, dtype: {"a": r_tracking.wrap_angle(a)},
        ),
        Primitive(
            "tracking_error",
            lambda q_ref, q, dtype: {"e": _core.tracking_error(q_ref, q, dtype)},
            lambda q_ref, q, dtype: {
                "e": rows(r_tracking.tracking_error(columns(q_ref, Pose), columns(q, Pose)))
            },
        ),
        Primitive(
            "unicycle_rk4",
            lambda q, u, dt, dtype: {"q": _core.unicycle_rk4(q, u, dt, dtype)},
            _ref_rk4,
        ),
        Primitive("body_to_wheels", *_b2w),
        Primitive("wheels_to_body", *_w2b),
        Primitive("saturate", _core_saturate, _ref_saturate),
        Primitive(
            "gains_at",
            lambda gains, v_r, w_r, dtype: {"k": _core.gains_at(gains, v_r, w_r, dtype)},
            _ref_gains,
        ),
        Primitive(
            "law_command",
            lambda law, e, v_r, w_r, dtype: {"u": _core.law_command(law, e, v_r, w_r, dtype)},
            _ref_law,
        ),
        Primitive(
            "trajectory_sample",
            lambda trajectory, t, dtype: {
                "reference": _core.trajectory_sample(trajectory, t, dtype)
            },
            _ref_sample,
        ),
        Primitive("controller_step", _core_step, _ref_step),
        Primitive("odometry_track", _core_odometry, _ref_odometry),
        Primitive("can_set_input_vel", _core_set_input_vel, _ref_set_input_vel),
    ]
}


def _call(f: Callable, kwargs: dict) -> dict:
    try:
        return f(**kwargs)
    except ValueError as e:
        return {"error": _param_name(str(e))}


def _param_name(msg: str) -> str:
    # Core and reference word range errors alike but format numbers differently
    # (Rust's Display vs Python's repr): compare up to the value.
    return msg.split(", got ")[0]


def check_primitive(
    name: str, dtype: str = "float64", math: str = "libm", **kwargs: Any
) -> Comparison:
    """Runs primitive ``name`` on both sides with ``kwargs`` and compares every output."""
    p = PRIMITIVES[name]
    label = f"{name}[{kwargs['law'].kind}]" if "law" in kwargs else name
    kwargs = {**kwargs, "dtype": dtype}
    core = _call(p.core, kwargs)
    with r_math.backend(math), np.errstate(all="ignore"):
        ref = _call(p.reference, kwargs)
    if "error" in core or "error" in ref:
        ce, re = core.get("error"), ref.get("error")
        ce = None if ce is None else _param_name(ce)
        re = None if re is None else _param_name(re)
        d = None if ce == re else Difference(0, "<error>", None, ce, re)
        return Comparison(label, dtype, 0, 1, d)
    if set(core) != set(ref):
        return Comparison(
            name, dtype, 0, 1, Difference(0, "<fields>", None, sorted(core), sorted(ref))
        )
    d, count, n = compare_arrays(core, ref, list(core))
    return Comparison(label, dtype, n, count, d)


# --- random single-step cases (for ``ddmr parity``; the tests use hypothesis) ------


def _edge_values(dtype: str) -> NDArray:
    t = np.dtype(dtype).type
    pi = t(np.pi)
    near = [np.nextafter(x, y) for x in (pi, -pi) for y in (t(0), t(10))]
    huge = 1e300 if dtype == "float64" else 1e37
    tiny = np.finfo(t).smallest_subnormal
    vals = [0.0, -0.0, pi, -pi, *near, 2 * pi, 3 * pi, -3 * pi, tiny, -tiny, 1e-30, huge, -huge]
    return np.array(vals, dtype=t)


def _mixed(rng: np.random.Generator, shape: tuple, scale: float, dtype: str) -> NDArray:
    """Uniform in ±scale with about one value in ten replaced by an edge case."""
    t = np.dtype(dtype).type
    a = rng.uniform(-scale, scale, shape).astype(t)
    edges = _edge_values(dtype)
    mask = rng.random(shape) < 0.1
    a[mask] = rng.choice(edges, size=int(mask.sum()))
    return a


def random_robot(rng: np.random.Generator) -> Any:
    """A random valid robot, limited or not."""
    limit = None if rng.random() < 0.3 else float(rng.uniform(0.5, 20.0))
    return ddmr.Robot(float(rng.uniform(0.01, 0.2)), float(rng.uniform(0.05, 0.5)), limit)


def random_gains(rng: np.random.Generator) -> Any:
    """A random gain set of a random form."""
    form = rng.integers(3)
    if form == 0:
        return ddmr.Gains.explicit(*(float(x) for x in rng.uniform(0.01, 50.0, 3)))
    zeta = float(rng.uniform(0.05, 1.0))
    if form == 1:
        return ddmr.Gains.pole_placement(
            zeta, float(rng.uniform(0.1, 10.0)), float(rng.uniform(1e-6, 0.1))
        )
    return ddmr.Gains.scheduled(zeta, float(rng.uniform(0.1, 200.0)))


LAW_KINDS = ("linear", "kanayama", "ramsete", "matrix_gain")


def random_law(rng: np.random.Generator, kind: int | None = None) -> Any:
    """The paper's law with random gains, or another law (``LAW_KINDS[kind]``)."""
    kind = rng.integers(4) if kind is None else kind
    c = ddmr.controllers
    if kind == 0:
        return random_gains(rng)
    if kind == 1:
        return c.kanayama(*(float(x) for x in rng.uniform(0.1, 100.0, 3)))
    if kind == 2:
        return c.ramsete(float(rng.uniform(0.1, 50.0)), float(rng.uniform(0.05, 1.0)))
    return c.matrix_gain(rng.uniform(-10.0, 10.0, (2, 3)))


def random_trajectory(rng: np.random.Generator) -> Any:
    """A random trajectory of a random kind."""
    t = ddmr.trajectories
    u = lambda lo, hi: float(rng.uniform(lo, hi))  # noqa: E731
    kind = rng.integers(5)
    if kind == 0:
        return t.constant(u(-1, 1), u(-2, 2), start=(u(-5, 5), u(-5, 5), u(-10, 10)))
    if kind == 1:
        return t.line(u(-1, 1), u(-4, 4), start=(u(-5, 5), u(-5, 5)))
    if kind == 2:
        return t.circle(
            u(0.1, 5), u(-1, 1), (u(-5, 5), u(-5, 5)), u(-4, 4), bool(rng.random() < 0.5)
        )
    if kind == 3:
        return t.figure_eight(u(5, 100), (u(-5, 5), u(-5, 5)), (u(0.1, 3), u(0.1, 3)))
    return t.lemniscate(u(0.1, 3), u(5, 100), (u(-5, 5), u(-5, 5)))


def random_cases(rng: np.random.Generator, n: int, dtype: str) -> list[tuple[str, dict]]:
    """Batches of ``n`` random rows for every primitive in :data:`PRIMITIVES`
    (``law_command`` and ``controller_step`` once per kind of law)."""
    m = lambda shape, scale: _mixed(rng, shape, scale, dtype)  # noqa: E731
    t = np.dtype(dtype).type
    dt = rng.uniform(1e-4, 0.1, n).astype(t)
    steps = rng.integers(0, 100_000, n).astype(t) * t(0.01)
    cases = [
        ("wrap_angle", {"a": m((n,), 20.0)}),
        ("tracking_error", {"q_ref": m((n, 3), 10.0), "q": m((n, 3), 10.0)}),
        ("unicycle_rk4", {"q": m((n, 3), 10.0), "u": m((n, 2), 2.0), "dt": dt}),
        ("body_to_wheels", {"robot": random_robot(rng), "x": m((n, 2), 2.0)}),
        ("wheels_to_body", {"robot": random_robot(rng), "x": m((n, 2), 30.0)}),
        ("saturate", {"robot": random_robot(rng), "wheels": m((n, 2), 30.0)}),
        ("gains_at", {"gains": random_gains(rng), "v_r": m((n,), 1.0), "w_r": m((n,), 2.0)}),
    ]
    for kind in range(len(LAW_KINDS)):  # every law, each on its own batch
        law = random_law(rng, kind)
        e, v_r, w_r = m((n, 3), 1.0), m((n,), 1.0), m((n,), 2.0)
        cases.append(("law_command", {"law": law, "e": e, "v_r": v_r, "w_r": w_r}))
    cases.append(("trajectory_sample", {"trajectory": random_trajectory(rng), "t": steps}))
    for kind in range(len(LAW_KINDS)):
        step = {
            "robot": random_robot(rng),
            "law": random_law(rng, kind),
            "trajectory": random_trajectory(rng),
            "dt": 0.01,
            "q": rng.uniform(-5, 5, (n, 3)).astype(t),
            "t": steps,
        }
        cases.append(("controller_step", step))
    # Encoder positions (rev) of a robot driving about: random increments.
    start = tuple(float(x) for x in rng.uniform(-5, 5, 3))
    steps_rev = rng.normal(0.0, 0.05, (n, 2)) + rng.uniform(-0.02, 0.02, 2)
    positions = (np.cumsum(steps_rev, axis=0) + rng.uniform(-100, 100, 2)).astype(t)
    cases.append(
        ("odometry_track", {"robot": random_robot(rng), "q0": start, "positions": positions})
    )
    cases.append(
        (
            "can_set_input_vel",
            {
                "node": int(rng.integers(0, 64)),
                "wheel_rad_s": m((n,), 30.0).astype(np.float64),
                "torque_ff": rng.uniform(-1, 1, n),
            },
        )
    )
    return cases
