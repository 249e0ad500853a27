"""The incremental encoder, mirroring ``ddmr_core::encoder``: floor quantiser, seeded noise.

count = floor(position·cpr + σ·z), z a standard normal drawn only when σ > 0.
z comes from one Box–Muller pair of two consecutive 64-bit outputs a, b of
PCG XSL-RR 128/64: u1 = ((a≫11) + 1)·2⁻⁵³, u2 = (b≫11)·2⁻⁵³,
z = sqrt(−2·ln u1)·cos(τ·u2).

The generator here is NumPy's own ``PCG64`` bit generator (the same
algorithm, written independently of the Rust ``rand_pcg`` the core uses), put
in the state that ``rand_core``'s ``seed_from_u64`` gives: a parity test
against the core therefore also checks the core's generator against NumPy's.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ddmr.reference import math
from ddmr.reference.params import refuse

__all__ = ["Encoder", "Noise", "pcg64_state"]

_M64 = (1 << 64) - 1
_M128 = (1 << 128) - 1
#: rand_pcg's (and NumPy's PCG64's) 128-bit LCG multiplier.
_MUL128 = 0x2360_ED05_1FC6_5DA4_4385_DF64_9FCC_F645
#: rand_core's seed_from_u64 expands the seed with PCG32 (these constants).
_MUL32 = 0x5851_F42D_4C95_7F2D
_INC32 = 0xA176_54E4_6FBE_17F3
#: 2⁻⁵³, exactly.
_EPS53 = 1.0 / 9_007_199_254_740_992.0


def pcg64_state(seed: int) -> tuple[int, int]:
    """``Pcg64::seed_from_u64(seed)``'s (state, increment), as NumPy's PCG64 holds them.

    seed_from_u64 fills the 32-byte seed with eight PCG32 outputs (state
    advanced first, then xorshift-high and a random rotation), read as four
    little-endian u64: state = w0 | w1≪64, increment = (w2 | w3≪64) | 1;
    then ``from_state_incr`` adds the increment and steps the LCG once.
    """
    if not 0 <= seed <= _M64:  # 2⁶⁴ − 1
        raise ValueError(f"seed must be an int in [0, 2**64), got {seed!r}")
    s = seed
    words = []
    for _ in range(8):
        s = (s * _MUL32 + _INC32) & _M64
        xorshifted = (((s >> 18) ^ s) >> 27) & 0xFFFF_FFFF
        rot = s >> 59
        words.append(((xorshifted >> rot) | (xorshifted << ((32 - rot) % 32))) & 0xFFFF_FFFF)
    u64 = [words[2 * i] | (words[2 * i + 1] << 32) for i in range(4)]
    state = u64[0] | (u64[1] << 64)
    inc = (u64[2] | (u64[3] << 64)) | 1
    state = (state + inc) & _M128
    state = (state * _MUL128 + inc) & _M128
    return state, inc


class Noise:
    """``encoder::Noise``: standard normals from a seeded PCG64 stream."""

    def __init__(self, seed: int) -> None:
        state, inc = pcg64_state(seed)
        self.bitgen = np.random.PCG64()
        self.bitgen.state = {
            "bit_generator": "PCG64",
            "state": {"state": state, "inc": inc},
            "has_uint32": 0,
            "uinteger": 0,
        }

    def standard_normals(self, n: int) -> NDArray[np.float64]:
        """The next ``n`` draws (2n outputs), each as ``Noise::standard_normal``."""
        raw = self.bitgen.random_raw(2 * n).reshape(n, 2)
        # (x >> 11) < 2**53: the conversions to float64 and the products are exact.
        u1 = ((raw[:, 0] >> np.uint64(11)) + np.uint64(1)).astype(np.float64) * _EPS53
        u2 = (raw[:, 1] >> np.uint64(11)).astype(np.float64) * _EPS53
        c = math.consts(u1)
        return math.sqrt(-2.0 * math.log(u1)) * math.cos(c.TAU * u2)


class Encoder:
    """``encoder::Encoder<f64>`` with its own ``Noise``: counts of positions in turn."""

    def __init__(self, cpr: float, noise_counts: float = 0.0, seed: int = 0) -> None:
        if not (np.isfinite(cpr) and cpr >= 1.0):
            raise refuse("cpr", "finite and >= 1", cpr)
        if not (np.isfinite(noise_counts) and noise_counts >= 0.0):
            raise refuse("noise_counts", "finite and >= 0", noise_counts)
        self.cpr = np.float64(cpr)
        self.noise_counts = np.float64(noise_counts)
        self.noise = Noise(seed)

    def counts(self, positions_rev: ArrayLike) -> NDArray[np.float64]:
        """``Encoder::count`` of each position in order (noise drawn in that order)."""
        x = np.asarray(positions_rev, dtype=np.float64) * self.cpr
        if self.noise_counts > 0.0:
            x = x + self.noise_counts * self.noise.standard_normals(x.shape[0])
        return np.asarray(math.floor(x), dtype=np.float64)

    def reads(self, positions_rev: ArrayLike) -> NDArray[np.float64]:
        """``Encoder::read``: each count over cpr (rev)."""
        return self.counts(positions_rev) / self.cpr
