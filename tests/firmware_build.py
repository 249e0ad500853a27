"""Building a firmware crate for the QEMU tests (test_parity_cortex_m4.py,
test_firmware_qemu.py, test_firmware_build.py): skipped, with the reason,
where qemu-system-arm or the Cortex-M4F Rust target is missing; and
checking what the wheel loop's firmware says it runs."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path
from typing import Any

import pytest

from ddmr import laws
from ddmr.robotfile import RobotFile

#: The wheel loop's firmware crate.
WHEEL_LOOP = Path(__file__).resolve().parent.parent / "crates" / "ddmr-fw"


def have_thumb_target() -> bool:
    if shutil.which("rustup") is None:
        return shutil.which("cargo") is not None  # a toolchain without rustup: try
    out = subprocess.run(
        ["rustup", "target", "list", "--installed"], capture_output=True, text=True
    )
    return "thumbv7em-none-eabihf" in out.stdout


def skip_without_qemu() -> None:
    """Skips the test, with the reason, without QEMU or the Rust target."""
    if shutil.which("qemu-system-arm") is None:
        pytest.skip("qemu-system-arm is not installed (apt-get install qemu-system-arm)")
    if not have_thumb_target():
        pytest.skip("the thumbv7em-none-eabihf Rust target is not installed")


def build_or_skip(crate: Path) -> None:
    """``cargo build --release`` in ``crate`` (its own workspace and target)."""
    skip_without_qemu()
    subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=crate, check=True, timeout=900)


def wheel_loop_elf_or_skip(out: Path) -> Path:
    """The wheel loop's ``qemu`` board with its default configuration, at
    ``out``: built and copied under the crate's build lock
    (:func:`ddmr.firmware.build.build_elf`), so a test building another
    configuration at the same time cannot replace it."""
    from ddmr.firmware.build import build_elf

    skip_without_qemu()
    return build_elf(WHEEL_LOOP, None, out)


def descriptor_numbers(words: str) -> tuple[list[str], list[float]]:
    """The kinds and the numbers of a descriptor as the firmware prints it
    (``linear:(scheduled:0.9,85.0)``, ``figure_eight:1.1/0.9,0.7/0.7,60.0``)."""
    kinds = re.findall(r"([a-z_]+):", words)
    numbers = re.sub(r"[a-z_]+:", " ", words)
    return kinds, [float(x) for x in re.split(r"[^-+0-9.eE]+", numbers) if x]


def host_descriptor(obj: Any) -> tuple[list[str], list[float]]:
    """The same, of a host object: its kind and parameter values (a Gains
    is the linear law with that gain form)."""
    kinds, numbers = [], []
    if laws.kind_of(obj) == "linear" and obj.kind != "linear":
        kinds.append("linear")
    kinds.append(obj.kind)
    for v in obj.params.values():
        numbers += [float(x) for x in (v if isinstance(v, tuple) else (v,))]
    return kinds, numbers


def check_config(config: dict[str, str], rf: RobotFile, law: Any, traj: Any, start: Any) -> None:
    """What the firmware says it runs is the robot file's, the law's and the
    reference's, as the host holds them."""
    c = config
    assert float(c["wheel_radius"]) == rf.robot.wheel_radius
    assert float(c["half_track"]) == rf.robot.half_track
    assert float(c["max_wheel_speed"]) == rf.robot.max_wheel_speed
    assert float(c["gear_ratio"]) == rf.gear_ratio
    assert c["right"] == f"{rf.right.node}/{rf.right.direction}"
    assert c["left"] == f"{rf.left.node}/{rf.left.direction}"
    assert float(c["rate"]) == rf.rate
    assert tuple(float(v) for v in c["start"].split(",")) == tuple(start)
    if law.kind == "ltv":  # its table: the grid's size (each gain is in every command)
        assert c["law"] == f"ltv:{law.params['v_nodes']}x{law.params['w_nodes']}"
    else:
        assert descriptor_numbers(c["law"]) == host_descriptor(law)
    if traj.kind == "sampled":
        assert c["reference"] == f"sampled:{len(traj.params['t'])}"
    else:
        assert descriptor_numbers(c["reference"]) == host_descriptor(traj)
