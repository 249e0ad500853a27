"""The LTV law's gain table, mirroring ``ddmr_core::ltv::GainTable::at``.

K(v_r, ω_r) is bilinear between grid nodes and held at the edge's gains
outside the grid; a query exactly on a node (fraction 0) returns that
node's K with no arithmetic, in the core's branch order.
"""

from __future__ import annotations

import numpy as np

from ddmr._typing import FloatArray, Params
from ddmr.reference import math
from ddmr.reference.vectors import KMatrix

__all__ = ["gain_at", "locate"]


def locate(
    start: np.floating, step: np.floating, n: int, x: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """``Axis::locate``: node index at or below x and the fraction towards the next.

    p = (x − start)/step; i = floor(p); f = p − i; below the grid (or NaN)
    node 0, at or beyond the last node node n − 1, both with f = 0.
    """
    x = np.asarray(x)
    c = math.consts(x)
    if n == 1:
        return np.zeros(x.shape, dtype=np.intp), np.zeros(x.shape, dtype=x.dtype)
    p = (x - start) / step
    last = x.dtype.type(n - 1)
    below = ~(p > c.ZERO)
    above = p >= last
    inside = ~below & ~above
    i = math.floor(np.where(inside, p, c.ZERO))
    f = np.where(inside, p - i, c.ZERO)
    idx = np.where(above, n - 1, i.astype(np.intp))
    return idx, f


def _lerp(a: FloatArray, b: FloatArray, f: FloatArray) -> FloatArray:
    """a + (b − a)·f, entry by entry; ``a`` itself where f = 0."""
    return np.where(f[..., None, None] == 0, a, a + (b - a) * f[..., None, None])


def gain_at(values: Params, v_r: FloatArray, w_r: FloatArray) -> KMatrix:
    """K at (v_r, ω_r) as ((K00, K01, K02), (K10, K11, K12)), each an array like v_r.

    Along v_r first (at ω nodes j and j + 1), then along ω_r, as the core.
    """
    (v0, dv, nv), (w0, dw, nw), k = values["v"], values["w"], values["K"]
    v_r, w_r = np.broadcast_arrays(np.asarray(v_r), np.asarray(w_r))
    iv, fv = locate(v0, dv, nv, v_r)
    iw, fw = locate(w0, dw, nw, w_r)
    iv1 = np.minimum(iv + 1, nv - 1)
    iw1 = np.minimum(iw + 1, nw - 1)

    def along_v(j: FloatArray) -> FloatArray:
        return _lerp(k[iv * nw + j], k[iv1 * nw + j], fv)

    out = _lerp(along_v(iw), along_v(iw1), fw)

    def row(r: int) -> tuple[FloatArray, FloatArray, FloatArray]:
        return (out[..., r, 0], out[..., r, 1], out[..., r, 2])

    return (row(0), row(1))
