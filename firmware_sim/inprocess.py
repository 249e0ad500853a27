"""The emulator in the controller's own process: ``ddmr run --emulate``.

Each emulated driver's ``start`` (:class:`firmware_sim.drivers.EmulatedDriver`)
comes here; ddmr reaches that driver through its registry
(``ddmr.can.drivers``), not by importing this package.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence

import can

from ddmr.robotfile import RobotFile
from firmware_sim.emulator import Emulator, make_config
from firmware_sim.robot import emulator_config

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
    bus: can.BusABC,
    *,
    left_node: int | None = None,
    right_node: int | None = None,
    start: Sequence[float],
    robot: RobotFile | None = None,
    dynamics: bool | None = None,
    driver: str = "odrive",
) -> InProcessEmulator:
    """Two emulated axes answering on ``bus`` from a background thread.

    With ``robot``, the drives and the robot are the robot file's
    (:func:`firmware_sim.robot.emulator_config`; ``dynamics`` as there), and
    ``left_node``/``right_node``, if given, must be the file's; without it,
    a TurtleBot3 Burger on nodes ``left_node`` and ``right_node``.
    ``driver``: the emulated drives' protocol, by registry name.
    """
    if robot is None:
        if left_node is None or right_node is None:
            raise ValueError("left_node and right_node are needed without a robot")
        cfg = make_config(left_node=left_node, right_node=right_node, start=start, driver=driver)
    else:
        for name, given, own in (
            ("left_node", left_node, robot.left.node),
            ("right_node", right_node, robot.right.node),
        ):
            if given is not None and given != own:
                raise ValueError(f"{name} must be the robot's ({own}), got {given!r}")
        cfg = emulator_config(robot, start=start, dynamics=dynamics, driver=driver)
    emu = Emulator(bus, cfg)
    return InProcessEmulator(emu, emu.run_in_thread())
