"""Building one of the firmware's boards (``qemu``, ``stm32f446``) with a
configuration, and what the ELF takes of the chip's memory.

The configuration file goes to cargo as ``DDMR_FW_CONFIG`` (``build.rs``
includes it). Every configuration builds in the crate's one target folder,
so the dependencies compile once and a new configuration recompiles only
the crate; a lock file makes each build and the copy of its ELF one step,
so that two processes building different configurations never hand each
other's ELF out.
"""

from __future__ import annotations

import fcntl
import os
import shutil
import struct
import subprocess
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from ddmr import outputs

__all__ = [
    "BOARDS",
    "BOARD_BIN",
    "TARGET",
    "Board",
    "Footprint",
    "build_elf",
    "find_crate",
    "footprint",
]

#: The Rust target of the Cortex-M4F with its FPU.
TARGET = "thumbv7em-none-eabihf"
#: The ``qemu`` board's binary in the crate.
BOARD_BIN = "ddmr-fw-qemu-board"


@dataclass(frozen=True)
class Board:
    """A board of the crate: its binary, the cargo features that select it,
    its chip's memories (bytes) and clock (Hz), in words for the summary."""

    bin: str
    features: tuple[str, ...]
    flash: int
    ram: int
    clock: float
    chip: str


#: The crate's boards by ``--board`` name (memories: memory-qemu.x and
#: memory-stm32f446.x; clocks: mps2-an386's 25 MHz, the STM32's 180 MHz PLL).
BOARDS = {
    "qemu": Board(BOARD_BIN, (), 4 << 20, 4 << 20, 25e6, "mps2-an386, Cortex-M4F"),
    "stm32f446": Board(
        "ddmr-fw-stm32f446",
        ("--no-default-features", "--features", "stm32f446"),
        512 << 10,
        128 << 10,
        180e6,
        "STM32F446, Cortex-M4F at 180 MHz, bxCAN1 at 250 kbit/s",
    ),
}
#: Where both boards put RAM (SRAM on the STM32, the data SSRAM on mps2-an386).
RAM_START = 0x2000_0000
#: A hang guard for cargo, never a performance bound.
BUILD_TIMEOUT = 1800.0


def find_crate(crate: str | os.PathLike[str] | None = None) -> Path:
    """The firmware crate: ``crate``, else ``crates/ddmr-fw`` under the
    current folder (a clone's root). Raises ValueError when it is not there."""
    path = Path(crate) if crate is not None else Path("crates") / "ddmr-fw"
    if not (path / "Cargo.toml").is_file() or not (path / "src" / "config.rs").is_file():
        where = (
            "give --crate DIR"
            if crate is not None
            else "run from the clone's root or give --crate DIR"
        )
        raise ValueError(
            f"crate: no firmware crate (Cargo.toml, src/config.rs) in {str(path)!r}: {where}"
        )
    return path.resolve()


@contextmanager
def _build_lock(crate: Path) -> Iterator[None]:
    """The crate's build lock (``target/.ddmr-fw-build.lock``), held for the block."""
    folder = crate / "target"
    folder.mkdir(exist_ok=True)
    with open(folder / ".ddmr-fw-build.lock", "a") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def build_elf(
    crate: Path, config: Path | None, out: Path, *, quiet: bool = True, board: str = "qemu"
) -> Path:
    """``cargo build --release`` of ``board`` (a key of :data:`BOARDS`) in
    ``crate`` with the configuration file ``config`` (None: the crate's
    default); the ELF copied to ``out`` before another build can replace it.

    Raises OSError when cargo is not installed, RuntimeError when the build
    fails (cargo's own messages are on stderr).
    """
    cargo = shutil.which("cargo")
    if cargo is None:
        raise OSError("cargo is not installed (https://rustup.rs), nor on PATH")
    b = BOARDS[board]
    cmd = [cargo, "build", "--release", *b.features, "--bin", b.bin]
    if quiet:
        cmd.append("--quiet")
    env = dict(os.environ)
    env.pop("DDMR_FW_CONFIG", None)
    if config is not None:
        env["DDMR_FW_CONFIG"] = str(config.resolve())
    with _build_lock(crate):
        rc = subprocess.run(cmd, cwd=crate, env=env, timeout=BUILD_TIMEOUT).returncode
        if rc != 0:
            raise RuntimeError(f"cargo build failed (exit status {rc}); its messages are above")
        elf = crate / "target" / TARGET / "release" / b.bin
        with outputs.replacing(out) as tmp:  # a whole ELF or none
            shutil.copyfile(elf, tmp)
    return out


@dataclass(frozen=True)
class Footprint:
    """Bytes of an ELF in the chip's memories: ``flash`` (code, constants
    and the initial values of ``.data``), ``ram`` (``.data``, ``.bss`` and
    the rest placed in RAM; the stack, which grows into what is left, is
    not counted: the firmware reports its high-water mark)."""

    flash: int
    ram: int


def footprint(elf: str | os.PathLike[str]) -> Footprint:
    """The :class:`Footprint` of a 32-bit little-endian ELF, from its
    section headers (what ``size -A`` reads). Raises ValueError for a file
    that is not one."""
    data = Path(elf).read_bytes()
    if data[:4] != b"\x7fELF" or data[4] != 1 or data[5] != 1:
        raise ValueError(f"elf: {os.fspath(elf)!r} is not a 32-bit little-endian ELF")
    (shoff,) = struct.unpack_from("<I", data, 0x20)
    shentsize, shnum, shstrndx = struct.unpack_from("<HHH", data, 0x2E)
    headers = [struct.unpack_from("<IIIIII", data, shoff + i * shentsize) for i in range(shnum)]
    names_at = headers[shstrndx][4]

    def name(offset: int) -> bytes:
        start = names_at + offset
        return data[start : data.index(b"\0", start)]

    flash = ram = 0
    SHF_ALLOC, SHT_NOBITS = 0x2, 8
    for name_off, sh_type, flags, addr, _, size in headers:
        # cortex-m-rt's .stack spans all the RAM left: reported as the
        # painted stack's high-water mark instead.
        if not flags & SHF_ALLOC or size == 0 or name(name_off) == b".stack":
            continue
        if addr >= RAM_START:
            ram += size
            if sh_type != SHT_NOBITS:
                flash += size  # .data's initial values are loaded from flash
        else:
            flash += size
    return Footprint(flash=flash, ram=ram)
