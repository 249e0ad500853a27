"""Every public entry point of ddmr, fuzzed argument by argument.

For each function: good arguments (drawn by hypothesis over physically
sensible ranges) give finite output; replacing any one argument with a bad
value (the wrong type, None, a string, NaN, ±inf, an int too large for a
float, or a number out of the argument's range) raises TypeError or
ValueError whose message names that argument, never an abort, an
OverflowError or a NaN result. The number of examples is the hypothesis
profile's (``HYPOTHESIS_PROFILE``, see ``conftest.py``).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import ddmr
from ddmr import controllers, parity, trajectories
from ddmr.can.odometry import odometry_track
from ddmr.experiments.batch import Encoders, Run, run_batch

BURGER = ddmr.Robot.turtlebot3_burger()
GAINS = ddmr.Gains.pole_placement(0.6, 2.0)
REF = trajectories.figure_eight(period=45.0)
SHORT = ddmr.simulate(REF, GAINS, q0=(1.1, 0.8, 0.0), duration=1.0)

# --- values ------------------------------------------------------------------


def floats(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


#: Not a number at all, whatever the argument.
NOT_A_NUMBER = st.sampled_from([None, "1.0", b"1", "nan", 1j, object(), [1.0], {"x": 1.0}])
#: Numbers no argument accepts: not finite, or too large for a float.
NOT_FINITE = st.sampled_from([math.nan, math.inf, -math.inf, 10**400, -(10**400)])
BAD_SCALAR = NOT_A_NUMBER | NOT_FINITE | st.just(True)


def below(x: float) -> st.SearchStrategy[float]:
    """Out of range: at most ``x`` (e.g. ``below(0)`` for an argument > 0)."""
    return st.sampled_from([x, x - 1.0, -1e300]) | floats(-1e6, x)


POSITIVE = floats(1e-3, 1e3)
ANY = floats(-1e3, 1e3)
ZETA = floats(0.05, 1.0)
BAD_ZETA = below(0.0) | floats(1.0 + 1e-9, 1e6)
DTYPE = st.sampled_from(["float64", "float32", np.float64, np.float32])
BAD_DTYPE = st.sampled_from([None, "int32", "float16", np.int64, "f8x", 3, object()])


def rows(cols: int, lo: float = -1e3, hi: float = 1e3) -> st.SearchStrategy[Any]:
    row = st.lists(floats(lo, hi), min_size=cols, max_size=cols)
    return row | st.lists(row, min_size=1, max_size=5)


def bad_rows(cols: int) -> st.SearchStrategy[Any]:
    nan_row = [0.0] * (cols - 1) + [math.nan]
    return st.sampled_from(
        [
            None,
            "abc",
            [["1"] * cols],
            [nan_row],
            [[math.inf] * cols],
            [[1.0] * (cols + 1)],
            [[1.0], [1.0, 2.0]],
            [object()] * cols,
        ]
    )


def sequences(n: int, values: st.SearchStrategy[float] = ANY) -> st.SearchStrategy[Any]:
    items = st.lists(values, min_size=n, max_size=n)
    return items.map(tuple) | items | items.map(np.array)


def bad_sequences(n: int) -> st.SearchStrategy[Any]:
    return st.sampled_from(
        [None, "ab", 1.0, (1.0,) * (n + 1), (1.0,) * (n - 1), (math.nan,) * n, ("1",) * n]
    )


# --- the entry points -------------------------------------------------------------


@dataclass
class Entry:
    """A function, a strategy of good values for each argument, and of bad ones."""

    call: Callable[..., Any]
    good: dict[str, st.SearchStrategy[Any]]
    bad: dict[str, st.SearchStrategy[Any]] = field(default_factory=dict)
    #: Good arguments may still overflow the arithmetic (then a ValueError is
    #: the right answer); only for those whose good ranges cannot rule it out.
    may_overflow: bool = False
    #: Whether a result is acceptable: every number finite, by default.
    check: Callable[[Any], bool] = field(default=lambda out: all_finite(out))


def _burger_rows(cols: int) -> st.SearchStrategy[Any]:
    return rows(cols, -50.0, 50.0)


ROBOTS = st.builds(ddmr.Robot, floats(0.01, 0.5), floats(0.02, 1.0), st.none() | floats(0.1, 100.0))
GAIN_FORMS = st.sampled_from(
    [GAINS, ddmr.Gains.explicit(1.0, 2.0, 3.0), ddmr.Gains.scheduled(0.7, 1.0)]
)
LAWS = GAIN_FORMS | st.sampled_from(list(parity.standard_laws().values()))
TRAJECTORIES = st.sampled_from([REF, *(t for t, _ in parity.standard_trajectories().values())])
ENCODERS = st.builds(Encoders, floats(1, 1e5), floats(0, 3), st.integers(0, 2**64 - 1))
NOT_A_CLASS = st.sampled_from([None, "x", 1.0, (1, 2, 3), object()])
BAD_ROBOT_NUMBER = BAD_SCALAR | below(0.0)

ENTRIES: dict[str, Entry] = {
    "Robot": Entry(
        ddmr.Robot,
        {
            "wheel_radius": POSITIVE,
            "half_track": POSITIVE,
            "max_wheel_speed": st.none() | POSITIVE,
        },
        {
            "wheel_radius": BAD_ROBOT_NUMBER,
            "half_track": BAD_ROBOT_NUMBER,
            "max_wheel_speed": (BAD_SCALAR | below(0.0)).filter(lambda v: v is not None),
        },
    ),
    "Robot.with_wheel_radius": Entry(
        BURGER.with_wheel_radius, {"wheel_radius": POSITIVE}, {"wheel_radius": BAD_ROBOT_NUMBER}
    ),
    "Gains.explicit": Entry(
        ddmr.Gains.explicit,
        {"k1": POSITIVE, "k2": POSITIVE, "k3": POSITIVE},
        {k: BAD_SCALAR | below(0.0) for k in ("k1", "k2", "k3")},
    ),
    "Gains.pole_placement": Entry(
        ddmr.Gains.pole_placement,
        {"zeta": ZETA, "omega_n": floats(0.01, 100.0), "v_min": floats(1e-3, 1.0)},
        {
            "zeta": BAD_SCALAR | BAD_ZETA,
            "omega_n": BAD_SCALAR | below(0.0),
            # None is v_min's default (1 mm/s), not a bad value.
            "v_min": BAD_SCALAR.filter(lambda v: v is not None) | below(0.0),
        },
    ),
    "Gains.scheduled": Entry(
        ddmr.Gains.scheduled,
        {"zeta": ZETA, "g": POSITIVE},
        {"zeta": BAD_SCALAR | BAD_ZETA, "g": BAD_SCALAR | below(0.0)},
    ),
    "Gains.at": Entry(
        lambda gains, v_r, w_r: gains.at(v_r, w_r),
        {"gains": GAIN_FORMS, "v_r": floats(-2, 2), "w_r": floats(-5, 5)},
        {"v_r": BAD_SCALAR, "w_r": BAD_SCALAR},
    ),
    "controllers.linear": Entry(controllers.linear, {"gains": GAIN_FORMS}, {"gains": NOT_A_CLASS}),
    "controllers.kanayama": Entry(
        controllers.kanayama,
        {"kx": POSITIVE, "ky": POSITIVE, "kth": POSITIVE},
        {k: BAD_SCALAR | below(0.0) for k in ("kx", "ky", "kth")},
    ),
    "controllers.ramsete": Entry(
        controllers.ramsete,
        {"b": POSITIVE, "zeta": ZETA},
        {"b": BAD_SCALAR | below(0.0), "zeta": BAD_SCALAR | BAD_ZETA},
    ),
    "controllers.matrix_gain": Entry(
        lambda K: controllers.matrix_gain(K),
        {"K": st.lists(st.lists(ANY, min_size=3, max_size=3), min_size=2, max_size=2)},
        {"K": bad_rows(3) | st.just([[1.0, 2.0, 3.0]])},
    ),
    "controllers.placed": Entry(
        controllers.placed,
        {
            "zeta": floats(0.3, 0.9),
            "omega_n": floats(0.5, 5.0),
            "v_r": floats(0.05, 1.0),
            "w_r": floats(-1.0, 1.0),
        },
        {
            "zeta": BAD_SCALAR | below(0.0),
            "omega_n": BAD_SCALAR | below(0.0),
            "v_r": BAD_SCALAR | st.just(0.0),
            "w_r": BAD_SCALAR,
        },
    ),
    "trajectories.constant": Entry(
        trajectories.constant,
        {"v": ANY, "w": ANY, "start": sequences(3)},
        {"v": BAD_SCALAR, "w": BAD_SCALAR, "start": bad_sequences(3)},
    ),
    "trajectories.line": Entry(
        trajectories.line,
        {"speed": ANY, "heading": ANY, "start": sequences(2)},
        {"speed": BAD_SCALAR, "heading": BAD_SCALAR, "start": bad_sequences(2)},
    ),
    "trajectories.circle": Entry(
        trajectories.circle,
        {
            "radius": POSITIVE,
            "speed": ANY,
            "center": sequences(2),
            "phase": ANY,
            "clockwise": st.booleans(),
        },
        {
            "radius": BAD_SCALAR | below(0.0),
            "speed": BAD_SCALAR,
            "center": bad_sequences(2),
            "phase": BAD_SCALAR,
            "clockwise": st.sampled_from([None, 1, "yes", 0.0]),
        },
    ),
    "trajectories.figure_eight": Entry(
        trajectories.figure_eight,
        {
            "period": POSITIVE,
            "center": sequences(2),
            "amplitude": POSITIVE | sequences(2, POSITIVE),
        },
        {
            "period": BAD_SCALAR | below(0.0),
            "center": bad_sequences(2),
            "amplitude": bad_sequences(2).filter(lambda v: not isinstance(v, float))
            | below(0.0)
            | st.just((1.0, -1.0)),
        },
    ),
    "trajectories.lemniscate": Entry(
        trajectories.lemniscate,
        {"a": POSITIVE, "period": POSITIVE, "center": sequences(2)},
        {
            "a": BAD_SCALAR | below(0.0),
            "period": BAD_SCALAR | below(0.0),
            "center": bad_sequences(2),
        },
    ),
    "Trajectory.sample": Entry(
        lambda trajectory, t: trajectory.sample(t),
        {"trajectory": TRAJECTORIES, "t": floats(0, 1e5)},
        # A list of times is an array of times (sample takes arrays).
        {"t": BAD_SCALAR.filter(lambda v: not isinstance(v, list))},
    ),
    "simulate": Entry(
        ddmr.simulate,
        {
            "trajectory": TRAJECTORIES,
            "law": LAWS,
            "robot": st.none() | ROBOTS,
            "q0": sequences(3, floats(-2, 2)),
            "duration": floats(0.02, 1.0),
            "dt": floats(0.005, 0.02),
            "plant": st.none() | ROBOTS,
            "dtype": DTYPE,
        },
        {
            "trajectory": NOT_A_CLASS,
            "law": NOT_A_CLASS,
            "robot": NOT_A_CLASS.filter(lambda v: v is not None),
            "q0": bad_sequences(3),
            "duration": BAD_SCALAR | below(0.0) | st.just(1e12),
            "dt": BAD_SCALAR | below(0.0) | st.just(1e-15),
            "plant": NOT_A_CLASS.filter(lambda v: v is not None),
            "dtype": BAD_DTYPE,
        },
        may_overflow=True,  # a robot's ten-metre wheels may well overflow float32
    ),
    "Controller": Entry(
        ddmr.Controller,
        {
            "robot": ROBOTS,
            "law": LAWS,
            "trajectory": TRAJECTORIES,
            "dt": floats(0.005, 0.02),
            "dtype": DTYPE,
        },
        {
            "robot": NOT_A_CLASS,
            "law": NOT_A_CLASS,
            "trajectory": NOT_A_CLASS,
            # None is the default period (10 ms), not a bad one.
            "dt": BAD_SCALAR.filter(lambda v: v is not None) | below(0.0),
            # None is the Controller's default dtype (float64), not a bad one.
            "dtype": BAD_DTYPE.filter(lambda v: v is not None),
        },
        check=lambda out: isinstance(out, ddmr.Controller),
    ),
    "Controller.step": Entry(
        lambda pose, t: ddmr.Controller(BURGER, GAINS, REF).step(pose, t),
        {"pose": sequences(3, floats(-2, 2)), "t": floats(0.0, 100.0)},
        # t=None is the controller's own clock, not a bad time.
        {"pose": bad_sequences(3), "t": BAD_SCALAR.filter(lambda v: v is not None)},
        may_overflow=True,
        check=lambda out: all_finite((out.t, *out.q_ref, *out.e, out.wheel.right, out.wheel.left)),
    ),
    "unicycle_rk4": Entry(
        ddmr.unicycle_rk4,
        {
            "q": _burger_rows(3),
            "v": floats(-5, 5),
            "w": floats(-10, 10),
            "dt": floats(1e-4, 0.1),
            "dtype": DTYPE,
        },
        {
            "q": bad_rows(3),
            "v": NOT_A_NUMBER.filter(lambda v: not isinstance(v, list)) | NOT_FINITE,
            "w": NOT_A_NUMBER.filter(lambda v: not isinstance(v, list)) | NOT_FINITE,
            "dt": NOT_A_NUMBER.filter(lambda v: not isinstance(v, list)) | NOT_FINITE | below(0.0),
            "dtype": BAD_DTYPE,
        },
    ),
    "tracking_error": Entry(
        lambda q_ref, q, dtype: ddmr.tracking_error(q_ref, q, dtype),
        {
            "q_ref": st.lists(floats(-50, 50), min_size=3, max_size=3),
            "q": st.lists(floats(-50, 50), min_size=3, max_size=3),
            "dtype": DTYPE,
        },
        {"q_ref": bad_rows(3), "q": bad_rows(3), "dtype": BAD_DTYPE},
    ),
    "wrap_angle": Entry(
        ddmr.wrap_angle,
        {"a": floats(-1e6, 1e6) | st.lists(floats(-1e6, 1e6), max_size=10), "dtype": DTYPE},
        {
            "a": NOT_FINITE
            | st.sampled_from([None, "abc", [["1"]], [math.nan], [[1.0], [1.0, 2.0]], [object()]]),
            "dtype": BAD_DTYPE,
        },
    ),
    "body_to_wheels": Entry(
        ddmr.body_to_wheels,
        {"robot": ROBOTS, "u": _burger_rows(2), "dtype": DTYPE},
        {"robot": NOT_A_CLASS, "u": bad_rows(2), "dtype": BAD_DTYPE},
    ),
    "wheels_to_body": Entry(
        ddmr.wheels_to_body,
        {"robot": ROBOTS, "wheels": _burger_rows(2), "dtype": DTYPE},
        {"robot": NOT_A_CLASS, "wheels": bad_rows(2), "dtype": BAD_DTYPE},
    ),
    "closed_loop_poles": Entry(
        ddmr.closed_loop_poles,
        {"gains": GAIN_FORMS, "v_r": floats(-2, 2), "w_r": floats(-5, 5)},
        {"gains": NOT_A_CLASS, "v_r": BAD_SCALAR, "w_r": BAD_SCALAR},
    ),
    "closed_loop_matrix": Entry(
        ddmr.closed_loop_matrix,
        {"gains": GAIN_FORMS, "v_r": floats(-2, 2), "w_r": floats(-5, 5)},
        {"gains": NOT_A_CLASS, "v_r": BAD_SCALAR, "w_r": BAD_SCALAR},
    ),
    "desired_poles": Entry(
        ddmr.desired_poles,
        {"zeta": ZETA, "omega_n": floats(0.01, 100.0)},
        {"zeta": BAD_SCALAR | below(0.0), "omega_n": BAD_SCALAR | below(0.0) | st.just(1e200)},
    ),
    "metrics": Entry(
        ddmr.metrics.metrics,
        {
            "result": st.just(SHORT),
            "settle_frac": floats(1e-3, 0.999),
            "settle_floor": floats(0, 1),
        },
        {
            "result": NOT_A_CLASS,
            "settle_frac": BAD_SCALAR | below(0.0) | st.just(1.0),
            "settle_floor": BAD_SCALAR | below(-1e-9),
        },
    ),
    # The streaming Odometry class is the CAN binding's (crates/ddmr-py/src/can.rs).
    "odometry_track": Entry(
        odometry_track,
        {
            "robot": ROBOTS,
            "positions": st.lists(
                st.lists(floats(-100, 100), min_size=2, max_size=2), min_size=1, max_size=6
            ),
            "q0": sequences(3, floats(-5, 5)),
            "dtype": DTYPE,
        },
        {"positions": bad_rows(2), "q0": bad_sequences(3), "dtype": BAD_DTYPE},
    ),
    "run_batch": Entry(
        run_batch,
        {
            "runs": st.lists(
                st.builds(
                    Run,
                    TRAJECTORIES,
                    LAWS,
                    ROBOTS,
                    sequences(3, floats(-2, 2)).map(tuple),
                    st.none() | ROBOTS,
                    st.none()
                    | st.builds(Encoders, floats(1, 1e5), floats(0, 3), st.integers(0, 2**64 - 1)),
                ),
                min_size=1,
                max_size=3,
            ),
            "duration": floats(0.02, 1.0),
            "dt": floats(0.005, 0.02),
            "dtype": DTYPE,
            "chunk": st.integers(1, 4),
            "settle_frac": floats(1e-3, 0.999),
            "settle_floor": floats(0, 1),
        },
        {
            "runs": st.sampled_from(
                [
                    None,
                    [],
                    "runs",
                    [object()],
                    [Run(REF, GAINS, BURGER, (0.0, 0.0, math.nan))],
                    [Run(REF, GAINS, None, (0.0, 0.0, 0.0))],  # type: ignore[arg-type]
                    [Run(REF, "gains", BURGER, (0.0, 0.0, 0.0))],  # type: ignore[arg-type]
                    [Run(REF, GAINS, BURGER, (0, 0, 0), encoders=Encoders(seed=-1))],
                    [Run(REF, GAINS, BURGER, (0, 0, 0), encoders=Encoders(seed=2**64))],
                    [Run(REF, GAINS, BURGER, (0, 0, 0), encoders=Encoders(cpr=None))],  # type: ignore[arg-type]
                    [Run(REF, GAINS, BURGER, (0, 0, 0), encoders=Encoders(noise_counts=-1.0))],
                ]
            ),
            "duration": BAD_SCALAR | below(0.0) | st.just(1e12),
            "dt": BAD_SCALAR | below(0.0) | st.just(1e-15),
            "dtype": BAD_DTYPE,
            "chunk": st.sampled_from([0, -1, 1.5, None, "2", True]),
            "settle_frac": BAD_SCALAR | below(0.0) | st.just(1.0),
            "settle_floor": BAD_SCALAR | below(-1e-9),
        },
        may_overflow=True,
        check=lambda out: batch_rows_finite(out),
    ),
    "simulate_batch": Entry(
        ddmr.simulate_batch,
        {
            "starts": st.lists(
                st.lists(floats(-2, 2), min_size=3, max_size=3), min_size=1, max_size=4
            ),
            "trajectory": TRAJECTORIES,
            "law": LAWS,
            "robot": st.none() | ROBOTS,
            "duration": floats(0.02, 1.0),
            "dt": floats(0.005, 0.02),
            "plant": st.none() | ROBOTS,
            "dtype": DTYPE,
            "poses": st.booleans(),
            "workers": st.none() | st.integers(1, 8),
            "settle_frac": floats(1e-3, 0.999),
            "settle_floor": floats(0, 1),
        },
        {
            "starts": bad_rows(3),
            "trajectory": NOT_A_CLASS,
            "law": NOT_A_CLASS,
            "robot": NOT_A_CLASS.filter(lambda v: v is not None),
            "duration": BAD_SCALAR | below(0.0) | st.just(1e12),
            "dt": BAD_SCALAR | below(0.0) | st.just(1e-15),
            "plant": NOT_A_CLASS.filter(lambda v: v is not None),
            "dtype": BAD_DTYPE,
            "poses": st.sampled_from([None, 1, "yes"]),
            "workers": st.sampled_from([0, -1, 1.5, "2", True, 10**30 * -1]),
            "settle_frac": BAD_SCALAR | below(0.0) | st.just(1.0),
            "settle_floor": BAD_SCALAR | below(-1e-9),
        },
        may_overflow=True,
        check=lambda out: batch_result_finite(out),
    ),
}


def batch_result_finite(res: ddmr.BatchResult) -> bool:
    """:func:`batch_rows_finite` of a ``simulate_batch`` result, its final
    poses and errors and (when kept) its poses included."""
    table: dict[str, Any] = {**res.metrics, "error": res.error}
    table |= {"final_pose": res.final_pose, "final_error": res.final_error}
    if res.q is not None:
        table["q"] = res.q
    return batch_rows_finite(table)


def batch_rows_finite(table: dict[str, Any]) -> bool:
    """Every completed run's figures are finite (a settling time may be
    inf: never settled); a run that failed says why in ``error``."""
    ok = [i for i, m in enumerate(table["error"]) if m is None]
    for name, col in table.items():
        if name == "error":
            continue
        vals = np.asarray(col)[ok]
        if name.startswith("settling"):
            vals = vals[~np.isposinf(vals)]
        if not np.isfinite(vals).all():
            return False
    return all(isinstance(m, str) for m in table["error"] if m is not None)


# --- checks ---------------------------------------------------------------------


def all_finite(out: Any) -> bool:
    """Whether every number in a result (arrays, tuples, dicts, ddmr objects) is finite."""
    if out is None or isinstance(out, (bool, str)):
        return True
    if isinstance(out, (int, float, complex, np.number)):
        return bool(np.isfinite(out))
    if isinstance(out, np.ndarray):
        return out.dtype.kind in "bO" or bool(np.isfinite(out).all())
    if isinstance(out, dict):
        return all(all_finite(v) for k, v in out.items() if k != "error")
    if isinstance(out, (list, tuple)):
        return all(all_finite(v) for v in out)
    if isinstance(out, ddmr.SimResult):
        return all(all_finite(getattr(out, f)) for f in ("t", "q", "q_ref", "e", "wheel", "u"))
    if isinstance(out, ddmr.Metrics):
        return all(all_finite(v) for v in vars(out).values() if v != math.inf)
    params = getattr(out, "params", None)
    if params is not None:
        return all_finite(dict(params))
    if isinstance(out, ddmr.Robot):
        return all_finite((out.wheel_radius, out.half_track, out.max_wheel_speed))
    raise AssertionError(f"no finiteness check for {type(out).__name__}")


def names_argument(message: str, name: str) -> bool:
    """The error's subject (what comes before "must", "has", "are too
    large") names the argument, possibly with an index or field after it."""
    subject = re.split(r" must | has | are too large| cannot ", message, maxsplit=1)[0]
    return re.search(rf"(^|[\s,/(]){re.escape(name)}(\b|\[|\.|$)", subject) is not None


