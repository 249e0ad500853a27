"""The three gain forms of eq. (16), mirroring ``Gains::at``.

Pole placement (eq. 17) matches
det(sI − A + BK) = s³ + (k1 + k3)s² + (k1k3 + k2|v_r| + ω_r²)s + k1k2|v_r| + k3ω_r²
to (s + 2ζω_n)(s² + 2ζω_n s + ω_n²): k1 = k3 = 2ζω_n, k2 = (ω_n² − ω_r²)/|v_r|,
with |v_r| floored at v_min so that k2 stays finite as the reference stops.
Klančar's schedule sets ω_n = sqrt(ω_r² + g·v_r²) and k2 = g·|v_r|.
"""

from __future__ import annotations

import numpy as np

from ddmr._typing import FloatArray
from ddmr.reference import math
from ddmr.reference.params import GainParams
from ddmr.reference.vectors import GainSet

__all__ = ["explicit", "gains_at", "pole_placement", "scheduled"]


def explicit(k1: np.floating, k2: np.floating, k3: np.floating, v_r: FloatArray) -> GainSet:
    """Fixed gains, as in the paper's tables (broadcast to v_r's shape)."""
    shape = np.shape(v_r)
    return GainSet(*(np.full(shape, k, dtype=np.result_type(k)) for k in (k1, k2, k3)))


def pole_placement(
    zeta: np.floating, omega_n: np.floating, v_min: np.floating, v_r: FloatArray, w_r: FloatArray
) -> GainSet:
    """Eq. (17): k1 = k3 = (2·ζ)·ω_n, k2 = (ω_n·ω_n − ω_r·ω_r)/max(|v_r|, v_min)."""
    c = math.consts(v_r)
    k13 = c.TWO * zeta * omega_n
    k2 = (omega_n * omega_n - w_r * w_r) / math.maximum(math.abs(v_r), v_min)
    k13s = np.full(np.shape(k2), k13, dtype=k2.dtype)
    return GainSet(k13s, k2, k13s)


def scheduled(zeta: np.floating, g: np.floating, v_r: FloatArray, w_r: FloatArray) -> GainSet:
    """Klančar: ω_n = sqrt(ω_r·ω_r + g·(v_r·v_r)), k1 = k3 = (2·ζ)·ω_n, k2 = g·|v_r|."""
    c = math.consts(v_r)
    omega_n = math.sqrt(w_r * w_r + g * (v_r * v_r))
    k13 = c.TWO * zeta * omega_n
    return GainSet(k13, g * math.abs(v_r), k13)


def gains_at(gains: GainParams, v_r: FloatArray, w_r: FloatArray) -> GainSet:
    """The gains of form ``gains`` at reference speeds (v_r, ω_r)."""
    p = gains.values
    v_r, w_r = np.asarray(v_r), np.asarray(w_r)
    if gains.kind == "explicit":
        return explicit(p["k1"], p["k2"], p["k3"], v_r)
    if gains.kind == "pole_placement":
        return pole_placement(p["zeta"], p["omega_n"], p["v_min"], v_r, w_r)
    if gains.kind == "scheduled":
        return scheduled(p["zeta"], p["g"], v_r, w_r)
    raise ValueError(f"unknown gain form {gains.kind!r}")
