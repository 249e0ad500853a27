"""firmware_sim: an emulator of two motor drivers and the robot they move.

Its drives' axis models are found through ddmr's one driver registry
(``ddmr.can.drivers.DRIVERS``, :func:`firmware_sim.drivers.get_emulated`);
the one it has speaks ODrive's CAN Simple protocol on a python-can bus (SocketCAN
``vcan0`` or ``can0``, or python-can's in-process ``virtual`` bus), so the
controller (``ddmr run``) can be driven exactly as it would drive two real
drives. The robot's ground-truth pose is integrated with ddmr's RK4 from the
wheels' actual speeds and can be logged for evaluation; the controller never
sees it.

Run it as ``ddmr emulate --interface socketcan --channel vcan0``, or import
:class:`Emulator` for tests.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "AxisConfig": "firmware_sim.drivers.odrive.axis",
    "AxisSim": "firmware_sim.drivers.odrive.axis",
    "get_emulated": "firmware_sim.drivers",
    "DEFAULT_START": "firmware_sim.emulator",
    "LOG_COLUMNS": "firmware_sim.emulator",
    "Emulator": "firmware_sim.emulator",
    "EmulatorConfig": "firmware_sim.emulator",
    "make_config": "firmware_sim.emulator",
    "GroundTruth": "firmware_sim.plant",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    # Imported on first use, so that `ddmr --help` does not load python-can.
    if name not in _EXPORTS:
        raise AttributeError(f"module 'firmware_sim' has no attribute {name!r}")
    return getattr(importlib.import_module(_EXPORTS[name]), name)
