"""The incremental wheel encoder: counts = floor(position·cpr + noise), seeded.

One model for everything that reads an encoder in ddmr: the batch scorer's
encoder feedback (:class:`ddmr.experiments.batch.Encoders`), the motor-driver
emulator's axes (``ddmr emulate``) and the NumPy reference's twin
(:mod:`ddmr.reference.encoder`) compute the same counts from the same
positions, bit for bit. The model lives in the Rust core
(``ddmr_core::encoder``): the floor of an edge counter, and Gaussian edge
noise of ``noise_counts`` counts standard deviation drawn from PCG64
(NumPy's ``PCG64`` generator) seeded with ``seed``.

>>> from ddmr.encoder import Encoder
>>> enc = Encoder(cpr=8192)
>>> enc.count(0.5), enc.read(-1e-9)
(4096.0, -0.0001220703125)
"""

from __future__ import annotations

from ddmr._core import Encoder

__all__ = ["Encoder"]