@st.composite
def good_call(draw, entry: Entry) -> dict[str, Any]:
    return {k: draw(s) for k, s in entry.good.items()}


@st.composite
def bad_call(draw, entry: Entry) -> tuple[str, dict[str, Any]]:
    kwargs = draw(good_call(entry))
    name = draw(st.sampled_from(sorted(entry.bad)))
    kwargs[name] = draw(entry.bad[name])
    return name, kwargs


@pytest.mark.parametrize("entry", ENTRIES, ids=str)
@given(data=st.data())
def test_good_arguments_give_finite_results(entry, data):
    e = ENTRIES[entry]
    kwargs = data.draw(good_call(e))
    try:
        out = e.call(**kwargs)
    except ValueError as err:
        if not e.may_overflow:
            raise
        # A refused step (SimulationError) or an overflowing result: named,
        # never silently NaN.
        assert "not finite" in str(err) or "too large" in str(err), err
        return
    assert e.check(out), (entry, kwargs, out)


@pytest.mark.parametrize("entry", ENTRIES, ids=str)
@given(data=st.data())
def test_a_bad_argument_is_a_type_or_value_error_naming_it(entry, data):
    e = ENTRIES[entry]
    name, kwargs = data.draw(bad_call(e))
    with pytest.raises((TypeError, ValueError)) as info:
        e.call(**kwargs)
    assert not isinstance(info.value, OverflowError)
    message = str(info.value)
    assert names_argument(message, name), (name, kwargs[name], message)


