"""The paper's tracking law, eqs. (12) and (16), mirroring ``law::linear_feedback``.

v = v_r·cos e3 + k1·e1 and ω = ω_r + sign(v_r)·k2·e2 + k3·e3: feed-forward
of the reference speeds plus linear feedback of the error. sign(0) = 0
switches the cross-track term off when the reference stands still, where e2
is not controllable.
"""

from __future__ import annotations

from numpy.typing import NDArray

from ddmr.reference import gains as gains_mod
from ddmr.reference import math
from ddmr.reference.params import GainParams
from ddmr.reference.vectors import BodySpeed, GainSet, TrackingError

__all__ = ["command", "linear_feedback"]


def linear_feedback(e: TrackingError, v_r: NDArray, w_r: NDArray, k: GainSet) -> BodySpeed:
    """v = v_r·cos(e3) + k1·e1;  ω = (ω_r + (sign(v_r)·k2)·e2) + k3·e3."""
    v = v_r * math.cos(e.e3) + k.k1 * e.e1
    w = w_r + math.sign(v_r) * k.k2 * e.e2 + k.k3 * e.e3
    return BodySpeed(v, w)


def command(gains: GainParams, e: TrackingError, v_r: NDArray, w_r: NDArray) -> BodySpeed:
    """``Law::command``: the gains at (v_r, ω_r), then the law."""
    return linear_feedback(e, v_r, w_r, gains_mod.gains_at(gains, v_r, w_r))
