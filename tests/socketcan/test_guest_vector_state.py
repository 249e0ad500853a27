"""Vector registers survive context switches in the SocketCAN suite's machine.

Inside User-Mode Linux every switch saves and restores a process's x87, SSE,
AVX and AVX-512 state through ptrace (and, on AMX hosts, through
``scripts/uml/xstate-shim.c``). A wrong save or restore corrupts floating
point in every guest process, usually silently, so it is checked directly:
``vector_state.c`` (compiled here with gcc) fills the widest vector and
opmask registers with distinct values in 2 processes x 3 threads, yields
20 000 times each and compares every register. The expected counts come
from /proc/cpuinfo's flags and the registers the x86-64 architecture has.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

pytestmark = pytest.mark.vcan

SOURCE = Path(__file__).with_name("vector_state.c")


def cpu_flags() -> set[str]:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("flags"):
            return set(line.split(":", 1)[1].split())
    pytest.fail("/proc/cpuinfo has no flags line")


def widest(flags: set[str]) -> tuple[str, int, int]:
    """(mode, registers checked per round, opmask bits) for this CPU:
    zmm0-31 and k0-7 with AVX-512, ymm0-15 with AVX, else xmm0-15."""
    if "avx512f" in flags:
        return "avx512", 32 + 8, 64 if "avx512bw" in flags else 16
    if "avx" in flags:
        return "avx", 16, 0
    return "sse", 16, 0


def build(tmp_path: Path, *defines: str) -> Path:
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.fail("gcc is needed to build vector_state.c")
    exe = tmp_path / "vector_state"
    cc = [gcc, "-O2", "-Wall", "-Wextra", "-pthread", *defines, "-o", str(exe), str(SOURCE)]
    done = subprocess.run(cc, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return exe


def run(exe: Path, *args: int) -> tuple[int, dict[str, str], str]:
    # The timeout only keeps a hung guest from hanging the suite.
    done = subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True, timeout=600)
    fields = dict(item.split("=", 1) for item in done.stdout.split())
    return done.returncode, fields, done.stderr


def test_vector_registers_survive_context_switches(tmp_path: Path, report) -> None:
    processes, threads, rounds, yields = 2, 3, 1000, 20
    mode, per_round, opmask_bits = widest(cpu_flags())
    rc, got, err = run(build(tmp_path), processes, threads, rounds, yields)
    report(
        "guest_vector_state",
        checked_registers=int(got.get("checked_registers", 0)),
        mismatched_registers=int(got.get("mismatched_registers", -1)),
        context_switches=int(got.get("context_switches", 0)),
        yields=processes * threads * rounds * yields,
    )
    assert rc == 0, (got, err)
    # The premise: the threads were switched out while holding their values.
    assert int(got["context_switches"]) > 0
    assert got["mode"] == mode
    assert int(got["opmask_bits"]) == opmask_bits
    assert int(got["checked_registers"]) == processes * threads * rounds * per_round
    assert int(got["mismatched_registers"]) == 0


def test_the_check_sees_lost_vector_state(tmp_path: Path) -> None:
    """Built to destroy part of its own state after the yields, the program
    must report exactly that part lost: vzeroupper clears the bits above 127
    of registers 0-15 (ymm or zmm), and the SSE variant clears xmm15."""
    rounds = 2
    mode, _, _ = widest(cpu_flags())
    rc, got, err = run(build(tmp_path, "-DVECTOR_STATE_CORRUPT"), 1, 1, rounds, 1)
    lost_per_round = 1 if mode == "sse" else 16
    assert rc == 1, (got, err)
    assert int(got["mismatched_registers"]) == rounds * lost_per_round
    assert "mismatch: process 0 thread 0 round 0" in err
