"""scripts/uml/xstate-shim.c against the host kernel, on the host.

The shim lets linux.uml restore vector state through a 2696-byte
NT_X86_XSTATE buffer where the host's XSAVE area is larger (AMX). The truth
here is the kernel's own ptrace: ``xstate_probe.c`` (built with gcc here)
compares, on a stopped child using AVX-512 and AMX where the CPU has them,
what the preloaded shim's ``ptrace()`` does with what the raw system call
does. Runs on the host (the guest has no NT_X86_XSTATE regset of its own).

Every expectation is derived from this host's own figures, which the probe
reads: the kernel's XSAVE size K (the length a full GETREGSET reports),
CPUID leaf 0xD's size and component offsets, and so which enabled state
components end past UML's buffer (``beyond_bv``). K may be smaller than
UML's buffer (AMD's AVX-512 layout: 2432 bytes; AVX only: 832), equal to it
(Intel with AVX-512 and PKRU) or larger (Intel with AMX: 11008). The same
logic under simulated hosts of every size, on any CPU, is in
``test_xstate_shim_model.py``.
"""

from __future__ import annotations

import os
import platform
import shutil
import subprocess
from pathlib import Path

import pytest

from .helpers import in_uml

ROOT = Path(__file__).resolve().parents[2]
SHIM = ROOT / "scripts" / "uml" / "xstate-shim.c"
PROBE = Path(__file__).with_name("xstate_probe.c")
UML_LEN = 2696  # UML 6.1's buffer: AVX-512 and PKRU in Intel's layout
EFAULT = 14


pytestmark = [
    pytest.mark.skipif(platform.machine() != "x86_64", reason="the shim is for x86-64 hosts"),
    pytest.mark.skipif(in_uml(), reason="checks the shim against the host kernel, not UML's"),
]


def gcc(*args: str) -> None:
    cc = shutil.which("gcc")
    if cc is None:
        pytest.fail("gcc is needed to build the shim and the probe")
    done = subprocess.run([cc, "-O2", "-Wall", "-Wextra", *args], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


@pytest.fixture(scope="module")
def probe(tmp_path_factory: pytest.TempPathFactory) -> dict[str, int]:
    d = tmp_path_factory.mktemp("xstate")
    gcc("-fPIC", "-shared", "-o", str(d / "shim.so"), str(SHIM), "-ldl")
    gcc("-o", str(d / "probe"), str(PROBE))
    env = {**os.environ, "LD_PRELOAD": str(d / "shim.so")}
    done = subprocess.run([str(d / "probe")], capture_output=True, text=True, env=env, timeout=60)
    assert done.returncode == 0, done.stderr
    return {k: int(v, 0) for k, v in (f.split("=", 1) for f in done.stdout.split())}


def test_the_shim_reads_the_kernels_size_from_cpuid(probe) -> None:
    """The shim's K comes from CPUID.(0xD,0).EBX; the kernel's from XCR0's
    features too: they must agree, or the shim would cut at the wrong place."""
    assert probe["cpuid_size"] == probe["kernel_size"]
    assert probe["kernel_size"] % 64 == 0 and probe["kernel_size"] >= 576


def test_a_buffer_of_the_kernels_size_passes_through_unchanged(probe) -> None:
    """What UML gets on a host whose XSAVE area fits its buffer (no AMX)."""
    assert probe["full_get"] == 0 and probe["full_get_len"] == probe["kernel_size"]
    assert probe["full_get_same"] == 1
    assert probe["full_set"] == 0 and probe["full_set_same"] == 1


def test_umls_buffer_reads_the_kernels_bytes_without_the_components_it_lacks(probe) -> None:
    """GETREGSET with 2696 bytes: the kernel's first min(2696, K) bytes, with
    XSTATE_BV claiming no component that ends past the buffer."""
    assert probe["small_get"] == 0
    assert probe["small_get_len"] == min(UML_LEN, probe["kernel_size"])
    assert probe["small_get_same"] == 1  # every byte but XSTATE_BV
    assert probe["small_get_untouched_after"] == 1  # nothing written past them
    assert probe["small_get_bv"] == probe["raw_bv"] & ~probe["beyond_bv"]
    if probe["kernel_size"] <= UML_LEN:
        assert probe["beyond_bv"] == 0  # everything the kernel has fits


def test_umls_buffer_writes_the_state_where_the_raw_call_is_refused(probe) -> None:
    """SETREGSET with 2696 bytes: the kernel needs a whole area of K bytes
    after cutting the buffer to K, so the raw call is refused exactly when
    K > 2696; through the shim it always writes the bytes given."""
    expected_raw = -EFAULT if probe["kernel_size"] > UML_LEN else 0
    assert probe["small_raw_set"] == expected_raw
    assert probe["small_set"] == 0 and probe["small_set_written"] == 1
    # Components past the buffer (AMX tiles) are left in their init state.
    assert probe["small_set_bv"] & probe["beyond_bv"] == 0
