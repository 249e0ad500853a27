"""Typed errors: what reaches Python when the core, the binding or a Python
check refuses something, and what a refused simulation step keeps.

The expected fields come from the API's documented rules (a wheel radius is
finite and > 0, ζ lies in (0, 1], a pose must be finite), not from what the
library happens to print; the message stays the sentence users read.
"""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import ddmr
from ddmr import Gains, ParameterError, Robot, SimulationError, checks, reference, trajectories
from ddmr.parity.compare import error_fields

LINE = trajectories.line(0.1)

#: Values that are not finite and > 0: zero, negatives, NaN and infinities.
not_positive = st.floats(max_value=0.0) | st.sampled_from([math.nan, math.inf, -math.inf])


def same_value(a: object, b: object) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a):
        return math.isnan(b)
    return a == b


def assert_fields(e: BaseException, name: str, allowed: str, value: object) -> None:
    assert type(e) is ParameterError, type(e)
    assert isinstance(e, ValueError)
    assert (e.name, e.allowed) == (name, allowed), (e.name, e.allowed, str(e))
    assert same_value(e.value, value), (e.value, value)
    row = f"row {e.row}: " if e.row is not None else ""
    assert str(e).startswith(f"{row}{name} "), str(e)


# The core's Error::InvalidParameter, through the binding.


@given(not_positive)
def test_a_core_range_error_carries_name_range_and_value(r):
    with pytest.raises(ParameterError) as info:
        Robot(r, 0.08)
    assert_fields(info.value, "wheel_radius", "finite and > 0", r)
    assert info.value.row is None


@given(st.floats(min_value=1.0, exclude_min=True, allow_infinity=False) | st.floats(max_value=0.0))
def test_zeta_outside_its_interval_is_named_with_the_interval(zeta):
    with pytest.raises(ParameterError) as info:
        Gains.pole_placement(zeta, 2.0)
    assert_fields(info.value, "zeta", "in (0, 1]", zeta)


@given(not_positive)
def test_half_track_is_checked_by_the_core(half_track):
    with pytest.raises(ParameterError) as info:
        Robot(0.033, half_track)
    assert_fields(info.value, "half_track", "finite and > 0", half_track)


def test_a_float32_run_reports_the_value_it_refused_in_float32():
    # 1e-50 is > 0 in float64 but 0 once rounded to float32: the core refuses
    # the rounded value, widened back to f64.
    robot = Robot(0.033, 1e-50)
    with pytest.raises(ParameterError) as info:
        ddmr.simulate(LINE, Gains.explicit(1, 1, 1), robot, dtype=np.float32)
    assert_fields(info.value, "half_track", "finite and > 0", 0.0)


# The core's Error::NonFinite: runtime inputs, which keep no value.


@given(st.floats(1e307, 1.7e308), st.floats(-1e3, -2.0))
def test_an_overflowing_command_is_a_parameter_error_without_a_value(k1, x):
    # k1·e1 with e1 = 0 - x ≥ 2 m overflows f64: the core refuses the step.
    ctl = ddmr.Controller(Robot.turtlebot3_burger(), Gains.explicit(k1, 1.0, 1.0), LINE)
    with pytest.raises(ParameterError) as info:
        ctl.step((x, 0.0, 0.0), 0.0)
    assert_fields(info.value, "wheel-speed command", "finite", None)


@given(st.integers(1, 12), st.data())
def test_a_refused_row_of_a_batch_names_its_row(n, data):
    ctl = ddmr.Controller(Robot.turtlebot3_burger(), Gains.pole_placement(0.6, 2.0), LINE)
    poses = np.zeros((n, 3))
    i = data.draw(st.integers(0, n - 1))
    poses[i, data.draw(st.integers(0, 2))] = math.nan
    with pytest.raises(ParameterError) as info:
        ctl.step_many(poses, np.arange(n) * 0.01)
    assert_fields(info.value, "measured pose", "finite", None)
    assert info.value.row == i
    assert str(info.value).startswith(f"row {i}: measured pose is not finite")


# The binding's own argument checks and the Python checks: the same class.


@given(st.integers(0, 2), st.sampled_from([math.nan, math.inf, -math.inf]))
def test_the_binding_argument_checks_raise_parameter_error(i, bad):
    start = [0.0, 0.0, 0.0]
    start[i] = bad
    with pytest.raises(ParameterError) as info:
        ddmr.Trajectory.make("constant", v=0.1, w=0.0, start=start)
    e = info.value
    assert (e.name, e.allowed) == ("start", "a sequence of 3 finite numbers")
    assert e.value == start
    with pytest.raises(ParameterError) as info:
        Robot(10**400 * (i + 1), 0.08)
    assert_fields(info.value, "wheel_radius", "finite (fit in a float)", 10**400 * (i + 1))


@given(not_positive)
def test_the_python_checks_raise_parameter_error(x):
    with pytest.raises(ParameterError) as info:
        checks.positive("speed", x)
    assert_fields(info.value, "speed", "finite and > 0", x)
    with pytest.raises(ParameterError) as info:
        ddmr.simulate(trajectories.line(0.1), Gains.explicit(1, 1, 1), dt=x)
    assert_fields(info.value, "dt", "finite and > 0", x)


