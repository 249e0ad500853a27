"""Figures of merit of closed-loop runs, computed by the Rust core.

One implementation (``ddmr_core::metrics``) serves single runs here and the
batched sweeps, so a figure in a table and a figure of a single run agree.
Integrals use the trapezoidal rule; "position error" is ``sqrt(e1² + e2²)``
and "heading error" is ``|e3|``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any

import numpy as np

from ddmr import _core
from ddmr._args import dtype_name, real

if TYPE_CHECKING:  # only for annotations: simulation.py imports this module
    from ddmr.simulation import SimResult

__all__ = ["METRIC_NAMES", "Metrics", "metrics"]


@dataclass(frozen=True)
class Metrics:
    """The figures of merit of one run (SI units)."""

    mean_e: tuple[float, float, float]  #: signed mean of (e1, e2, e3), robot frame
    mean_world: tuple[float, float, float]  #: signed mean of (Δx, Δy, Δθ), world frame
    iae_position: float  #: ∫ |e_pos| dt (m·s)
    ise_position: float  #: ∫ e_pos² dt (m²·s)
    itae_position: float  #: ∫ t·|e_pos| dt (m·s²)
    rms_position: float  #: RMS of e_pos (m)
    max_position: float  #: max e_pos (m)
    final_position: float  #: e_pos at the end (m)
    iae_heading: float  #: ∫ |e3| dt (rad·s)
    ise_heading: float  #: ∫ e3² dt
    itae_heading: float  #: ∫ t·|e3| dt
    rms_heading: float  #: RMS of e3 (rad)
    max_heading: float  #: max |e3| (rad)
    final_heading: float  #: |e3| at the end (rad)
    settling_position: float  #: entry for good into the 2 % band of e_pos (s); inf if never
    settling_heading: float  #: the same for |e3| (s)
    time_saturated: float  #: time with the wheel limit active (s)
    peak_wheel_speed: float  #: max |θ̇| commanded (rad/s)

    @classmethod
    def from_row(cls, table: dict[str, Any], i: int) -> Metrics:
        """Row ``i`` of a dict of metric arrays (as ``simulate_batch`` returns)."""
        # Per field: a float, or a tuple of floats for the vector ones.
        kw: dict[str, Any] = {}
        for f in fields(cls):
            v = table[f.name][i]
            kw[f.name] = tuple(float(x) for x in v) if np.ndim(v) else float(v)
        return cls(**kw)


METRIC_NAMES = tuple(f.name for f in fields(Metrics))


def settle_band(settle_frac: object, settle_floor: object) -> tuple[float, float]:
    """Validated ``(settle_frac, settle_floor)``: a fraction in (0, 1), a floor >= 0."""
    frac, floor = real("settle_frac", settle_frac), real("settle_floor", settle_floor)
    if not 0 < frac < 1:
        raise ValueError(f"settle_frac must be in (0, 1), got {settle_frac!r}")
    if not (math.isfinite(floor) and floor >= 0):
        raise ValueError(f"settle_floor must be finite and >= 0, got {settle_floor!r}")
    return frac, floor


def metrics(result: SimResult, settle_frac: float = 0.02, settle_floor: float = 1e-9) -> Metrics:
    """Figures of merit of a :func:`ddmr.simulate` result.

    ``settle_frac`` sets the settling band relative to each signal's peak;
    ``settle_floor`` (m or rad) keeps convergence to rounding noise from
    counting as unsettled.
    """
    # By its fields, not isinstance: simulation.py imports this module, and
    # this one must not import it back (CONTRIBUTING.md: no import cycles).
    if not all(hasattr(result, f) for f in ("t", "e", "q_ref", "q", "wheel", "saturated", "dt")):
        raise TypeError(f"result must be a ddmr.SimResult, got {type(result).__name__}")
    settle_frac, settle_floor = settle_band(settle_frac, settle_floor)
    dtype = dtype_name(result.q.dtype)
    table = _core.run_metrics(
        result.t,
        result.e,
        result.q_ref,
        result.q,
        result.wheel,
        result.saturated.tolist(),
        result.dt,
        dtype,
        settle_frac,
        settle_floor,
    )
    return Metrics.from_row(table, 0)
