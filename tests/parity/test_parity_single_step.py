"""Single-step parity: every core primitive against its reference twin, bit for bit.

Hypothesis draws batches of rows (poses, references, errors, speeds, times)
together with robots, gains and trajectories, in float64 and float32, mixing
ordinary values with the edges where a reordered or widened operation shows:
headings next to ±π and its odd multiples, v_r at ±0, subnormal or negative,
wheel speeds far above the limit (saturation), huge and tiny magnitudes.
Every component of every output is compared as uint64/uint32.
"""

from __future__ import annotations

import kind_strategies
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import ddmr
from ddmr import parity

DTYPES = ("float64", "float32")
SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _width(dtype: str) -> int:
    return 64 if dtype == "float64" else 32


def floats(lo: float, hi: float, dtype: str) -> st.SearchStrategy[float]:
    """Floats in [lo, hi] representable in ``dtype`` (bounds rounded to it)."""
    t = np.dtype(dtype).type
    return st.floats(float(t(lo)), float(t(hi)), width=_width(dtype))


def edge_values(dtype: str) -> list[float]:
    """Values where operation order and wrapping matter most."""
    t = np.dtype(dtype).type
    pi = t(np.pi)
    out = [0.0, -0.0]
    for base in (pi, -pi, t(3) * pi, t(-3) * pi, t(2) * pi):
        out += [base, np.nextafter(base, t(np.inf)), np.nextafter(base, t(-np.inf))]
    fi = np.finfo(t)
    out += [fi.smallest_subnormal, -fi.smallest_subnormal, fi.tiny, 1e-30, -1e-30]
    out += [fi.max / 8, -fi.max / 8, 1e15, -1e15]
    return [float(t(x)) for x in out]


def values(dtype: str, scale: float = 10.0) -> st.SearchStrategy[float]:
    """Ordinary values in ±scale, any finite value, and the edge values."""
    return st.one_of(
        floats(-scale, scale, dtype),
        st.floats(allow_nan=False, allow_infinity=False, width=_width(dtype)),
        st.sampled_from(edge_values(dtype)),
    )


def batch(dtype: str, cols: int | None, scale: float = 10.0) -> st.SearchStrategy[np.ndarray]:
    shape = st.integers(1, 24).map(lambda n: (n,) if cols is None else (n, cols))
    return hnp.arrays(np.dtype(dtype), shape, elements=values(dtype, scale))


def angles(dtype: str) -> st.SearchStrategy[float]:
    """Headings near ±π (where e3 wraps) and anywhere else."""
    near_pi = floats(3.1415, 3.1417, dtype) | floats(-3.1417, -3.1415, dtype)
    return st.one_of(near_pi, floats(-1e4, 1e4, dtype), st.sampled_from(edge_values(dtype)))


def poses(dtype: str, n: int) -> st.SearchStrategy[np.ndarray]:
    xy = floats(-100, 100, dtype) | values(dtype)
    return hnp.arrays(np.dtype(dtype), (n, 3), elements=st.one_of(xy, angles(dtype)))


def v_refs(dtype: str, n: int) -> st.SearchStrategy[np.ndarray]:
    """Reference speeds: around 0 on both sides (the |v_r| guard), negative, ordinary."""
    small = floats(-1e-3, 1e-3, dtype)
    return hnp.arrays(
        np.dtype(dtype), (n,), elements=st.one_of(small, floats(-2, 2, dtype), values(dtype))
    )


pos = st.floats(1e-3, 1e3)
any_pos = st.floats(min_value=1e-300, max_value=1e300)  # may fail validation in f32
zetas = st.floats(1e-3, 1.0)

robots = st.builds(
    ddmr.Robot, pos | any_pos, pos | any_pos, st.none() | st.floats(1e-2, 100.0) | any_pos
)
coords = st.floats(-100, 100)
# Every kind of the core, from its description (a new kind is drawn here as
# soon as the core describes it).
gains = st.one_of(*kind_strategies.GAIN_FORMS.values())
laws = st.one_of(*kind_strategies.LAWS.values())
trajectories = st.one_of(
    *(s for k, s in kind_strategies.TRAJECTORIES.items() if k in parity.ANALYTIC_KINDS)
)


def times(dtype: str, n: int) -> st.SearchStrategy[np.ndarray]:
    t = st.one_of(floats(0, 600, dtype), floats(0, 1e6, dtype), st.just(0.0))
    return hnp.arrays(np.dtype(dtype), (n,), elements=t)


def assert_identical(c: parity.Comparison) -> None:
    assert c.comparisons > 0
    assert c.identical, str(c)


dtypes = st.sampled_from(DTYPES)


