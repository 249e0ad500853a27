"""The emulator in the controller's own process: ``ddmr run --emulate``.

Registered with ddmr as the ``odrive`` entry point of ``ddmr.emulators``
(pyproject.toml), so that ddmr finds it without importing this package by
name.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence

import can

from firmware_sim.emulator import Emulator, make_config

__all__ = ["InProcessEmulator", "start"]


class InProcessEmulator:
    """An :class:`Emulator` on its own thread; :meth:`stop` ends and joins it."""

    def __init__(self, emulator: Emulator, thread: threading.Thread):
        self.emulator = emulator
        self._thread = thread

    @property
    def pose(self) -> tuple[float, float, float]:
        """The robot's true pose (m, m, rad)."""
        return self.emulator.pose

    def stop(self) -> None:
        self.emulator.stop()
        self._thread.join(2.0)


def start(
    bus: can.BusABC, *, left_node: int, right_node: int, start: Sequence[float]
) -> InProcessEmulator:
    """Two emulated axes answering on ``bus`` from a background thread."""
    emu = Emulator(bus, make_config(left_node=left_node, right_node=right_node, start=start))
    return InProcessEmulator(emu, emu.run_in_thread())
