"""One name for a law: ``law`` in every call and record, and no other."""

from __future__ import annotations

import numpy as np
import pytest

import ddmr
from ddmr.can.runner import RunConfig
from ddmr.reference import simulate as ref_simulate
from ddmr.reference.sim import Run

TRAJ = ddmr.trajectories.line(0.1, 0.0, start=(1.1, 0.8))  # where RunConfig starts a line
LAW = ddmr.Gains.pole_placement(0.6, 2.0)


def test_simulate_takes_the_law_by_keyword_or_position() -> None:
    new = ddmr.simulate(TRAJ, law=LAW, q0=(0, 0.1, 0), duration=1.0)
    positional = ddmr.simulate(TRAJ, LAW, q0=(0, 0.1, 0), duration=1.0)
    ref = ref_simulate(TRAJ, law=LAW, q0=(0, 0.1, 0), duration=1.0)
    np.testing.assert_array_equal(new.q, positional.q)
    np.testing.assert_array_equal(new.q, ref.q)


@pytest.mark.parametrize("call", [ddmr.simulate, ref_simulate, Run, RunConfig])
def test_gains_is_no_name_of_the_law(call) -> None:
    with pytest.raises(TypeError, match="gains"):
        call(trajectory=TRAJ, gains=LAW)
    with pytest.raises(TypeError, match="law"):
        call(trajectory=TRAJ)


@pytest.mark.parametrize("cls", [Run, RunConfig])
def test_records_store_the_law(cls: type) -> None:
    rec = cls(trajectory=TRAJ, law=LAW)
    assert rec.law == LAW
    assert not hasattr(rec, "gains")
