"""The linearised closed loop, eqs. (15)–(17), for checking a design.

The Rust core computes the gains; this module only builds the small
matrices around them and asks NumPy for eigenvalues, an independent route
to the poles the design promises.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ddmr._args import finite, finite_result, positive
from ddmr._core import Gains

__all__ = ["closed_loop_matrix", "closed_loop_poles", "desired_poles"]


def closed_loop_matrix(gains: Gains, v_r: float, w_r: float) -> NDArray[np.float64]:
    """``A − B·K`` of the error model linearised at ``e = 0``, eq. (15) with (16).

    ``A = [[0, ω_r, 0], [−ω_r, 0, v_r], [0, 0, 0]]``, ``B = [[1, 0], [0, 0], [0, 1]]``,
    ``K = [[k1, 0, 0], [0, sign(v_r)·k2, k3]]`` with the gains at ``(v_r, ω_r)``.
    """
    if not isinstance(gains, Gains):
        raise TypeError(f"gains must be a ddmr.Gains, got {type(gains).__name__}")
    v_r, w_r = finite("v_r", v_r), finite("w_r", w_r)
    k1, k2, k3 = gains.at(v_r, w_r)
    a = np.array([[0.0, w_r, 0.0], [-w_r, 0.0, v_r], [0.0, 0.0, 0.0]])
    b = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
    k = np.array([[k1, 0.0, 0.0], [0.0, np.sign(v_r) * k2, k3]])
    return finite_result("gains, v_r, w_r", a - b @ k)


def closed_loop_poles(gains: Gains, v_r: float, w_r: float) -> NDArray[np.complex128]:
    """Eigenvalues of the linearised closed loop at ``(v_r, ω_r)``, sorted."""
    # A real matrix's eigenvalues, complex in general: as complex128.
    poles = np.linalg.eigvals(closed_loop_matrix(gains, v_r, w_r)).astype(np.complex128)
    return np.sort_complex(finite_result("gains, v_r, w_r", poles))


def desired_poles(zeta: float, omega_n: float) -> NDArray[np.complex128]:
    """Roots of eq. (17), ``(s + 2ζω_n)(s² + 2ζω_n s + ω_n²)``, sorted."""
    # NumPy scalars: an overflow is inf (then refused), not an OverflowError.
    zeta, omega_n = np.float64(positive("zeta", zeta)), np.float64(positive("omega_n", omega_n))
    with np.errstate(over="ignore", invalid="ignore"):
        coeffs = np.array(
            [1.0, 4 * zeta * omega_n, 4 * zeta**2 * omega_n**2 + omega_n**2, 2 * zeta * omega_n**3]
        )
        finite_result("zeta, omega_n", coeffs)
        roots = np.roots(coeffs).astype(complex)
    return np.sort_complex(finite_result("zeta, omega_n", roots))