@SETTINGS
@given(dtypes, st.data())
def test_wrap_angle(dtype, data):
    a = data.draw(batch(dtype, None, 20.0) | hnp.arrays(np.dtype(dtype), 8, elements=angles(dtype)))
    assert_identical(parity.check_primitive("wrap_angle", dtype, a=a))


@SETTINGS
@given(dtypes, st.integers(1, 16), st.data())
def test_tracking_error(dtype, n, data):
    q_ref, q = data.draw(poses(dtype, n)), data.draw(poses(dtype, n))
    assert_identical(parity.check_primitive("tracking_error", dtype, q_ref=q_ref, q=q))


@SETTINGS
@given(dtypes, st.integers(1, 16), st.data())
def test_unicycle_rk4(dtype, n, data):
    q = data.draw(poses(dtype, n))
    u = data.draw(hnp.arrays(np.dtype(dtype), (n, 2), elements=values(dtype, 5.0)))
    dt = data.draw(
        hnp.arrays(np.dtype(dtype), (n,), elements=floats(1e-6, 1.0, dtype) | values(dtype))
    )
    assert_identical(parity.check_primitive("unicycle_rk4", dtype, q=q, u=u, dt=dt))


@SETTINGS
@given(dtypes, robots, st.data())
def test_body_to_wheels(dtype, robot, data):
    x = data.draw(batch(dtype, 2, 5.0))
    assert_identical(parity.check_primitive("body_to_wheels", dtype, robot=robot, x=x))


@SETTINGS
@given(dtypes, robots, st.data())
def test_wheels_to_body(dtype, robot, data):
    x = data.draw(batch(dtype, 2, 50.0))
    assert_identical(parity.check_primitive("wheels_to_body", dtype, robot=robot, x=x))


@SETTINGS
@given(dtypes, robots, st.data())
def test_saturate(dtype, robot, data):
    wheels = data.draw(batch(dtype, 2, 200.0))
    c = parity.check_primitive("saturate", dtype, robot=robot, wheels=wheels)
    assert_identical(c)


@SETTINGS
@given(dtypes, gains, st.integers(1, 16), st.data())
def test_gains_at(dtype, g, n, data):
    v_r, w_r = data.draw(v_refs(dtype, n)), data.draw(v_refs(dtype, n))
    assert_identical(parity.check_primitive("gains_at", dtype, gains=g, v_r=v_r, w_r=w_r))


@SETTINGS
@given(dtypes, laws, st.integers(1, 16), st.data())
def test_law_command(dtype, law, n, data):
    e = data.draw(poses(dtype, n))
    v_r, w_r = data.draw(v_refs(dtype, n)), data.draw(v_refs(dtype, n))
    c = parity.check_primitive("law_command", dtype, law=law, e=e, v_r=v_r, w_r=w_r)
    assert_identical(c)


@SETTINGS
@given(dtypes, trajectories, st.integers(1, 16), st.data())
def test_trajectory_sample(dtype, traj, n, data):
    t = data.draw(times(dtype, n))
    assert_identical(parity.check_primitive("trajectory_sample", dtype, trajectory=traj, t=t))


@SETTINGS
@given(dtypes, robots, laws, trajectories, st.floats(1e-4, 1.0), st.integers(1, 12), st.data())
def test_controller_step(dtype, robot, law, traj, dt, n, data):
    q = data.draw(poses(dtype, n))
    t = data.draw(times(dtype, n))
    if data.draw(st.booleans()):  # a refused row: the same error on both sides
        i = data.draw(st.integers(0, n - 1))
        q[i, data.draw(st.integers(0, 2))] = data.draw(st.sampled_from([np.nan, np.inf, -np.inf]))
    c = parity.check_primitive(
        "controller_step", dtype, robot=robot, law=law, trajectory=traj, dt=dt, q=q, t=t
    )
    assert_identical(c)


@SETTINGS
@given(dtypes, robots, st.integers(1, 40), st.data())
def test_odometry_track(dtype, robot, n, data):
    q0 = data.draw(st.tuples(coords, coords, st.floats(-10, 10)))
    step = floats(-0.2, 0.2, dtype) | values(dtype, 1.0)
    increments = data.draw(hnp.arrays(np.dtype(dtype), (n, 2), elements=step))
    origin = data.draw(hnp.arrays(np.dtype(dtype), 2, elements=values(dtype, 1e3)))
    with np.errstate(all="ignore"):
        positions = (origin + np.cumsum(increments, axis=0)).astype(dtype)
    if data.draw(st.booleans()):  # a refused row: the same error on both sides
        i = data.draw(st.integers(0, n - 1))
        positions[i, data.draw(st.integers(0, 1))] = data.draw(st.sampled_from([np.nan, np.inf]))
    c = parity.check_primitive("odometry_track", dtype, robot=robot, q0=q0, positions=positions)
    assert_identical(c)


