"""The same bits on a Cortex-M4F: the parity matrix run by the no_std core under QEMU.

``crates/ddmr-fw-qemu`` runs every run of ``parity.standard_runs`` (60 s,
6001 samples each) in f32 on the M4F's FPU and in f64 in software, on QEMU's
``mps2-an386`` board, and prints one digest per step (every bit of the
step's 20 values, see ``parity.step_digests``). The host core and the NumPy
reference must give the same digests at every step. It also designs the LTV
law's gain tables (the Riccati solve), which must be the host's bit for bit.

Needs ``qemu-system-arm`` (Debian package) and the ``thumbv7em-none-eabihf``
Rust target; skipped, with the reason, where either is missing.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest
from firmware_build import build_or_skip

from ddmr import parity, reference
from ddmr.controllers import WPILIB_QELEMS, WPILIB_RELEMS, ltv
from ddmr.reference import lqr

pytestmark = pytest.mark.qemu

CRATE = Path(__file__).resolve().parents[2] / "crates" / "ddmr-fw-qemu"
ELF = CRATE / "target" / "thumbv7em-none-eabihf" / "release" / "ddmr-fw-qemu"
QEMU = [
    "qemu-system-arm",
    "-machine",
    "mps2-an386",
    "-cpu",
    "cortex-m4",
    "-nographic",
    "-semihosting-config",
    "enable=on,target=native",
    "-kernel",
]


def _parse(text: str) -> dict[tuple[str, str], tuple[np.ndarray, str]]:
    """{(dtype, run name): (digests, end status)} from the firmware's output."""
    runs = {}
    key, digests = None, []
    for line in text.splitlines():
        if line.startswith("run "):
            _, dtype, name, _ = line.split()
            key, digests = (dtype, name), []
        elif line.startswith("end "):
            runs[key] = (np.array([int(h, 16) for h in digests], dtype=np.uint64), line)
            key = None
        elif key is not None:
            digests += line.split()
    return runs


@pytest.fixture(scope="module")
def firmware_output() -> str:
    build_or_skip(CRATE)
    done = subprocess.run([*QEMU, str(ELF)], capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-2000:]
    # QEMU writes semihosting output to stderr with target=native.
    return done.stdout + done.stderr


@pytest.mark.parametrize("dtype", ["float32", "float64"])
def test_cortex_m4f_matches_host_core_and_reference_at_every_step(firmware_output, dtype):
    fw = _parse(firmware_output)
    runs = parity.standard_runs(duration=60.0)
    refs = reference.simulate_many([r for _, r in runs], dtype=dtype)
    assert firmware_output.rstrip().endswith("done")
    assert {name for d, name in fw if d == dtype} == {name for name, _ in runs}
    for (name, run), (ref, ref_err) in zip(runs, refs):
        digests, end = fw[(dtype, name)]
        assert end == "end ok 6001", (name, end)
        core, core_err = parity.run_core(run, dtype)
        assert core_err is None and ref_err is None
        host = parity.step_digests(core)
        assert len(digests) == len(host) == 6001
        bad = np.flatnonzero(digests != host)
        assert bad.size == 0, f"{dtype} {name}: Cortex-M4F differs from the host from step {bad[0]}"
        assert np.array_equal(parity.step_digests(ref), digests), name


def test_cortex_m4f_designs_the_ltv_tables_of_the_host(firmware_output):
    """The Riccati solve in f64 on the M4F (software floating point) gives
    the host's gain tables and the reference's, every bit of every gain."""
    fw = {
        line.split()[1]: line.split()[2:]
        for line in firmware_output.splitlines()
        if line.startswith("ltv ")
    }
    host = {"wpilib": ltv(v_max=0.4), "eq15": ltv(v_max=0.4, w_max=1.0, w_nodes=4)}
    assert set(fw) == set(host)
    for name, law in host.items():
        p = law.params
        assert fw[name] != ["error"], name
        words = np.array([int(h, 16) for h in fw[name]], dtype=np.uint64)
        k = np.array(p["K"], dtype=np.float64)
        assert np.array_equal(words, k.reshape(-1).view(np.uint64)), name
        axes = [(p[f"{a}_start"], p[f"{a}_step"], p[f"{a}_nodes"]) for a in ("v", "w")]
        ref = lqr.gain_table(WPILIB_QELEMS, WPILIB_RELEMS, p["dt"], *axes)
        assert np.array_equal(words, ref.reshape(-1).view(np.uint64)), name


def test_digest_sees_a_single_bit():
    res = reference.simulate(
        parity.standard_trajectories()["circle"][0],
        parity.standard_gains()["scheduled"],
        duration=0.1,
        dtype="float32",
    )
    h = parity.step_digests(res)
    q = res.q.copy()
    q.view(np.uint32)[3, 1] ^= 1  # flip the last bit of y at step 3
    flipped = parity.step_digests(type(res)(**{**vars(res), "q": q}))
    assert np.flatnonzero(h != flipped).tolist() == [3]
