"""ddmr over CAN: ODrive CAN Simple motor drivers and the fixed-rate controller.

- :mod:`ddmr.can.protocol`: frames, through the core's codec (``ddmr_core::drivers::odrive``).
- :mod:`ddmr.can.odometry`: the pose from encoder positions (the core's exact arcs).
- :mod:`ddmr.can.axis`: the host's view of the axes on a python-can bus.
- :mod:`ddmr.can.timing`: a loop on absolute deadlines and its jitter statistics.
- :mod:`ddmr.can.runner`: start-up, the 100 Hz tracking loop and shutdown (``ddmr run``).

The emulator of the drives and the robot is the separate package
``firmware_sim`` (``ddmr emulate``).

Names are imported on first use, so that ``ddmr --help`` does not load
python-can.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "AxisBus": "ddmr.can.axis",
    "BusCounters": "ddmr.can.axis",
    "ODriveAxis": "ddmr.can.axis",
    "open_bus": "ddmr.can.bus",
    "Odometry": "ddmr.can.odometry",
    "odometry_track": "ddmr.can.odometry",
    "DBC_PATH": "ddmr.can.protocol",
    "AxisError": "ddmr.can.protocol",
    "AxisState": "ddmr.can.protocol",
    "CanCodecError": "ddmr.can.protocol",
    "ControlMode": "ddmr.can.protocol",
    "Decoded": "ddmr.can.protocol",
    "InputMode": "ddmr.can.protocol",
    "decode": "ddmr.can.protocol",
    "encode": "ddmr.can.protocol",
    "set_input_vel": "ddmr.can.protocol",
    "RunConfig": "ddmr.can.runner",
    "RunError": "ddmr.can.runner",
    "RunSummary": "ddmr.can.runner",
    "run": "ddmr.can.runner",
    "FixedRateLoop": "ddmr.can.timing",
    "TimingStats": "ddmr.can.timing",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'ddmr.can' has no attribute {name!r}")
    return getattr(importlib.import_module(_EXPORTS[name]), name)


def __dir__() -> list[str]:
    return __all__
