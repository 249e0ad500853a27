"""The parity harness: the Rust core and the NumPy reference, compared bit for bit.

Both implementations run on the same inputs; every array they return is
viewed as unsigned integers of its width (``uint64`` for float64, ``uint32``
for float32) and compared element by element. The first difference is
reported with its step (row), field and column, and both values in decimal
and hex, so that a reordered operation points at the formula it broke.

NaN is the one exception: IEEE 754 leaves the sign and payload of a NaN
produced by an invalid operation to the hardware, so every NaN is
canonicalised before comparing; whether a value is NaN is still compared.

Two kinds of checks, both used by ``ddmr parity`` and the test suites:

- primitives (:data:`PRIMITIVES`): each core function on a batch of rows
  against its reference twin;
- whole runs (:func:`check_runs`): ``ddmr.simulate`` against
  :func:`ddmr.reference.simulate_many`, every array of the result.

A new core function joins by adding a :class:`Primitive` (and a reference
twin); a new law or trajectory joins through its registry entry
(:data:`ddmr.laws.FAMILIES`, :data:`ddmr.trajectories.FAMILIES`), whose
standard instances :func:`standard_runs` and the firmware's generated
matrix take up.

Modules: :mod:`~.compare` (the bitwise engine), :mod:`~.runs` (whole runs
and digests), :mod:`~.standard` (the standard matrix), :mod:`~.primitives`
(core function ↔ reference twin), :mod:`~.cases` (random rows).
"""

from __future__ import annotations

from ddmr.parity.cases import (
    ANALYTIC_KINDS,
    LAW_KINDS,
    random_cases,
    random_gains,
    random_law,
    random_robot,
    random_trajectory,
)
from ddmr.parity.compare import (
    RESULT_FIELDS,
    Comparison,
    Difference,
    bits,
    compare_arrays,
    compare_results,
    max_deviation,
)
from ddmr.parity.primitives import PRIMITIVES, Primitive, check_primitive
from ddmr.parity.runs import DIGEST_FIELDS, check_runs, run_core, step_digests
from ddmr.parity.standard import (
    STANDARD_K,
    standard_gains,
    standard_laws,
    standard_runs,
    standard_trajectories,
)

__all__ = [
    "ANALYTIC_KINDS",
    "DIGEST_FIELDS",
    "LAW_KINDS",
    "PRIMITIVES",
    "RESULT_FIELDS",
    "STANDARD_K",
    "Comparison",
    "Difference",
    "Primitive",
    "bits",
    "check_primitive",
    "check_runs",
    "compare_arrays",
    "compare_results",
    "max_deviation",
    "random_cases",
    "random_gains",
    "random_law",
    "random_robot",
    "random_trajectory",
    "run_core",
    "standard_gains",
    "standard_laws",
    "standard_runs",
    "standard_trajectories",
    "step_digests",
]
