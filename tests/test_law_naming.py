"""One name for a law: ``law=`` everywhere, ``gains=`` a deprecated alias."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import ddmr
from ddmr.can.runner import RunConfig
from ddmr.reference import simulate as ref_simulate
from ddmr.reference.sim import Run

TRAJ = ddmr.trajectories.line(0.1, 0.0, start=(1.1, 0.8))  # where RunConfig starts a line
LAW = ddmr.Gains.pole_placement(0.6, 2.0)


def test_simulate_takes_law_and_the_alias_warns_with_the_same_result() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        new = ddmr.simulate(TRAJ, law=LAW, q0=(0, 0.1, 0), duration=1.0)
        positional = ddmr.simulate(TRAJ, LAW, q0=(0, 0.1, 0), duration=1.0)
    with pytest.warns(DeprecationWarning, match="'gains' is deprecated"):
        old = ddmr.simulate(TRAJ, gains=LAW, q0=(0, 0.1, 0), duration=1.0)
    np.testing.assert_array_equal(new.q, old.q)
    np.testing.assert_array_equal(new.q, positional.q)
    with pytest.warns(DeprecationWarning):
        ref = ref_simulate(TRAJ, gains=LAW, q0=(0, 0.1, 0), duration=1.0)
    np.testing.assert_array_equal(new.q, ref.q)


def test_both_or_neither_is_a_type_error() -> None:
    with pytest.raises(TypeError, match="not both"), pytest.warns(DeprecationWarning):
        ddmr.simulate(TRAJ, LAW, gains=LAW)
    with pytest.raises(TypeError, match="the tracking law is missing"):
        ddmr.simulate(TRAJ)


@pytest.mark.parametrize("cls", [Run, RunConfig])
def test_records_store_law_and_read_gains_with_a_warning(cls: type) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rec = cls(trajectory=TRAJ, law=LAW)
    assert rec.law == LAW
    with pytest.warns(DeprecationWarning, match=f"{cls.__name__}: 'gains' is deprecated"):
        old = cls(trajectory=TRAJ, gains=LAW)
    assert old == rec
    with pytest.warns(DeprecationWarning):
        assert rec.gains == LAW
    with pytest.raises(TypeError, match="the tracking law is missing"):
        cls(trajectory=TRAJ)
