"""scripts/uml/xstate-shim.c's logic under simulated hosts, on any CPU.

``test_xstate_shim.py`` checks the shim against this machine's kernel, so it
sees one XSAVE size only. Here the shim is built with ``-DXSTATE_SHIM_MODEL``
(its decision and buffer arithmetic, without CPUID or the ptrace()
override) and ``xstate_shim_regset`` is driven through ctypes with a model of
the kernel's NT_X86_XSTATE regset, for hosts whose XSAVE area is smaller
than, equal to and larger than UML's 2696-byte buffer.

The model follows the kernel's rules (``ptrace_regset()`` in
kernel/ptrace.c, ``xstateregs_get/set()`` in arch/x86/kernel/fpu/regset.c,
``validate_user_xstate_header()`` in arch/x86/kernel/fpu/xstate.c):

- an ``iov_len`` that is not a multiple of 8 is refused (EINVAL), and a
  longer one is first cut to K, the XSAVE size;
- GETREGSET writes the first ``iov_len`` bytes of the standard-format area
  (components absent from XSTATE_BV as their init state, zeros) and sets
  ``iov_len`` to what it wrote;
- SETREGSET needs exactly K bytes after the cut (EFAULT otherwise), an
  XSTATE_BV within the enabled components, XCOMP_BV and the reserved header
  bytes zero (EINVAL otherwise); a component whose bit is clear is put in its
  init state.

The layouts are the CPUs' own (CPUID leaf 0xD offsets): AVX only; AMD Zen 4/5
with AVX-512 (no PKRU offered to user space here, 2432 bytes); Intel with
AVX-512 and PKRU (2696, UML's own size); Intel with AMX (11008).
"""

from __future__ import annotations

import ctypes
import errno
import shutil
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from .helpers import in_uml

ROOT = Path(__file__).resolve().parents[2]
SHIM = ROOT / "scripts" / "uml" / "xstate-shim.c"
UML_LEN = 2696  # UML 6.1's buffer
PTRACE_GETREGSET = 0x4204
PTRACE_SETREGSET = 0x4205
PTRACE_PEEKUSER = 3
LEGACY = 512  # the FXSAVE area; the 64-byte XSAVE header follows
HEADER_END = LEGACY + 64

# Pure logic: once on the host is enough (UML's guest would only repeat it).
pytestmark = pytest.mark.skipif(in_uml(), reason="runs on the host")


@dataclass(frozen=True)
class Host:
    """An x86-64 host as the kernel sees it: XSAVE size and, for each enabled
    state component from 2 on, (offset, size) in the standard format."""

    name: str
    size: int
    components: dict[int, tuple[int, int]]

    @property
    def mask(self) -> int:
        """XCR0: x87 and SSE always, plus the listed components."""
        m = 0b11
        for i in self.components:
            m |= 1 << i
        return m

    def beyond(self, length: int) -> int:
        """Components not wholly inside the first ``length`` bytes."""
        return sum(1 << i for i, (off, n) in self.components.items() if off + n > length)


AVX = {2: (576, 256)}
HOSTS = [
    Host("avx-only", 832, AVX),
    # AMD EPYC (Zen 4/5): AVX-512 packed right after AVX.
    Host("amd-avx512", 2432, {**AVX, 5: (832, 64), 6: (896, 512), 7: (1408, 1024)}),
    # Intel: AVX-512 after the (unused) MPX slots, then PKRU.
    Host(
        "intel-avx512",
        2696,
        {**AVX, 5: (1088, 64), 6: (1152, 512), 7: (1664, 1024), 9: (2688, 8)},
    ),
    # Intel Sapphire Rapids and later: AMX tiles past UML's buffer.
    Host(
        "intel-amx",
        11008,
        {
            **AVX,
            5: (1088, 64),
            6: (1152, 512),
            7: (1664, 1024),
            9: (2688, 8),
            17: (2752, 64),
            18: (2816, 8192),
        },
    ),
]