def test_every_public_callable_of_ddmr_is_under_test():
    public = {n for n in ddmr.__all__ if callable(getattr(ddmr, n))}
    tested = {n.split(".")[0] for n in ENTRIES} | {"Trajectory", "Law", "SimResult", "Metrics"}
    tested |= {"SimulationError", "trajectories", "controllers", "metrics", "Gains"}
    tested |= {"ParameterError"}  # tests/core/test_errors.py
    tested |= {"ControlStep", "WheelPair", "BatchResult"}  # results, not entry points
    assert public <= tested, public - tested


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: ddmr.wrap_angle(None), r"^a must be an array of real numbers, got NoneType"),
        (lambda: ddmr.simulate(REF, GAINS, duration="10"), r"^duration must be a real number"),
        (lambda: ddmr.Robot("0.03", 0.08), r"^wheel_radius must be a real number, got str"),
        (lambda: ddmr.Robot(10**400, 0.08), r"^wheel_radius must be finite"),
        (lambda: ddmr.Gains.explicit(1, 2, None), r"^k3 must be a real number, got NoneType"),
        (lambda: ddmr.Law.linear(3), r"^gains must be a ddmr.Gains, got int"),
        (
            lambda: ddmr.Trajectory.make("constant", v=0.1, w=0.0, start="abc"),
            r"^start must be a sequence of 3",
        ),
        (lambda: trajectories.circle(1, 1, clockwise=1), r"^clockwise must be a bool, got int"),
        (lambda: ddmr.wheels_to_body(BURGER, [["1", "2"]]), r"^wheels must be an array of real"),
        (lambda: ddmr.wrap_angle([1e300], np.float32), r"^a must be finite \(in float32\)"),
    ],
)
def test_the_fault_campaign_cases(call, message):
    with pytest.raises((TypeError, ValueError), match=message):
        call()
