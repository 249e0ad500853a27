"""``ddmr.simulate_batch`` is ``ddmr.simulate`` run by run, bit for bit.

The batch exists for speed (one set-up checked once, one parallel region on
a persistent pool); none of that may change a bit. Every array it returns is
compared with what ``ddmr.simulate`` gives for the same start, with the NumPy
reference (``ddmr.reference``) for a few runs, and with itself on one and
two worker threads, exactly (as bytes, so that NaN and -0.0 count).
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import ddmr
from ddmr import Gains, Robot, controllers, reference, trajectories
from ddmr.metrics import METRIC_NAMES

BURGER = Robot.turtlebot3_burger()
DURATION = 1.5

SETUPS = {
    "scheduled, figure-eight": dict(
        trajectory=trajectories.klancar_figure_eight(),
        law=Gains.scheduled(0.9, 85.0),
        robot=Robot(0.033, 0.08),
    ),
    "kanayama, limited wheels, plant mismatch": dict(
        trajectory=trajectories.circle(0.5, 0.15, center=(0.2, -0.1)),
        law=controllers.kanayama(),
        robot=Robot(0.033, 0.08, 4.0),
        plant=BURGER.with_wheel_radius(0.034),
    ),
}


def _same(a: object, b: object) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def _alone(setup: dict, start: np.ndarray, dtype: object) -> ddmr.SimResult:
    kw = {k: v for k, v in setup.items() if k != "plant"}
    return ddmr.simulate(
        **kw,
        q0=tuple(float(x) for x in start),
        duration=DURATION,
        plant=setup.get("plant"),
        dtype=dtype,
    )


def _check_against_simulate(setup: dict, starts: np.ndarray, dtype: object) -> None:
    got = ddmr.simulate_batch(starts, **setup, duration=DURATION, dtype=dtype, poses=True)
    assert len(got) == len(starts) and got.error == [None] * len(starts)
    assert got.q is not None
    for i, s in enumerate(starts):
        want = _alone(setup, s, dtype)
        assert _same(got.t, want.t)
        assert _same(got.q[i], want.q), i
        assert _same(got.final_pose[i], want.q[-1]), i
        assert _same(got.final_error[i], want.e[-1]), i
        m = want.metrics()
        for name in METRIC_NAMES:
            assert _same(got.metrics[name][i], np.float64(getattr(m, name))), (i, name)


poses = hnp.arrays(
    np.float64,
    st.tuples(st.integers(1, 24), st.just(3)),
    elements=st.floats(-1.5, 1.5, allow_nan=False, allow_subnormal=False),
)


@settings(max_examples=15, deadline=None)
@given(
    starts=poses, name=st.sampled_from(list(SETUPS)), dtype=st.sampled_from(["float64", "float32"])
)
def test_every_run_is_simulate_bit_for_bit(starts, name, dtype):
    _check_against_simulate(SETUPS[name], starts, dtype)


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_poses_are_the_numpy_reference_bit_for_bit(dtype):
    setup = SETUPS["scheduled, figure-eight"]
    starts = np.array([[1.1, 0.8, 0.0], [0.9, 1.0, -0.4], [1.3, 0.6, 3.0]])
    got = ddmr.simulate_batch(starts, **setup, duration=DURATION, dtype=dtype, poses=True)
    assert got.q is not None
    for i, s in enumerate(starts):
        want = reference.simulate(
            setup["trajectory"],
            setup["law"],
            setup["robot"],
            q0=tuple(s),
            duration=DURATION,
            dtype=dtype,
        )
        assert _same(got.q[i], want.q), i
        assert _same(got.final_error[i], want.e[-1]), i


def test_one_worker_or_two_give_the_same_bits():
    setup = SETUPS["kanayama, limited wheels, plant mismatch"]
    # More runs than a group (16), not a multiple of it nor of the workers.
    starts = np.array([1.1, 0.8, 0.0]) + np.random.default_rng(19).uniform(-0.3, 0.3, (53, 3))
    runs = {
        w: ddmr.simulate_batch(starts, **setup, duration=DURATION, poses=True, workers=w)
        for w in (1, 2, None, 500)
    }
    one = runs[1]
    for w, r in runs.items():
        assert r.q is not None and one.q is not None
        assert _same(r.q, one.q), w
        assert _same(r.final_error, one.final_error), w
        for name in METRIC_NAMES:
            assert _same(r.metrics[name], one.metrics[name]), (w, name)


def test_without_poses_there_is_no_q_and_the_rest_is_unchanged():
    setup = SETUPS["scheduled, figure-eight"]
    starts = np.array([[1.1, 0.8, 0.0], [1.0, 0.7, 0.1]])
    a = ddmr.simulate_batch(starts, **setup, duration=DURATION)
    b = ddmr.simulate_batch(starts, **setup, duration=DURATION, poses=True)
    assert a.q is None
    assert _same(a.final_pose, b.final_pose) and _same(a.final_error, b.final_error)
    for name in METRIC_NAMES:
        assert _same(a.metrics[name], b.metrics[name]), name
    assert a.row(1).iae_position == a.metrics["iae_position"][1]


def test_a_run_the_core_stops_fails_alone():
    # A start at 1.7e308 m: the law's command overflows and the core refuses the step.
    setup = SETUPS["scheduled, figure-eight"]
    starts = np.array([[1.1, 0.8, 0.0], [1.7e308, 0.0, 0.0], [1.0, 0.7, 0.1]])
    got = ddmr.simulate_batch(starts, **setup, duration=DURATION, poses=True)
    assert got.error[0] is None and got.error[2] is None
    assert isinstance(got.error[1], str) and got.error[1]
    assert got.q is not None
    assert np.isnan(got.q[1, -1]).all() and np.isnan(got.final_error[1]).all()
    assert math.isnan(got.metrics["final_position"][1])
    with pytest.raises(ddmr.SimulationError):
        _alone(setup, starts[1], np.float64)
    _check_against_simulate(setup, starts[[0, 2]], np.float64)


SETUP = SETUPS["scheduled, figure-eight"]
GOOD = np.zeros((2, 3))


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"starts": np.zeros(3)}, ValueError, r"^starts must be an \(N, 3\) array"),
        ({"starts": np.zeros((0, 3))}, ValueError, r"^starts must be an \(N, 3\) .* N >= 1"),
        ({"starts": [[0.0, "a", 0.0]]}, ValueError, r"^starts must be an \(N, 3\) array"),
        (
            {"starts": [[0.0, 0.0, 0.0], [0, math.nan, 0]]},
            ValueError,
            r"^starts\[1\] must be finite",
        ),
        ({"duration": -1.0}, ValueError, r"^duration"),
        ({"duration": 1e9}, ValueError, r"^duration/dt must give between 1 and"),
        ({"dt": 0.0}, ValueError, r"^dt"),
        ({"workers": 0}, ValueError, r"^workers must be an int >= 1 or None, got 0"),
        ({"workers": -3}, ValueError, r"^workers must be an int >= 1"),
        ({"workers": 1.5}, TypeError, r"^workers must be an int >= 1 or None, got float"),
        ({"workers": True}, TypeError, r"^workers must be an int"),
        ({"poses": 1}, TypeError, r"^poses must be a bool"),
        ({"dtype": np.int32}, ValueError, r"dtype"),
        ({"trajectory": "line"}, TypeError, r"^trajectory must be a ddmr.Trajectory"),
        ({"law": None}, TypeError, r"^law must be a ddmr.Gains or a ddmr.Law"),
        ({"robot": 3}, TypeError, r"^robot must be a ddmr.Robot or None"),
        ({"plant": 3}, TypeError, r"^plant must be a ddmr.Robot or None"),
        ({"settle_frac": 2.0}, ValueError, r"^settle_frac"),
    ],
)
def test_bad_input_is_refused_naming_the_argument(kwargs, error, message):
    args = {"starts": GOOD, **SETUP, "duration": DURATION, **kwargs}
    with pytest.raises(error, match=message):
        ddmr.simulate_batch(**args)


def test_a_start_heading_beyond_two_pi_warns_once_naming_its_row():
    starts = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 45.0], [0.0, 0.0, 90.0]])
    with pytest.warns(UserWarning, match=r"^starts\[1, 2\] \(heading\) = 45.0 rad") as w:
        ddmr.simulate_batch(starts, **SETUP, duration=0.1)
    assert len([x for x in w if issubclass(x.category, UserWarning)]) == 1


def test_the_docstring_example_holds():
    import doctest

    import ddmr.batch

    r = doctest.testmod(ddmr.batch)
    assert r.attempted >= 5 and r.failed == 0


FORK_CHILD = """
import os, numpy as np, ddmr
args = (ddmr.trajectories.klancar_figure_eight(), ddmr.Gains.scheduled(0.9, 85.0))
starts = np.array([1.1, 0.8, 0.0]) + np.linspace(-0.2, 0.2, 24)[:, None]
a = ddmr.simulate_batch(starts, *args, duration=1.0)  # the parent's pool now exists
pid = os.fork()
if pid == 0:
    b = ddmr.simulate_batch(starts, *args, duration=1.0, poses=True)
    os._exit(0 if b.final_pose.tobytes() == a.final_pose.tobytes() else 3)
