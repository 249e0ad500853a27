"""One encoder model: the core's, its NumPy twin, the emulator's axes, bit for bit.

The twin draws from NumPy's own PCG64 bit generator, put in the state that
``rand_core``'s ``seed_from_u64`` gives, so equal noisy counts also prove the
core's generator is the PCG64 NumPy implements. The floor is checked
against what an edge counter does, and the noise against the normal
distribution (P(|z| < ½), from ``math.erf``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ddmr.encoder import Encoder
from ddmr.reference import encoder as twin
from firmware_sim.drivers.odrive.axis import AxisConfig, AxisSim


def _core_counts(enc: Encoder, positions: np.ndarray) -> np.ndarray:
    return np.array([enc.count(float(p)) for p in positions])


@pytest.mark.parametrize("seed", [0, 1, 2017, 2**64 - 1])
@pytest.mark.parametrize("cpr,noise", [(1.0, 0.0), (8192.0, 0.0), (8192.0, 2.0), (1e6, 0.25)])
def test_core_counts_equal_the_reference_twin(seed, cpr, noise):
    positions = np.random.default_rng(seed % 1000).uniform(-50.0, 50.0, 2000)
    positions[:4] = [0.0, -0.0, 1.0 / cpr, -1.0 / cpr]
    core = _core_counts(Encoder(cpr, noise, seed), positions)
    ref = twin.Encoder(cpr, noise, seed).counts(positions)
    assert core.tobytes() == ref.tobytes()
    reads = np.array([Encoder(cpr, noise, seed).read(float(p)) for p in positions[:1]])
    assert reads[0] == twin.Encoder(cpr, noise, seed).reads(positions[:1])[0]


def test_twin_refuses_seeds_outside_u64():
    with pytest.raises(ValueError, match="seed"):
        twin.pcg64_state(-1)
    with pytest.raises(ValueError, match="seed"):
        twin.pcg64_state(2**64)


def test_floor_like_an_incremental_encoder():
    enc = Encoder(4.0)
    # No edge yet before a quarter turn; one edge back as soon as it turns back.
    assert [enc.count(p) for p in (0.0, 0.2499, 0.25, 0.9999, -1e-12, -0.25, -0.2501)] == [
        0.0,
        0.0,
        1.0,
        3.0,
        -1.0,
        -1.0,
        -2.0,
    ]
    assert enc.read(1.3) == 1.25


def test_noise_is_normal_and_seeded():
    # floor(½ + z) == 0 exactly when −½ <= z < ½: probability erf(½/√2).
    n = 20_000
    counts = _core_counts(Encoder(1.0, 1.0, seed=5), np.full(n, 0.5))
    p = math.erf(0.5 / math.sqrt(2.0))
    frac = float(np.mean(counts == 0.0))
    assert abs(frac - p) < 5 * math.sqrt(p * (1 - p) / n), frac
    assert abs(float(np.mean(counts)) - 0.0) < 5 / math.sqrt(n) + 0.01  # E floor(½+z) = 0
    again = _core_counts(Encoder(1.0, 1.0, seed=5), np.full(100, 0.5))
    assert again.tobytes() == counts[:100].tobytes()
    other = _core_counts(Encoder(1.0, 1.0, seed=6), np.full(100, 0.5))
    assert other.tobytes() != counts[:100].tobytes()


def test_emulated_axis_counts_with_ddmr_encoder():
    cfg = AxisConfig(cpr=8192, encoder_noise=0.0)
    axis = AxisSim(0, cfg, np.random.default_rng(0))
    axis.pos = 0.3
    assert axis.encoder_counts() == math.floor(0.3 * 8192)
    axis.pos = -0.3 / 8192
    assert axis.encoder_counts() == -1  # floored, not rounded to 0
    noisy = AxisSim(0, AxisConfig(cpr=8192, encoder_noise=2.0), np.random.default_rng(3))
    same = Encoder(8192.0, 2.0, noisy.encoder.seed)
    for p in (0.0, 0.1, 0.2, -4.0):
        noisy.pos = p
        assert noisy.encoder_counts() == int(same.count(p))


@pytest.mark.parametrize(
    "args,name",
    [
        ((0.5,), "cpr"),
        ((math.nan,), "cpr"),
        ((8.0, -1.0), "noise_counts"),
        ((8.0, math.inf), "noise_counts"),
        ((8.0, 0.0, -1), "seed"),
        ((8.0, 0.0, 2**64), "seed"),
        ((8.0, 0.0, True), "seed"),
    ],
)
def test_bad_arguments_name_themselves(args, name):
    with pytest.raises(ValueError, match=f"^{name} must be"):
        Encoder(*args)


def test_bad_position_names_itself():
    with pytest.raises(ValueError, match=r"^position_rev must be"):
        Encoder(8.0).count(math.nan)
    with pytest.raises(TypeError, match=r"^position_rev must be"):
        Encoder(8.0).count("1")  # type: ignore[arg-type]