@SETTINGS
@given(dtypes, st.integers(0, 63), st.integers(1, 12), st.data())
def test_can_set_input_vel(dtype, node, n, data):
    speeds = st.floats(-1e3, 1e3) | st.floats(allow_nan=False) | st.sampled_from(edge_values(dtype))
    w = data.draw(hnp.arrays(np.float64, n, elements=speeds))
    torque = data.draw(hnp.arrays(np.float64, n, elements=st.floats(-10, 10)))
    c = parity.check_primitive(
        "can_set_input_vel", dtype, node=node, wheel_rad_s=w, torque_ff=torque
    )
    assert_identical(c)


# Deterministic edge cases that must be among those checked, whatever hypothesis draws.


@pytest.mark.parametrize("dtype", DTYPES)
def test_wrap_angle_edges(dtype):
    a = np.array([*edge_values(dtype), np.inf, -np.inf, np.nan], dtype)
    assert_identical(parity.check_primitive("wrap_angle", dtype, a=a))
    # The core maps non-finite angles to NaN; the public API refuses them.
    assert np.isnan(ddmr._core.wrap_angle(a[-3:], dtype)).all()
    with pytest.raises(ValueError, match=r"^a must be finite"):
        ddmr.wrap_angle(a[-3:], dtype=dtype)
    # The in-range fast path returns (−π, π] bit for bit, π itself included.
    t = np.dtype(dtype).type
    inside = np.array([t(np.pi), np.nextafter(-t(np.pi), t(0)), t(0), t(-1)], dtype)
    np.testing.assert_array_equal(
        parity.bits(ddmr.wrap_angle(inside, dtype=dtype)), parity.bits(inside)
    )


@pytest.mark.parametrize("dtype", DTYPES)
def test_gains_guard_and_sign_edges(dtype):
    t = np.dtype(dtype).type
    v = np.array([0.0, -0.0, 1e-4, -1e-4, 1e-3, -1e-3, 5e-3, -2.0, 1e-45], dtype)
    w = np.array([0.0, 1.0, -1.0, 0.5, 0.0, 3.0, -0.2, 0.1, 0.0], dtype)
    e = np.tile(np.array([0.3, -0.2, 3.1], dtype), (len(v), 1))
    for g in (ddmr.Gains.pole_placement(0.6, 2.0), ddmr.Gains.scheduled(0.9, 85.0)):
        assert_identical(parity.check_primitive("gains_at", dtype, gains=g, v_r=v, w_r=w))
        assert_identical(parity.check_primitive("law_command", dtype, law=g, e=e, v_r=v, w_r=w))
    # sign(±0) = 0 switches the e2 term off: ω = ω_r + k3·e3 exactly.
    u = ddmr._core.law_command(ddmr.Gains.explicit(1.0, 5.0, 2.0), e[:2], v[:2], w[:2], dtype)
    assert np.all(u[:, 1] == w[:2] + t(2.0) * e[:2, 2])


@pytest.mark.parametrize("dtype", DTYPES)
def test_saturation_active_edges(dtype):
    robot = ddmr.Robot.turtlebot3_burger()
    lim = np.dtype(dtype).type(robot.max_wheel_speed)
    wheels = np.array(
        [[lim, -lim], [np.nextafter(lim, np.inf), 0], [100, 50], [-100, 99], [0, -0.0], [7, 7]],
        dtype,
    )
    c = parity.check_primitive("saturate", dtype, robot=robot, wheels=wheels)
    assert_identical(c)
    _, flags = ddmr._core.saturate(robot, wheels, dtype)
    assert flags == [False, True, True, True, False, True]


@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("seed", range(5))
def test_random_rows_of_every_primitive(dtype, seed):
    # Wide sweeps (one in ten values an edge case) alongside hypothesis's
    # small, shrinkable batches: what `ddmr parity` runs, with more rows.
    rng = np.random.default_rng(seed)
    cases = parity.random_cases(rng, 2000, dtype)
    assert {name for name, _ in cases} == set(parity.PRIMITIVES)
    kinds = [ddmr.laws.kind_of(kw["law"]) for name, kw in cases if name == "law_command"]
    assert kinds == ddmr._core.law_kinds()
    for name, kwargs in cases:
        c = parity.check_primitive(name, dtype, **kwargs)
        assert c.steps == 2000, c
        assert_identical(c)
