"""Building a firmware crate for the QEMU tests (test_parity_cortex_m4.py,
test_firmware_qemu.py): skipped, with the reason, where qemu-system-arm or
the Cortex-M4F Rust target is missing."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest


def have_thumb_target() -> bool:
    if shutil.which("rustup") is None:
        return shutil.which("cargo") is not None  # a toolchain without rustup: try
    out = subprocess.run(
        ["rustup", "target", "list", "--installed"], capture_output=True, text=True
    )
    return "thumbv7em-none-eabihf" in out.stdout


def build_or_skip(crate: Path) -> None:
    """``cargo build --release`` in ``crate`` (its own workspace and target)."""
    if shutil.which("qemu-system-arm") is None:
        pytest.skip("qemu-system-arm is not installed (apt-get install qemu-system-arm)")
    if not have_thumb_target():
        pytest.skip("the thumbv7em-none-eabihf Rust target is not installed")
    subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=crate, check=True, timeout=900)
