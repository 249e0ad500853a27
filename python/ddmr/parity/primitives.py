"""Primitives: each core function on a batch of rows against its reference twin."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ddmr import _core
from ddmr._core import Gains, Law, Robot, Trajectory
from ddmr._typing import BoolArray, DTypeName, FloatArray
from ddmr.parity.compare import Comparison, Difference, compare_arrays, error_fields
from ddmr.reference import can as r_can
from ddmr.reference import controller as r_controller
from ddmr.reference import gains as r_gains
from ddmr.reference import integrate as r_integrate
from ddmr.reference import kinematics as r_kinematics
from ddmr.reference import law as r_law
from ddmr.reference import math as r_math
from ddmr.reference import odometry as r_odometry
from ddmr.reference import sampled as r_sampled
from ddmr.reference import saturation as r_saturation
from ddmr.reference import tracking as r_tracking
from ddmr.reference import trajectory as r_trajectory
from ddmr.reference import waypoints as r_waypoints
from ddmr.reference.params import (
    GainParams,
    LawParams,
    RobotParams,
    TrajectoryParams,
    cast,
    finite,
    non_finite,
    positive,
)
from ddmr.reference.vectors import BodySpeed, Pose, TrackingError, WheelSpeeds, columns, rows

#: What one side of a primitive gives: arrays by name, or ``{"error": the refusal}``.
Out = dict[str, Any]


@dataclass(frozen=True)
class Primitive:
    """A core function and its reference twin; both take the same keyword arguments
    (arrays of the dtype plus ``ddmr`` objects) and return a dict of arrays."""

    name: str
    core: Callable[..., Out]
    reference: Callable[..., Out]


def _flags(x: Sequence[bool] | BoolArray) -> BoolArray:
    return np.asarray(x, dtype=bool)


def _core_saturate(robot: Any, wheels: FloatArray, dtype: DTypeName) -> Out:
    w, s = _core.saturate(robot, wheels, dtype)
    return {"wheels": w, "saturated": _flags(s)}


def _ref_saturate(robot: Any, wheels: FloatArray, dtype: DTypeName) -> Out:
    r = RobotParams.of(robot, np.dtype(dtype).type)
    w, s = r_saturation.saturate(columns(wheels, WheelSpeeds), r.max_wheel_speed)
    return {"wheels": rows(w), "saturated": _flags(np.broadcast_to(s, len(wheels)))}


def _ref_rk4(q: FloatArray, u: FloatArray, dt: FloatArray, dtype: DTypeName) -> Out:
    out = r_integrate.rk4_step(r_kinematics.unicycle, columns(q, Pose), columns(u, BodySpeed), dt)
    return {"q": rows(out)}


def _ref_sample(trajectory: Any, t: FloatArray, dtype: DTypeName) -> Out:
    p = r_trajectory.sample(TrajectoryParams.of(trajectory, np.dtype(dtype).type), t)
    return {"reference": rows((*p.pose, p.v, p.w))}


def _ref_gains(gains: Any, v_r: FloatArray, w_r: FloatArray, dtype: DTypeName) -> Out:
    k = r_gains.gains_at(GainParams.of(gains, np.dtype(dtype).type), v_r, w_r)
    return {"k": rows(k)}


def _ref_law(law: Any, e: FloatArray, v_r: FloatArray, w_r: FloatArray, dtype: DTypeName) -> Out:
    g = LawParams.of(law, np.dtype(dtype).type)
    return {"u": rows(r_law.command(g, columns(e, TrackingError), v_r, w_r))}


def _core_step(
    robot: Robot,
    law: Gains | Law,
    trajectory: Trajectory,
    dt: float,
    q: FloatArray,
    t: FloatArray,
    dtype: DTypeName,
) -> Out:
    try:
        d = _core.controller_step(robot, law, trajectory, dt, q, t, dtype)
    except ValueError as e:
        return {"error": e}
    d["saturated"] = _flags(d["saturated"])
    return d


def _ref_step(
    robot: Robot,
    law: Gains | Law,
    trajectory: Trajectory,
    dt: float,
    q: FloatArray,
    t: FloatArray,
    dtype: DTypeName,
) -> Out:
    ft = np.dtype(dtype).type
    try:
        r = RobotParams.of(robot, ft)
        g = LawParams.of(law, ft)
        tr = TrajectoryParams.of(trajectory, ft)
        # Controller::with_period checks dt in f64, then rounded to the dtype.
        positive("dt", cast(float(positive("dt", np.float64(dt))), ft))
    except ValueError as e:
        return {"error": e}
    cmd, codes = r_controller.step(r, g, tr, columns(q, Pose), t)
    bad = np.flatnonzero(codes)
    if bad.size:
        i = int(bad[0])
        return {"error": r_controller.fault_error(int(codes[i]), i)}
    return {
        "q_ref": rows(cmd.q_ref),
        "u_ref": rows(cmd.u_ref),
        "e": rows(cmd.e),
        "u_cmd": rows(cmd.u_cmd),
        "wheel": rows(cmd.wheel),
        "saturated": _flags(np.broadcast_to(cmd.saturated, len(q))),
    }


def _core_odometry(
    robot: Any, q0: tuple[float, float, float], positions: FloatArray, dtype: DTypeName
) -> Out:
    try:
        return {"q": _core.odometry_track(robot, q0, positions, dtype)}
    except ValueError as e:
        return {"error": e}


def _ref_odometry(
    robot: Any, q0: tuple[float, float, float], positions: FloatArray, dtype: DTypeName
) -> Out:
    ft = np.dtype(dtype).type
    try:
        r = RobotParams.of(robot, ft)
        start = Pose(*(finite(n, cast(v, ft)) for n, v in zip(("q0.x", "q0.y", "q0.theta"), q0)))
    except ValueError as e:
        return {"error": e}
    poses, fault = r_odometry.track(r, start, positions)
    if fault is not None:
        return {"error": non_finite(fault[1], fault[0])}
    return {"q": np.array([[p.x, p.y, p.theta] for p in poses], dtype=ft).reshape(-1, 3)}


#: One encoded frame: (arbitration id, 8 data bytes, RTR, DLC).
Wire = tuple[int, bytes, bool, int]

#: A row the codec refused (a speed that is NaN or infinite once in f32).
_REFUSED: Wire = (0, b"\0" * 8, False, 0)


def _core_derive(
    t: FloatArray, x: FloatArray, y: FloatArray, theta: FloatArray | None, dtype: DTypeName
) -> Out:
    try:
        return dict(_core.sampled_derive(t, x, y, theta, True, True, dtype))
    except ValueError as e:
        return {"error": e}


def _ref_derive(
    t: FloatArray, x: FloatArray, y: FloatArray, theta: FloatArray | None, dtype: DTypeName
) -> Out:
    ft = np.dtype(dtype).type

    def c(a: FloatArray) -> FloatArray:
        return np.asarray(a, dtype=np.float64).astype(ft)

    try:
        th = None if theta is None else c(theta)
        return r_sampled.derive(c(t), c(x), c(y), th, True, True)
    except ValueError as e:
        return {"error": e}


def _core_plan(
    x: FloatArray,
    y: FloatArray,
    robot: Robot,
    max_speed: float,
    max_accel: float,
    wheel_fraction: float,
    samples: int,
    dtype: DTypeName,
) -> Out:
    try:
        return dict(
            _core.plan_waypoints(x, y, robot, max_speed, max_accel, wheel_fraction, samples, dtype)
        )
    except ValueError as e:
        return {"error": e}


def _ref_plan(
    x: FloatArray,
    y: FloatArray,
    robot: Robot,
    max_speed: float,
    max_accel: float,
    wheel_fraction: float,
    samples: int,
    dtype: DTypeName,
) -> Out:
    ft = np.dtype(dtype).type
    try:
        r = RobotParams.of(robot, ft)
        px = np.asarray(x, dtype=np.float64).astype(ft)
        py = np.asarray(y, dtype=np.float64).astype(ft)
        return r_waypoints.plan(
            px, py, r, cast(max_speed, ft), cast(max_accel, ft), cast(wheel_fraction, ft), samples
        )
    except ValueError as e:
        return {"error": e}


def _wires(rows: list[Wire]) -> Out:
    return {
        "id": np.array([w[0] for w in rows], dtype=np.uint16),
        "data": np.frombuffer(b"".join(w[1] for w in rows), dtype=np.uint8).reshape(-1, 8),
        "rtr": np.array([w[2] for w in rows], dtype=bool),
        "dlc": np.array([w[3] for w in rows], dtype=np.uint8),
    }


def _core_set_input_vel(
    node: int, wheel_rad_s: FloatArray, torque_ff: FloatArray, dtype: DTypeName
) -> Out:
    rows: list[Wire] = []
    for w, f in zip(wheel_rad_s, torque_ff):
        try:
            rows.append(_core.can_set_input_vel(node, float(w), float(f), dtype))
        except ValueError:  # the codec refuses non-finite f32 fields
            rows.append(_REFUSED)
    return _wires(rows)


def _ref_set_input_vel(
    node: int, wheel_rad_s: FloatArray, torque_ff: FloatArray, dtype: DTypeName
) -> Out:
    ft = np.dtype(dtype).type
    rows: list[Wire] = []
    for w, f in zip(wheel_rad_s, torque_ff):
        try:
            ident, data = r_can.set_input_vel(node, cast(w, ft), float(f))
            rows.append((ident, data, False, 8))
        except ValueError:
            rows.append(_REFUSED)
    return _wires(rows)


def _with_robot(
    core_fn: str, ref_fn: Callable[[RobotParams, Any], tuple[FloatArray, FloatArray]], out: str
) -> tuple[Callable[..., Out], Callable[..., Out]]:
    def core(robot: Any, x: FloatArray, dtype: DTypeName) -> Out:
        return {out: getattr(_core, core_fn)(robot, x, dtype)}

    def ref(robot: Any, x: FloatArray, dtype: DTypeName) -> Out:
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
        Primitive("sampled_derive", _core_derive, _ref_derive),
        Primitive("plan_waypoints", _core_plan, _ref_plan),
        Primitive("can_set_input_vel", _core_set_input_vel, _ref_set_input_vel),
    ]
}


def _call(f: Callable[..., Out], kwargs: dict[str, Any]) -> Out:
    try:
        return f(**kwargs)
    except ValueError as e:
        return {"error": e}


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
        ce, re = error_fields(core.get("error")), error_fields(ref.get("error"))
        d = None if ce == re else Difference(0, "<error>", None, ce, re)
        return Comparison(label, dtype, 0, 1, d)
    if set(core) != set(ref):
        return Comparison(
            name, dtype, 0, 1, Difference(0, "<fields>", None, sorted(core), sorted(ref))
        )
    d, count, n = compare_arrays(core, ref, list(core))
    return Comparison(label, dtype, n, count, d)
