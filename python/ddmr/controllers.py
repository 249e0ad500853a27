"""Tracking laws to compare with the paper's: each returns a :class:`ddmr.Law`.

Every law shares the structure "feed-forward of the reference speeds plus
feedback of the tracking error e = (e1, e2, e3)" and runs in the Rust core.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike

from ddmr import _core, kinds
from ddmr._args import finite, finite_array, positive
from ddmr._core import Gains, Law
from ddmr._typing import FloatArray

__all__ = [
    "LTV_TABLE_CAPACITY",
    "kanayama",
    "linear",
    "ltv",
    "ltv_gain",
    "matrix_gain",
    "matrix_rows",
    "placed",
    "ramsete",
]


def linear(gains: Gains) -> Law:
    """The paper's law, eqs. (12)+(16), with one of the :class:`ddmr.Gains` forms."""
    return Law.linear(gains)


#: Kanayama et al. (1990): ``ω = ω_r + v_r·(Ky·e2 + Kθ·sin e3)``, built by
#: ``Law.make("kanayama", ...)`` with the core's defaults.
kanayama: Callable[..., Law] = kinds.constructor(
    "law",
    "kanayama",
    """kanayama(kx=10.0, ky=64.0, kth=16.0) -> Law

    Kanayama et al. (1990): ``ω = ω_r + v_r·(Ky·e2 + Kθ·sin e3)``.

    The defaults (the core's) are the paper's values for v_r = 0.3 m/s (Kx
    in 1/s, Ky in 1/m², Kθ in 1/m); each finite and > 0.
    """,
)

#: The Samson-style nonlinear law in WPILib's RAMSETE form.
ramsete: Callable[..., Law] = kinds.constructor(
    "law",
    "ramsete",
    """ramsete(b=2.0, zeta=0.7) -> Law

    The Samson-style nonlinear law in WPILib's RAMSETE form (WPILib's
    defaults, the core's): ``k = 2ζ·sqrt(ω_r² + b·v_r²)``,
    ``ω = ω_r + k·e3 + b·v_r·sinc(e3)·e2``; b (1/m²) > 0, zeta in (0, 1].
    """,
)


def matrix_rows(name: str, k: ArrayLike) -> list[list[float]]:
    """A 2×3 matrix as two rows of finite floats, or a ValueError naming it."""
    arr = finite_array(name, k, "float64")
    if arr.shape != (2, 3):
        raise ValueError(f"{name} must have shape (2, 3), got {arr.shape}")
    rows: list[list[float]] = arr.tolist()
    return rows


def matrix_gain(k: ArrayLike) -> Law:
    """Feed-forward plus ``K·e`` for a 2×3 gain matrix ``K`` (rows v, ω)."""
    return Law.make("matrix_gain", K=matrix_rows("K", k))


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


#: The most gain matrices an LTV table holds (``ddmr_core::ltv::TABLE_CAPACITY``).
LTV_TABLE_CAPACITY = 64

#: WPILib's ``LTVUnicycleController`` defaults: error tolerances (x, y, heading)
#: in m, m, rad and control efforts (v, ω) in m/s, rad/s.
WPILIB_QELEMS = (0.0625, 0.125, 2.0)
WPILIB_RELEMS = (1.0, 2.0)


def ltv_gain(
    v_r: float,
    w_r: float = 0.0,
    qelems: Sequence[float] = WPILIB_QELEMS,
    relems: Sequence[float] = WPILIB_RELEMS,
    dt: float = _core.DEFAULT_TS,
) -> FloatArray:
    """The LQR gain K (2×3) of the error model eq. (15) linearised at (v_r, ω_r).

    A = [[0, ω_r, 0], [−ω_r, 0, v_r], [0, 0, 0]], B = [[1, 0], [0, 0], [0, 1]],
    discretised over ``dt`` with the matrix exponential (zero-order hold), Q
    and R by Bryson's rule (``diag(1/qelems²)``, ``diag(1/relems²)``), the
    discrete Riccati equation solved in the core (``ddmr_core::dare``,
    structure-preserving doubling, no SciPy), K = (BᵀSB + R)⁻¹BᵀSA. As
    WPILib's ``LTVUnicycleController``, |v_r| < 1e-4 m/s is linearised at
    1e-4 (the Riccati equation is ill-conditioned as the robot stops) and
    its model is the ω_r = 0 case. ``_core.ltv_lqr`` gives P and the
    discretised model too.
    """
    q = _positive_elems("qelems", qelems, 3)
    r = _positive_elems("relems", relems, 2)
    d = _core.ltv_lqr(float(v_r), float(w_r), q.tolist(), r.tolist(), float(dt))
    return np.array(d["K"])


