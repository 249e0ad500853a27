"""Whole-run parity: ``ddmr.simulate`` against ``ddmr.reference``, bit for bit.

Every trajectory × every gain form (and every other law of the core) × both
scalar types, 60 000 steps each (10 minutes of robot time at 100 Hz), every
array of the result compared as uint64/uint32. The reference steps the runs
of one dtype and one kind of law as one batch.
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest

import ddmr
from ddmr import parity, reference
from ddmr.reference.sim import Run

STEPS = 60_000


@pytest.mark.slow
@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_every_trajectory_and_law_is_bit_identical_for_60000_steps(dtype):
    runs = parity.standard_runs(duration=STEPS * 0.01, dt=0.01)
    # Every kind with standard instances is in the matrix (tests/core/test_registries.py).
    kinds = {(r.trajectory.kind, ddmr.laws.kind_of(r.law)) for _, r in runs}
    assert {t for t, _ in kinds} == {
        k for k, f in ddmr.trajectories.FAMILIES.items() if f.standard()
    }
    assert {law for _, law in kinds} == {k for k, f in ddmr.laws.FAMILIES.items() if f.standard()}
    results = parity.check_runs(runs, dtype)
    for c in results:
        assert c.steps == STEPS + 1, c
        # 9 arrays of 19 values a step, plus the refused-step check.
        assert c.comparisons == 19 * (STEPS + 1) + 1, c
        assert c.identical, str(c)
    # The matrix exercises what it claims: saturation, reverse driving, wrapping.
    core = {name: parity.run_core(run, dtype)[0] for name, run in runs}
    assert core["figure_eight/scheduled"].saturated.any()
    assert (core["line/explicit"].u_ref[:, 0] < 0).all()
    e3 = np.concatenate([r.e[:, 2] for r in core.values()])
    assert np.abs(e3).max() > 3.0
    # The robot's heading is not wrapped; the reference's wraps by whole
    # turns at each cycle (Trajectory::sample_clock); the error wraps.
    arc = core["arc/explicit"]
    assert arc.q[:, 2].max() > 2 * np.pi
    assert np.abs(np.diff(arc.q_ref[:, 2])).max() > 6.0


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_a_refused_step_truncates_both_sides_at_the_same_step(dtype):
    # A reference that runs away at 1e30 m/s (f64) with a huge e1 gain:
    # the commanded speed overflows a few steps in, on both sides.
    big = 1e300 if dtype == "float64" else 1e36
    runs = [
        (
            "runaway",
            Run(
                ddmr.trajectories.line(big, 0.0),
                ddmr.Gains.explicit(1e10, 1.0, 1.0),
                ddmr.Robot(0.033, 0.08, None),
                (0.0, 0.0, 0.0),
                1.0,
                0.01,
            ),
        )
    ]
    [c] = parity.check_runs(runs, dtype)
    assert c.identical, str(c)
    with pytest.raises(ddmr.SimulationError) as core_err:
        ddmr.simulate(*_args(runs[0][1]), dtype=dtype)
    with pytest.raises(ddmr.SimulationError) as ref_err:
        reference.simulate(*_args(runs[0][1]), dtype=dtype)
    assert core_err.value.step == ref_err.value.step >= 1
    assert str(core_err.value) == str(ref_err.value)
    assert "wheel-speed command is not finite" in str(ref_err.value)
    assert len(ref_err.value.result) == ref_err.value.step


def _args(run: Run) -> tuple:
    return (run.trajectory, run.law, run.robot, run.q0, run.duration, run.dt)


def test_reference_simulate_takes_the_arguments_of_ddmr_simulate():
    core = inspect.signature(ddmr.simulate).parameters
    ref = inspect.signature(reference.simulate).parameters
    assert list(ref)[: len(core)] == list(core)
    for name, p in core.items():
        assert ref[name].kind == p.kind, name
        assert ref[name].default == p.default or name == "dtype", name
    assert list(ref)[len(core) :] == ["math"]


@pytest.mark.parametrize("dtype", [np.float64, np.float32, "float32"])
def test_default_robot_and_result_type(dtype):
    traj = ddmr.trajectories.circle(0.5, 0.1, clockwise=False)
    g = ddmr.Gains.pole_placement(0.7, 3.0)
    a = ddmr.simulate(traj, g, q0=(0.6, 0.0, 1.0), duration=2.0, dtype=dtype)
    b = reference.simulate(traj, g, q0=(0.6, 0.0, 1.0), duration=2.0, dtype=dtype)
    assert type(b) is type(a)
    assert b.dt == a.dt
    d, count, _ = parity.compare_arrays(vars(a), vars(b), parity.RESULT_FIELDS)
    assert d is None and count == 19 * 201


@pytest.mark.parametrize(
    "kwargs",
    [
        {"duration": 0.0},
        {"dt": -1.0},
        {"q0": (0.0, float("nan"), 0.0)},
        {"dtype": np.int32},
        {"robot": ddmr.Robot(1e-300, 0.1, None), "dtype": np.float32},  # r underflows in f32
        {"q0": (1e39, 0.0, 0.0), "dtype": np.float32},  # q0.x overflows in f32
        {"law": ddmr.Gains.scheduled(1e-50, 1.0), "dtype": np.float32},  # zeta → 0
    ],
)
def test_invalid_arguments_are_refused_by_both(kwargs):
    args = {
        "trajectory": ddmr.trajectories.line(0.1),
        "law": ddmr.Gains.explicit(1.0, 1.0, 1.0),
        "duration": 1.0,
        **kwargs,
    }
    with pytest.raises(ValueError):
        ddmr.simulate(**args)
    with pytest.raises(ValueError):
        reference.simulate(**args)