@dataclass
class Kernel:
    """The kernel's NT_X86_XSTATE regset for one stopped tracee of ``host``."""

    host: Host
    legacy: bytes
    bv: int
    parts: dict[int, bytes]
    calls: list[tuple[int, int, int]] = field(default_factory=list)  # (req, len, base)

    def area(self) -> bytes:
        """The standard-format area GETREGSET copies out."""
        a = bytearray(self.host.size)
        a[:LEGACY] = self.legacy
        a[LEGACY : LEGACY + 8] = self.bv.to_bytes(8, "little")
        for i, (off, n) in self.host.components.items():
            if self.bv >> i & 1:
                a[off : off + n] = self.parts[i]
        return bytes(a)

    def regset(self, req: int, iov: Iovec) -> int:
        self.calls.append((req, iov.iov_len, iov.iov_base or 0))
        if iov.iov_len % 8:
            return -errno.EINVAL
        length = min(iov.iov_len, self.host.size)
        if req == PTRACE_GETREGSET:
            ctypes.memmove(iov.iov_base, self.area(), length)
            iov.iov_len = length
            return 0
        if req != PTRACE_SETREGSET:
            return -errno.EIO
        if length != self.host.size:
            return -errno.EFAULT
        buf = ctypes.string_at(iov.iov_base, length)
        bv = int.from_bytes(buf[LEGACY : LEGACY + 8], "little")
        if bv & ~self.host.mask or any(buf[LEGACY + 8 : HEADER_END]):
            return -errno.EINVAL
        self.legacy, self.bv = buf[:LEGACY], bv
        for i, (off, n) in self.host.components.items():
            self.parts[i] = buf[off : off + n] if bv >> i & 1 else bytes(n)
        return 0


class Iovec(ctypes.Structure):
    _fields_ = [("iov_base", ctypes.c_void_p), ("iov_len", ctypes.c_size_t)]


class XstateHost(ctypes.Structure):
    _fields_ = [("size", ctypes.c_size_t), ("component_end", ctypes.c_size_t * 64)]


KERNEL_FN = ctypes.CFUNCTYPE(ctypes.c_long, ctypes.c_int, ctypes.c_int, ctypes.POINTER(Iovec))


