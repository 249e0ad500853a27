"""``run_starts`` (one run template, an (N, 3) array of starts) is ``run_batch`` bit for bit.

``run_starts`` exists for speed: the template is converted once and the
batch is one parallel region. None of that may change a bit, so its table
is compared with ``run_batch``'s over the same runs built one ``Run`` per
start (``run_batch`` itself is checked against ``ddmr.simulate`` run by run
in ``tests/parity/test_batch_parity.py``), field by field, exactly.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ddmr import Gains, Robot, controllers, trajectories
from ddmr.experiments.batch import Run, run_batch, run_starts
from ddmr.metrics import METRIC_NAMES

BURGER = Robot.turtlebot3_burger()
DURATION = 2.0

TEMPLATES = {
    "scheduled, figure-eight": Run(
        trajectories.klancar_figure_eight(), Gains.scheduled(0.9, 85.0), BURGER, (0.0, 0.0, 0.0)
    ),
    "kanayama, limited wheels, plant mismatch": Run(
        trajectories.circle(0.5, 0.15, center=(0.2, -0.1)),
        controllers.kanayama(),
        Robot(0.033, 0.08, 4.0),
        (0.0, 0.0, 0.0),
        plant=BURGER.with_wheel_radius(0.034),
    ),
}


def _starts(n: int) -> np.ndarray:
    rng = np.random.default_rng(19)
    return np.array([1.1, 0.8, 0.0]) + rng.uniform(-0.3, 0.3, size=(n, 3))


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
@pytest.mark.parametrize("name", list(TEMPLATES))
def test_run_starts_is_run_batch_bit_for_bit(name, dtype):
    template = TEMPLATES[name]
    # More runs than a group (16) and than the cores, not a multiple of either.
    starts = _starts(53)
    runs = [dataclasses.replace(template, q0=tuple(float(x) for x in s)) for s in starts]
    want = run_batch(runs, DURATION, dtype=dtype, chunk=20)
    got = run_starts(template, starts, DURATION, dtype=dtype)
    assert list(got) == list(want)
    for field in METRIC_NAMES:
        a, b = np.asarray(got[field]), np.asarray(want[field])
        assert a.dtype == b.dtype and a.shape == b.shape, field
        assert a.tobytes() == b.tobytes(), field
    assert list(got["error"]) == list(want["error"]) == [None] * len(starts)


def test_run_starts_takes_any_array_like_of_rows():
    template = TEMPLATES["scheduled, figure-eight"]
    starts = _starts(3)
    a = run_starts(template, starts, DURATION)
    b = run_starts(template, [list(map(float, s)) for s in starts], DURATION)
    c = run_starts(template, np.asfortranarray(starts), DURATION)
    for field in METRIC_NAMES:
        assert np.asarray(a[field]).tobytes() == np.asarray(b[field]).tobytes()
        assert np.asarray(a[field]).tobytes() == np.asarray(c[field]).tobytes()


@pytest.mark.parametrize(
    ("starts", "message"),
    [
        (np.zeros(3), r"starts must be an \(N, 3\) array"),
        (np.zeros((4, 2)), r"starts must be an \(N, 3\) array"),
        (np.zeros((0, 3)), r"starts must be an \(N, 3\) array of numbers with N >= 1"),
        ("1, 2, 3", r"starts must be an \(N, 3\) array"),
        ([[1.0, "a", 2.0]], r"starts must be an \(N, 3\) array"),
        (np.array([[0.0, 0.0, 0.0], [1.0, np.nan, 0.0]]), r"starts\[1\] must be finite"),
        (np.array([[np.inf, 0.0, 0.0]]), r"starts\[0\] must be finite"),
    ],
)
def test_run_starts_refuses_bad_starts_naming_them(starts, message):
    with pytest.raises(ValueError, match=message):
        run_starts(TEMPLATES["scheduled, figure-eight"], starts, DURATION)


def test_run_starts_checks_the_template_and_the_duration():
    with pytest.raises(TypeError, match=r"runs\[0\]"):
        run_starts(object(), _starts(2), DURATION)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="duration"):
        run_starts(TEMPLATES["scheduled, figure-eight"], _starts(2), -1.0)