_, status = os.waitpid(pid, 0)
print(os.waitstatus_to_exitcode(status))
"""


def test_a_forked_child_runs_its_own_batches():
    # The child inherits the parent's pool but not its threads; were it to
    # wait on them, this would time out.
    out = subprocess.run(
        [sys.executable, "-c", FORK_CHILD], capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "0", out.stdout + out.stderr


def test_per_run_plants_and_encoder_seeds_are_checked_naming_them():
    from ddmr.batch import run_checked

    setup = SETUPS["scheduled, figure-eight"]
    args = (setup["trajectory"], setup["law"], setup["robot"], None, 100, 0.01, "float64")
    with pytest.raises(ValueError, match=r"^row 1: wheel_radius must be"):
        run_checked(GOOD, *args, plants=np.array([[0.033, 0.08], [-0.033, 0.08]]))
    with pytest.raises(ValueError, match=r"^plants has 3 rows but starts has 2"):
        run_checked(GOOD, *args, plants=np.full((3, 2), 0.05))
    with pytest.raises(ValueError, match=r"^encoder_seeds needs a template with encoders"):
        run_checked(GOOD, *args, encoder_seeds=np.zeros(2, dtype=np.uint64))
    with pytest.raises(ValueError, match=r"^encoder_seeds has 1 rows but starts has 2"):
        run_checked(GOOD, *args, encoder=(4096.0, 1.0), encoder_seeds=np.zeros(1, dtype=np.uint64))