@pytest.fixture(scope="module")
def shim(tmp_path_factory: pytest.TempPathFactory) -> ctypes.CDLL:
    cc = shutil.which("gcc")
    if cc is None:
        pytest.fail("gcc is needed to build the shim's model")
    out = tmp_path_factory.mktemp("xstate-model") / "model.so"
    flags = ["-O2", "-Wall", "-Wextra", "-Werror", "-DXSTATE_SHIM_MODEL", "-fPIC", "-shared"]
    done = subprocess.run([cc, *flags, "-o", str(out), str(SHIM)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    lib = ctypes.CDLL(str(out))
    lib.xstate_shim_regset.restype = ctypes.c_long
    lib.xstate_shim_regset.argtypes = [
        ctypes.POINTER(XstateHost),
        ctypes.c_int,
        ctypes.c_int,
        ctypes.POINTER(Iovec),
        KERNEL_FN,
    ]
    return lib


def host_struct(host: Host) -> XstateHost:
    h = XstateHost(size=host.size)
    for i, (off, n) in host.components.items():
        h.component_end[i] = off + n
    return h


class Tracee:
    """A simulated tracee: the kernel model and the shim's entry point."""

    def __init__(self, lib: ctypes.CDLL, host: Host, kernel: Kernel) -> None:
        self.lib, self.host, self.kernel = lib, host, kernel
        self.c_host = host_struct(host)
        self.fn = KERNEL_FN(lambda req, _pid, iov: kernel.regset(req, iov.contents))

    def call(self, req: int, buf: ctypes.Array[ctypes.c_char], length: int) -> tuple[int, int]:
        iov = Iovec(ctypes.cast(buf, ctypes.c_void_p), length)
        ret = self.lib.xstate_shim_regset(ctypes.byref(self.c_host), req, 1234, iov, self.fn)
        return int(ret), int(iov.iov_len)


def kernel_for(host: Host, data: bytes, bv: int) -> Kernel:
    """A tracee whose state bytes are taken from ``data``."""
    parts = {i: data[off : off + n] for i, (off, n) in host.components.items()}
    return Kernel(host, data[:LEGACY], bv & host.mask, parts)


def patterned(host: Host) -> Kernel:
    data = bytes((i * 7 + 3) % 251 for i in range(host.size))
    return kernel_for(host, data, host.mask)


def header_bv(raw: bytes) -> int:
    return int.from_bytes(raw[LEGACY : LEGACY + 8], "little")


def without_bv(raw: bytes) -> bytes:
    return raw[:LEGACY] + raw[LEGACY + 8 :]


@pytest.mark.parametrize("host", HOSTS, ids=lambda h: h.name)
def test_umls_buffer_reads_what_the_kernel_can_give(shim: ctypes.CDLL, host: Host) -> None:
    """GETREGSET with 2696 bytes: the first min(2696, K) bytes of the state,
    nothing written past them, XSTATE_BV claiming only what fits."""
    kernel = patterned(host)
    t = Tracee(shim, host, kernel)
    buf = ctypes.create_string_buffer(b"\xee" * UML_LEN, UML_LEN)
    ret, got = t.call(PTRACE_GETREGSET, buf, UML_LEN)
    assert ret == 0
    assert got == min(UML_LEN, host.size)
    raw = buf.raw
    full = kernel.area()
    assert without_bv(raw[:got]) == without_bv(full[:got])
    assert raw[got:] == b"\xee" * (UML_LEN - got)
    assert header_bv(raw) == kernel.bv & ~host.beyond(UML_LEN)


@pytest.mark.parametrize("host", HOSTS, ids=lambda h: h.name)
def test_umls_buffer_writes_where_the_raw_call_is_refused(shim: ctypes.CDLL, host: Host) -> None:
    """SETREGSET with 2696 bytes: refused by the kernel itself exactly when
    K > 2696; through the shim the bytes given become the state, and the
    components past the buffer their init state."""
    kernel = patterned(host)
    buf = ctypes.create_string_buffer(UML_LEN)
    ctypes.memmove(buf, kernel.area(), min(UML_LEN, host.size))
    buf[160] = b"\x42"  # a byte of xmm0 in the FXSAVE area
    given_bytes = buf.raw[: min(UML_LEN, host.size)]

    raw_iov = Iovec(ctypes.cast(buf, ctypes.c_void_p), UML_LEN)
    raw_ret = kernel.regset(PTRACE_SETREGSET, raw_iov)
    assert raw_ret == (-errno.EFAULT if host.size > UML_LEN else 0)

    kernel = patterned(host)  # fresh state again
    ret, _ = Tracee(shim, host, kernel).call(PTRACE_SETREGSET, buf, UML_LEN)
    assert ret == 0
    after = kernel.area()
    n = len(given_bytes)
    beyond = host.beyond(UML_LEN)
    assert kernel.bv == host.mask & ~beyond
    assert without_bv(after[:n]) == without_bv(given_bytes)
    for i, (off, size) in host.components.items():
        if beyond >> i & 1:
            assert after[off : off + size] == bytes(size)


@pytest.mark.parametrize("host", HOSTS, ids=lambda h: h.name)
@pytest.mark.parametrize("req", [PTRACE_GETREGSET, PTRACE_SETREGSET])
def test_a_buffer_of_the_kernels_size_or_more_goes_through_unchanged(
    shim: ctypes.CDLL, host: Host, req: int
) -> None:
    for length in (host.size, host.size + 64, max(host.size, UML_LEN) + 8):
        kernel = patterned(host)
        buf = ctypes.create_string_buffer(kernel.area(), length)
        base = ctypes.cast(buf, ctypes.c_void_p).value
        ret, got = Tracee(shim, host, kernel).call(req, buf, length)
        assert kernel.calls == [(req, length, base)]  # the caller's own iovec
        assert ret == 0
        assert got == (host.size if req == PTRACE_GETREGSET else length)


@pytest.mark.parametrize("host", HOSTS, ids=lambda h: h.name)
def test_what_the_shim_does_not_handle_reaches_the_kernel_as_it_is(
    shim: ctypes.CDLL, host: Host
) -> None:
    """Other requests, buffers without the whole XSAVE header, and lengths
    the kernel refuses are passed on untouched, so the kernel's own answer
    (EINVAL for a length not a multiple of 8) is what the caller gets."""
    cases = [(PTRACE_PEEKUSER, 1000), (PTRACE_GETREGSET, 512), (PTRACE_SETREGSET, 568)]
    cases += [(PTRACE_GETREGSET, 2700), (PTRACE_SETREGSET, 1001)]
    for req, length in cases:
        kernel = patterned(host)
        buf = ctypes.create_string_buffer(max(length, 8))
        base = ctypes.cast(buf, ctypes.c_void_p).value
        ret, _ = Tracee(shim, host, kernel).call(req, buf, length)
        assert kernel.calls == [(req, length, base)]
        if length % 8:
            assert ret == -errno.EINVAL


def test_a_host_without_xsave_is_left_alone(shim: ctypes.CDLL) -> None:
    host = Host("no-xsave", 0, {})
    kernel = Kernel(host, bytes(LEGACY), 0, {})
    buf = ctypes.create_string_buffer(UML_LEN)
    base = ctypes.cast(buf, ctypes.c_void_p).value
    Tracee(shim, host, kernel).call(PTRACE_GETREGSET, buf, UML_LEN)
    assert kernel.calls == [(PTRACE_GETREGSET, UML_LEN, base)]


def test_a_reentrant_call_gets_its_own_scratch_area(shim: ctypes.CDLL) -> None:
    """A signal handler may call ptrace() while the shim's static buffer is in
    use: the inner call must get a scratch area of its own."""
    host = HOSTS[-1]
    outer, inner = patterned(host), kernel_for(host, bytes(range(256)) * 43, host.mask)
    inner_buf = ctypes.create_string_buffer(UML_LEN)
    inner_tracee = Tracee(shim, host, inner)
    results: list[tuple[int, int]] = []

    def outer_regset(req: int, _pid: int, iov: ctypes._Pointer[Iovec]) -> int:
        if not results:
            results.append(inner_tracee.call(PTRACE_GETREGSET, inner_buf, UML_LEN))
        return outer.regset(req, iov.contents)

    fn = KERNEL_FN(outer_regset)
    outer_buf = ctypes.create_string_buffer(UML_LEN)
    iov = Iovec(ctypes.cast(outer_buf, ctypes.c_void_p), UML_LEN)
    ret = shim.xstate_shim_regset(ctypes.byref(host_struct(host)), PTRACE_GETREGSET, 1, iov, fn)
    assert ret == 0 and results == [(0, UML_LEN)]
    assert without_bv(outer_buf.raw) == without_bv(outer.area()[:UML_LEN])
    assert without_bv(inner_buf.raw) == without_bv(inner.area()[:UML_LEN])


@st.composite
def states(draw: st.DrawFn) -> tuple[Host, Kernel, int]:
    host = draw(st.sampled_from(HOSTS))
    data = draw(st.binary(min_size=host.size, max_size=host.size))
    bv = draw(st.integers(0, host.mask))
    # Any buffer holding the header, up to past K, in the kernel's 8-byte units.
    length = 8 * draw(st.integers(HEADER_END // 8, (host.size + 128) // 8))
    return host, kernel_for(host, data, bv), length


@given(states())
def test_any_state_and_length_round_trips_through_the_shim(
    shim: ctypes.CDLL, case: tuple[Host, Kernel, int]
) -> None:
    """For every state, component mask and buffer length: a GETREGSET through
    the shim gives the kernel's bytes for that length with XSTATE_BV cut to
    what fits; writing that buffer back with SETREGSET succeeds and leaves
    the state as read, but for the components the buffer could not hold,
    which are in their init state."""
    host, kernel, length = case
    before = kernel.area()
    t = Tracee(shim, host, kernel)
    buf = ctypes.create_string_buffer(length)
    ret, got = t.call(PTRACE_GETREGSET, buf, length)
    assert ret == 0 and got == min(length, host.size)
    lost = host.beyond(got) & kernel.bv
    assert without_bv(buf.raw[:got]) == without_bv(before[:got])
    assert header_bv(buf.raw) == kernel.bv & ~lost

    ret, _ = t.call(PTRACE_SETREGSET, buf, got)
    assert ret == 0
    assert kernel.bv == header_bv(before) & ~lost
    expected = bytearray(before)
    expected[LEGACY : LEGACY + 8] = kernel.bv.to_bytes(8, "little")
    for i, (off, size) in host.components.items():
        if lost >> i & 1:
            expected[off : off + size] = bytes(size)
    assert kernel.area() == bytes(expected)
