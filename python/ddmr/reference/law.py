"""Tracking laws, mirroring ``ddmr_core::law``: feed-forward of the reference
speeds plus feedback of the tracking error.

The paper's law, eqs. (12) and (16), v = v_r·cos e3 + k1·e1 and
ω = ω_r + sign(v_r)·k2·e2 + k3·e3; sign(0) = 0 switches the cross-track term
off when the reference stands still, where e2 is not controllable. Beside it
the classic alternatives: Kanayama et al. (1990), the Samson-style law in
WPILib's RAMSETE form, and the linear law with any 2×3 gain matrix.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

from ddmr._typing import FloatArray
from ddmr.reference import gains as gains_mod
from ddmr.reference import ltv, math
from ddmr.reference.params import LawParams
from ddmr.reference.vectors import BodySpeed, GainSet, KMatrix, TrackingError

__all__ = ["command", "kanayama", "linear_feedback", "matrix_gain", "ramsete", "twin"]

_F = TypeVar("_F", bound=Callable[..., Any])


#: The laws whose twin takes the described parameters by name, ``f(e, v_r,
#: w_r, **params)``, named as their kind: :func:`command` calls them by name
#: (looked up at call time, so a test may replace one).
_BY_KIND: set[str] = set()


def twin(f: _F) -> _F:
    """Marks ``f`` as the twin of the kind it is named after."""
    _BY_KIND.add(f.__name__)
    return f


def linear_feedback(e: TrackingError, v_r: FloatArray, w_r: FloatArray, k: GainSet) -> BodySpeed:
    """v = v_r·cos(e3) + k1·e1;  ω = (ω_r + (sign(v_r)·k2)·e2) + k3·e3."""
    v = v_r * math.cos(e.e3) + k.k1 * e.e1
    w = w_r + math.sign(v_r) * k.k2 * e.e2 + k.k3 * e.e3
    return BodySpeed(v, w)


@twin
def kanayama(
    e: TrackingError,
    v_r: FloatArray,
    w_r: FloatArray,
    kx: FloatArray,
    ky: FloatArray,
    kth: FloatArray,
) -> BodySpeed:
    """Kanayama et al. (1990): v = v_r·cos(e3) + Kx·e1;  ω = ω_r + v_r·((Ky·e2) + (Kθ·sin e3))."""
    v = v_r * math.cos(e.e3) + kx * e.e1
    w = w_r + v_r * (ky * e.e2 + kth * math.sin(e.e3))
    return BodySpeed(v, w)


@twin
def ramsete(
    e: TrackingError, v_r: FloatArray, w_r: FloatArray, b: FloatArray, zeta: FloatArray
) -> BodySpeed:
    """RAMSETE: k = (2·ζ)·sqrt(ω_r·ω_r + b·(v_r·v_r)), v = v_r·cos(e3) + k·e1,
    ω = (ω_r + k·e3) + ((b·v_r)·sinc(e3))·e2."""
    c = math.consts(e.e1)
    k = c.TWO * zeta * math.sqrt(w_r * w_r + b * (v_r * v_r))
    v = v_r * math.cos(e.e3) + k * e.e1
    w = w_r + k * e.e3 + b * v_r * math.sinc(e.e3) * e.e2
    return BodySpeed(v, w)


def matrix_gain(e: TrackingError, v_r: FloatArray, w_r: FloatArray, k: KMatrix) -> BodySpeed:
    """v = v_r·cos(e3) + (K·e)₀, ω = ω_r + (K·e)₁, with K = ((K00, K01, K02), (K10, K11, K12)).

    Row i of K·e is ((K_i0·e1 + K_i1·e2) + K_i2·e3), as nalgebra's
    static-size product computes it, written out (no ``@``).
    """
    (k00, k01, k02), (k10, k11, k12) = k
    ke0 = k00 * e.e1 + k01 * e.e2 + k02 * e.e3
    ke1 = k10 * e.e1 + k11 * e.e2 + k12 * e.e3
    return BodySpeed(v_r * math.cos(e.e3) + ke0, w_r + ke1)


def command(
    law: LawParams,
    e: TrackingError,
    v_r: FloatArray,
    w_r: FloatArray,
    k: GainSet | KMatrix | None = None,
) -> BodySpeed:
    """``Law::command``: the body-speed demand of ``law``.

    For the linear and LTV laws the gains at (v_r, ω_r) are computed here
    unless the caller passes them as ``k`` (a run samples them for all steps
    at once): a :class:`GainSet`, or the LTV law's interpolated K.
    """
    p = law.values
    if law.kind == "linear":
        if k is None:
            assert law.gains is not None  # LawParams.of sets it for the linear law
            k = gains_mod.gains_at(law.gains, v_r, w_r)
        assert isinstance(k, GainSet)
        return linear_feedback(e, v_r, w_r, k)
    if law.kind in _BY_KIND:
        f: Callable[..., BodySpeed] = globals()[law.kind]
        return f(e, v_r, w_r, **p)
    if law.kind == "matrix_gain":
        return matrix_gain(e, v_r, w_r, p["K"])
    if law.kind == "ltv":  # matrix_gain with K interpolated at (v_r, ω_r)
        km = ltv.gain_at(p, v_r, w_r) if k is None else k
        assert not isinstance(km, GainSet)
        return matrix_gain(e, v_r, w_r, km)
    raise ValueError(f"unknown law {law.kind!r}")
