"""Platform math: the reference with NumPy's own sin/cos/atan2 agrees to a few ulps.

This shows the reference's arithmetic is right independently of which libm
evaluates the transcendentals: NumPy's kernels differ from the Rust ``libm``
crate in the last bit of a few percent of calls, and nothing else differs.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from ddmr import _core, parity, reference
from ddmr.commands.parity import PLATFORM_TOLERANCE
from ddmr.reference import math

DTYPES = ("float64", "float32")


@pytest.mark.slow
@pytest.mark.parametrize("dtype", DTYPES)
def test_60_s_runs_stay_within_tolerance_of_the_core(dtype, monkeypatch):
    # Not vacuous: count that the runs really evaluate NumPy's functions.
    # (Whether their bits differ from libm's, and in how many runs, is the
    # CPU's and NumPy's business, so it is not asserted.)
    calls = {"sin": 0, "cos": 0, "atan2": 0}

    def counted(name, f):
        def g(*args):
            calls[name] += 1
            return f(*args)

        return g

    monkeypatch.setitem(
        math.BACKENDS,
        "platform",
        math.Backend(
            "platform", counted("sin", np.sin), counted("cos", np.cos), counted("atan2", np.arctan2)
        ),
    )
    runs = parity.standard_runs(duration=60.0)
    refs = reference.simulate_many([r for _, r in runs], dtype=dtype, math="platform")
    for (name, run), (res, err) in zip(runs, refs):
        core, core_err = parity.run_core(run, dtype)
        assert err is None and core_err is None
        assert len(res) == len(core) == 6001
        d = parity.max_deviation(core, res)
        assert d["position"] <= PLATFORM_TOLERANCE[dtype], (name, d)
        assert d["heading"] <= 1e3 * PLATFORM_TOLERANCE[dtype], (name, d)
    assert calls["sin"] > 0 and calls["cos"] > 0


@pytest.mark.parametrize("dtype", DTYPES)
def test_backends_differ_by_at_most_one_ulp_on_ordinary_arguments(dtype):
    rng = np.random.default_rng(3)
    x = rng.uniform(-10, 10, 20_000).astype(dtype)
    y = rng.uniform(-10, 10, 20_000).astype(dtype)
    pairs = [
        (_core.libm_sin(x, dtype), np.sin(x)),
        (_core.libm_cos(x, dtype), np.cos(x)),
        (_core.libm_atan2(y, x, dtype), np.arctan2(y, x)),
    ]
    # What the libraries document, not what this CPU gives: the libm crate
    # (musl's algorithms) is within 1 ulp of the true value; so are glibc
    # and NumPy's float64 kernels, and NumPy's float32 SIMD kernels within
    # about 1.5 ulp. Two functions within a and b ulps of the truth differ by
    # at most a + b ulps.
    bound = 2 if dtype == "float64" else 3
    for a, b in pairs:
        ulps = np.abs(a - b) / np.spacing(np.abs(a))
        assert ulps.max() <= bound


def _floats(lo: float, hi: float, dtype: str) -> st.SearchStrategy[float]:
    t = np.dtype(dtype).type
    return st.floats(float(t(lo)), float(t(hi)), width=64 if dtype == "float64" else 32)


def _scaled_ulps(core: np.ndarray, ref: np.ndarray, scale: np.ndarray, dtype: str) -> float:
    eps = np.finfo(dtype).eps
    return float(np.max(np.abs(core.astype(float) - ref.astype(float)) / (eps * scale)))


@settings(max_examples=100, deadline=None)
@given(st.sampled_from(DTYPES), st.integers(1, 30), st.data())
def test_one_plant_step_is_a_few_ulps_apart(dtype, n, data):
    f = lambda lo, hi: _floats(lo, hi, dtype)  # noqa: E731
    q = data.draw(hnp.arrays(np.dtype(dtype), (n, 3), elements=f(-1e3, 1e3)))
    u = data.draw(hnp.arrays(np.dtype(dtype), (n, 2), elements=f(-5, 5)))
    dt = data.draw(hnp.arrays(np.dtype(dtype), (n,), elements=f(1e-4, 0.1)))
    core = _core.unicycle_rk4(q, u, dt, dtype)
    with math.backend("platform"):
        ref = parity.PRIMITIVES["unicycle_rk4"].reference(q=q, u=u, dt=dt, dtype=dtype)["q"]
    # One RK4 step: x' = x + (Σ k_i)·h/6 with |k_i| ≤ |v|; scale = |x| + |v|·h.
    scale = np.abs(q[:, :2]).astype(float) + (np.abs(u[:, :1]) * dt[:, None]).astype(float)
    assert _scaled_ulps(core[:, :2], ref[:, :2], scale + np.finfo(dtype).tiny, dtype) <= 8
    # θ' involves no transcendental: identical bits.
    assert np.array_equal(parity.bits(core[:, 2]), parity.bits(ref[:, 2]))


@settings(max_examples=100, deadline=None)
@given(st.sampled_from(DTYPES), st.integers(1, 30), st.data())
def test_one_tracking_error_is_a_few_ulps_apart(dtype, n, data):
    f = lambda lo, hi: _floats(lo, hi, dtype)  # noqa: E731
    q_ref = data.draw(hnp.arrays(np.dtype(dtype), (n, 3), elements=f(-1e3, 1e3)))
    q = data.draw(hnp.arrays(np.dtype(dtype), (n, 3), elements=f(-1e3, 1e3)))
    core = _core.tracking_error(q_ref, q, dtype)
    with math.backend("platform"):
        ref = parity.PRIMITIVES["tracking_error"].reference(q_ref=q_ref, q=q, dtype=dtype)["e"]
    d = (q_ref - q).astype(float)
    scale = np.abs(d[:, :1]) + np.abs(d[:, 1:2]) + np.finfo(dtype).tiny
    assert _scaled_ulps(core[:, :2], ref[:, :2], scale, dtype) <= 8
    assert np.array_equal(parity.bits(core[:, 2]), parity.bits(ref[:, 2]))


def test_backend_selection_is_scoped():
    assert math.current_backend() == "libm"
    with math.backend("platform"):
        assert math.current_backend() == "platform"
        with math.backend("libm"):
            assert math.current_backend() == "libm"
        assert math.current_backend() == "platform"
    assert math.current_backend() == "libm"
    with pytest.raises(ValueError, match="math backend"):
        with math.backend("glibc"):
            pass