def test_a_huge_int_and_a_bad_tuple_keep_the_object_given():
    with pytest.raises(ParameterError) as info:
        checks.real("v", 10**400)
    assert (info.value.name, info.value.value) == ("v", 10**400)
    q0 = (0.0, "x", 0.0)
    with pytest.raises(ParameterError) as info:
        ddmr.simulate(trajectories.line(0.1), Gains.explicit(1, 1, 1), q0=q0)
    assert_fields(info.value, "q0", "a sequence of 3 finite numbers", q0)


def test_wrong_types_stay_type_errors():
    with pytest.raises(TypeError) as info:
        checks.real("v", "1.0")
    assert not isinstance(info.value, ParameterError)


def test_fields_survive_pickling():
    with pytest.raises(ParameterError) as info:
        Robot(-1.0, 0.08)
    again = pickle.loads(pickle.dumps(info.value))
    assert type(again) is ParameterError
    assert (str(again), again.fields) == (str(info.value), info.value.fields)


# The reference twin refuses with the same fields as the core.


@pytest.mark.parametrize(
    ("kwargs", "name", "allowed"),
    [
        ({"dt": -1.0}, "dt", "finite and > 0"),
        ({"robot": Robot(1e-300, 0.1, None), "dtype": np.float32}, "wheel_radius", None),
        ({"law": Gains.scheduled(1e-50, 1.0), "dtype": np.float32}, "zeta", "in (0, 1]"),
        ({"q0": (1e39, 0.0, 0.0), "dtype": np.float32}, "q0.x", "finite"),
    ],
)
def test_the_reference_refuses_with_the_fields_of_the_core(kwargs, name, allowed):
    args = {
        "trajectory": trajectories.line(0.1),
        "law": Gains.explicit(1.0, 1.0, 1.0),
        "duration": 1.0,
        **kwargs,
    }
    with pytest.raises(ParameterError) as core:
        ddmr.simulate(**args)
    with pytest.raises(ParameterError) as ref:
        reference.simulate(**args)
    assert core.value.name == name
    assert allowed is None or core.value.allowed == allowed
    assert error_fields(core.value) == error_fields(ref.value)


# SimulationError, raised by the binding with the part of the run before it.


def _runaway(speed: float, k1: float, dtype: object) -> dict:
    # A reference that runs away at `speed` with a large e1 gain: the
    # commanded wheel speed overflows a few steps in.
    return dict(
        trajectory=trajectories.line(speed, 0.0),
        law=Gains.explicit(k1, 1.0, 1.0),
        robot=Robot(0.033, 0.08, None),
        duration=1.0,
        dt=0.01,
        dtype=dtype,
    )


@given(
    st.sampled_from([np.float64, np.float32]),
    st.floats(1.0, 1e6),
    st.floats(1e3, 1e12),
)
def test_a_refused_step_keeps_exactly_the_prefix_of_the_run(dtype, scale, k1):
    big = (1e300 if dtype is np.float64 else 1e36) / scale
    args = _runaway(big, k1, dtype)
    try:
        ddmr.simulate(**args)
    except SimulationError as e:
        err = e
    else:  # this draw never overflows: nothing to check
        return
    assert isinstance(err, ValueError)
    assert str(err).startswith(f"step {err.step}: ")
    assert err.error.fields == ("wheel-speed command", "finite", None, None)
    assert isinstance(err.result, ddmr.SimResult)
    assert len(err.result) == err.step
    # Truth: the same run stopped one sample short of the refused step
    # completes, and the partial result is it, bit for bit.
    if err.step >= 2:
        full = ddmr.simulate(**{**args, "duration": (err.step - 1) * 0.01})
        assert len(full) == err.step
        for name in ("t", "q", "q_ref", "u_ref", "e", "u_cmd", "wheel", "u", "saturated"):
            np.testing.assert_array_equal(getattr(err.result, name), getattr(full, name), name)
    # And the NumPy reference stops at the same step with the same fields.
    with pytest.raises(SimulationError) as ref:
        reference.simulate(**args)
    assert error_fields(ref.value) == error_fields(err)
    np.testing.assert_array_equal(ref.value.result.q, err.result.q)


def test_simulation_error_is_importable_from_where_it_was():
    from ddmr.simulation import SimulationError as old

    assert old is SimulationError is ddmr.errors.SimulationError


def test_parity_tells_refusals_apart_by_their_fields_not_their_words():
    def e(value: object, message: str = "m", row: int | None = None) -> ParameterError:
        return ParameterError(message, "dt", "finite and > 0", value, row)

    # Rust prints -1 where Python prints -1.0: the words may differ.
    assert error_fields(e(-1.0, "dt must be finite and > 0, got -1")) == error_fields(
        e(-1.0, "dt must be finite and > 0, got -1.0")
    )
    assert error_fields(e(math.nan)) == error_fields(e(math.nan))
    assert error_fields(e(-1.0)) != error_fields(e(-2.0))
    assert error_fields(e(-1.0)) != error_fields(e(-1.0, row=3))
    assert error_fields(e(-1.0)) != error_fields(ValueError("dt must be finite and > 0, got -1"))
