"""Tracking laws to compare with the paper's: each returns a :class:`ddmr.Law`.

Every law shares the structure "feed-forward of the reference speeds plus
feedback of the tracking error e = (e1, e2, e3)" and runs in the Rust core.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ddmr._args import finite, finite_array, positive
from ddmr._core import Gains, Law

__all__ = ["kanayama", "linear", "matrix_gain", "placed", "ramsete"]


def linear(gains: Gains) -> Law:
    """The paper's law, eqs. (12)+(16), with one of the :class:`ddmr.Gains` forms."""
    return Law.linear(gains)


def kanayama(kx: float = 10.0, ky: float = 64.0, kth: float = 16.0) -> Law:
    """Kanayama et al. (1990): ``ω = ω_r + v_r·(Ky·e2 + Kθ·sin e3)``.

    Defaults are the paper's values for v_r = 0.3 m/s (Kx in 1/s, Ky in
    1/m², Kθ in 1/m).
    """
    return Law.kanayama(kx, ky, kth)


def ramsete(b: float = 2.0, zeta: float = 0.7) -> Law:
    """The Samson-style nonlinear law in WPILib's RAMSETE form.

    ``k = 2ζ·sqrt(ω_r² + b·v_r²)``, ``ω = ω_r + k·e3 + b·v_r·sinc(e3)·e2``.
    """
    return Law.ramsete(b, zeta)


def matrix_gain(k: ArrayLike) -> Law:
    """Feed-forward plus ``K·e`` for a 2×3 gain matrix ``K`` (rows v, ω)."""
    arr = finite_array("K", k, "float64")
    if arr.shape != (2, 3):
        raise ValueError(f"K must have shape (2, 3), got {arr.shape}")
    return Law.matrix_gain(arr.tolist())


def placed(zeta: float, omega_n: float, v_r: float, w_r: float) -> Law:
    """The paper's linear law with K from a generic pole placer.

    python-control's ``place`` puts the poles of the error model linearised
    at (v_r, ω_r), eq. (15), at the roots of eq. (17). B has rank 2, so the
    K it returns differs from the paper's structured gains while placing
    the same poles: a cross-check of eq. (17) by an independent route. The
    gain is fixed, so it is exact only for references with constant
    (v_r, ω_r).
    """
    import control  # python-control: an optional dependency (ddmr[experiments])

    from ddmr.analysis import desired_poles

    zeta, omega_n = positive("zeta", zeta), positive("omega_n", omega_n)
    v_r, w_r = finite("v_r", v_r), finite("w_r", w_r)
    if v_r == 0:
        # B has rank 2 but (A, B) loses controllability of e2 at v_r = 0.
        raise ValueError("v_r must be nonzero: at v_r = 0 the error model is not controllable")

    a = np.array([[0.0, w_r, 0.0], [-w_r, 0.0, v_r], [0.0, 0.0, 0.0]])
    b = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
    try:
        k = control.place(a, b, desired_poles(zeta, omega_n))
    except ValueError as e:  # python-control's own refusal (e.g. a pole it cannot place)
        raise ValueError(
            f"zeta, omega_n, v_r, w_r: python-control cannot place these poles: {e}"
        ) from None
    return matrix_gain(np.asarray(k))
