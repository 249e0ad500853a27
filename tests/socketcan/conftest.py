"""The SocketCAN suite: the emulator and the controller as separate processes
on a real SocketCAN bus, checked against can-utils and the emulator's ground
truth.

The tests marked ``vcan`` run only where the interface exists (``DDMR_VCAN``,
default ``vcan0``): on a Linux box after ``modprobe vcan; ip link add dev vcan0
type vcan; ip link set up vcan0``, or inside User-Mode Linux via
``scripts/socketcan-uml``, which ``scripts/test`` calls. Elsewhere they are
skipped; the others here (the UML shim's own checks) run on the host.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest

CHANNEL = os.environ.get("DDMR_VCAN", "vcan0")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    here = Path(__file__).parent
    if Path(f"/sys/class/net/{CHANNEL}").exists():
        return
    skip = pytest.mark.skip(
        reason=f"no SocketCAN interface {CHANNEL} here (scripts/socketcan-uml provides one)"
    )
    for item in items:
        if here in Path(item.fspath).parents and item.get_closest_marker("vcan"):
            item.add_marker(skip)


@pytest.fixture
def channel() -> str:
    return CHANNEL


@pytest.fixture
def can_utils() -> None:
    for tool in ("candump", "cansend"):
        if shutil.which(tool) is None:
            pytest.fail(f"{tool} (can-utils) is needed for the SocketCAN suite")


@pytest.fixture
def report():
    """Records a measured figure in $DDMR_SOCKETCAN_REPORT (JSON lines), if set."""

    def write(name: str, **values: float) -> None:
        print(f"{name}: {values}")
        path = os.environ.get("DDMR_SOCKETCAN_REPORT")
        if path:
            with open(path, "a") as f:
                f.write(json.dumps({"measure": name, **values}) + "\n")

    return write
