"""scripts/uml/xstate-shim.c against the host kernel, on the host.

The shim lets linux.uml restore vector state through a 2696-byte
NT_X86_XSTATE buffer where the host's XSAVE area is larger (AMX). The truth
here is the kernel's own ptrace: ``xstate_probe.c`` (built with gcc here)
compares, on a stopped child using AVX-512 and AMX where the CPU has them,
what the preloaded shim's ``ptrace()`` does with what the raw system call
does. Runs on the host (the guest has no NT_X86_XSTATE regset of its own).
"""

from __future__ import annotations

import os
import platform
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SHIM = ROOT / "scripts" / "uml" / "xstate-shim.c"
PROBE = Path(__file__).with_name("xstate_probe.c")
UML_LEN = 2696  # UML 6.1's buffer: AVX-512 and PKRU, no AMX
# XTILECFG and XTILEDATA (state components 17, 18) start at 2752 and 2816 in
# the standard XSAVE format, past UML's buffer; every other user component
# (x87 ... PKRU, 0-9) ends by 2696.
AMX_BITS = (1 << 17) | (1 << 18)
EFAULT = 14


def in_uml() -> bool:
    return "User Mode Linux" in Path("/proc/cpuinfo").read_text()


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


def test_a_buffer_of_the_kernels_size_passes_through_unchanged(probe) -> None:
    """What UML gets on a host whose XSAVE area fits its buffer (no AMX)."""
    assert probe["full_get"] == 0 and probe["full_get_len"] == probe["kernel_size"]
    assert probe["full_get_same"] == 1
    assert probe["full_set"] == 0 and probe["full_set_same"] == 1


def test_umls_buffer_reads_the_kernels_bytes_without_the_components_it_lacks(probe) -> None:
    assert probe["small_get"] == 0
    assert probe["small_get_len"] == min(UML_LEN, probe["kernel_size"])
    assert probe["small_get_same"] == 1  # every byte but XSTATE_BV
    assert probe["small_get_untouched_after"] == 1  # nothing written past 2696
    if probe["kernel_size"] > UML_LEN:
        assert probe["small_get_bv"] == probe["raw_bv"] & ~AMX_BITS
    else:
        assert probe["small_get_bv"] == probe["raw_bv"]


def test_umls_buffer_writes_the_state_where_the_raw_call_is_refused(probe) -> None:
    if probe["kernel_size"] > UML_LEN:
        # The bug the shim exists for: the kernel refuses a short buffer.
        assert probe["small_raw_set"] == -EFAULT
        # Through the shim, the 2696 bytes (with a new xmm0) are the state
        # now, and the AMX tiles are in their init state.
        assert probe["small_set_bv"] & AMX_BITS == 0
    else:
        assert probe["small_raw_set"] == 0
    assert probe["small_set"] == 0 and probe["small_set_written"] == 1