def _positive_elems(name: str, x: Sequence[float], n: int) -> FloatArray:
    a = np.asarray(x, dtype=np.float64)
    if a.shape != (n,) or not np.all(np.isfinite(a) & (a > 0)):
        raise ValueError(f"{name} must be {n} finite numbers > 0, got {x!r}")
    return a


def ltv(
    qelems: Sequence[float] = WPILIB_QELEMS,
    relems: Sequence[float] = WPILIB_RELEMS,
    dt: float = _core.DEFAULT_TS,
    v_max: float = 0.3,
    v_step: float | None = None,
    w_max: float | None = None,
    w_nodes: int = 1,
) -> Law:
    """The LTV unicycle law (WPILib recommends it over RAMSETE): LQR gains
    scheduled on the reference speeds, from a table the core interpolates.

    v = v_r·cos e3 + (K·e)₀, ω = ω_r + (K·e)₁ with K = K(v_r, ω_r) from
    :func:`ltv_gain` on a grid: v_r from −v_max in steps of ``v_step`` while
    below +v_max, as WPILib's table (default step 0.01 m/s as WPILib's, or
    coarser so that at most :data:`LTV_TABLE_CAPACITY` nodes are needed), and, when ``w_max`` is
    given, ``w_nodes`` values of ω_r across [−w_max, w_max] (eq. (15)'s
    rotation coupling). Without ``w_max`` the gains are WPILib's (linearised
    at ω_r = 0). Between nodes K is linear (bilinear) in the speeds; beyond
    the grid the edge's gains hold.

    Args:
        qelems: largest wanted errors (x, y, heading): m, m, rad; each > 0.
        relems: largest wanted control efforts (v, ω): m/s, rad/s; each > 0.
        dt: the control period the gains are discretised for (s), > 0.
        v_max: the largest |v_r| of the grid (m/s), > 0.
        v_step: the grid's v_r spacing (m/s), > 0.
        w_max: the largest |ω_r| of the grid (rad/s), > 0, or None.
        w_nodes: ω_r nodes when ``w_max`` is given, ≥ 2.
    """
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be finite and > 0 s, got {dt!r}")
    if not (math.isfinite(v_max) and v_max > 0):
        raise ValueError(f"v_max must be finite and > 0 m/s, got {v_max!r}")
    if w_max is None:
        w_axis = (0.0, 1.0, 1)
    else:
        if not (math.isfinite(w_max) and w_max > 0):
            raise ValueError(f"w_max must be finite and > 0 rad/s, got {w_max!r}")
        if not (isinstance(w_nodes, int) and 2 <= w_nodes <= LTV_TABLE_CAPACITY // 2):
            raise ValueError(f"w_nodes must be an integer in [2, 32], got {w_nodes!r}")
        w_axis = (-w_max, 2 * w_max / (w_nodes - 1), w_nodes)
    cap = LTV_TABLE_CAPACITY // w_axis[2]
    if v_step is None:
        v_step = max(0.01, 2 * v_max / cap)
    if not (math.isfinite(v_step) and v_step > 0):
        raise ValueError(f"v_step must be finite and > 0 m/s, got {v_step!r}")
    # WPILib's grid: −v_max, −v_max + step, … while below +v_max (half-open).
    v_nodes = math.ceil(2 * v_max / v_step - 1e-9)
    if v_nodes > cap:
        raise ValueError(
            f"v_step must be at least {2 * v_max / cap:.6g} m/s "
            f"(at most {LTV_TABLE_CAPACITY} gain matrices), got {v_step!r}"
        )
    q = _positive_elems("qelems", qelems, 3).tolist()
    r = _positive_elems("relems", relems, 2).tolist()
    return _core.law_ltv_lqr(q, r, dt, -v_max, v_step, v_nodes, *w_axis)
