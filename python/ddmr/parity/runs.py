"""Whole closed-loop runs: ``ddmr.simulate`` against the reference, and per-step digests."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

import ddmr
from ddmr.errors import SimulationError
from ddmr.parity.compare import Comparison, bits, compare_results
from ddmr.reference.sim import Run, simulate_many
from ddmr.simulation import SimResult


def run_core(run: Run, dtype: str) -> tuple[SimResult, SimulationError | None]:
    """Runs ``run`` through ``ddmr.simulate``: the result, and the refused step if any.

    A refused step is not an exception here: its partial result is compared
    with the reference's, which must refuse the same step.
    """
    try:
        res = ddmr.simulate(
            run.trajectory,
            run.law,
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
        compare_results(name, run_core(run, dtype), ref, dtype)
        for (name, run), ref in zip(runs, refs)
    ]


#: The order of a step's 20 words in :func:`step_digests` (and in ddmr-fw-qemu).
DIGEST_FIELDS = ("t", "q", "q_ref", "u_ref", "e", "u_cmd", "wheel", "u", "saturated")


def step_digests(res: SimResult) -> NDArray[np.uint64]:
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
    digests: NDArray[np.uint64] = (w * odd).sum(axis=1, dtype=np.uint64)
    return digests
