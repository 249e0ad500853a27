"""ddmr over CAN: motor drivers (ODrive CAN Simple) and the fixed-rate controller.

- :mod:`ddmr.can.drivers`: the motor-driver seam and its registry; ODrive's
  CAN Simple in :mod:`ddmr.can.drivers.odrive` (frames through the core's
  codec, ``ddmr_core::drivers::odrive``). A vendor's names are imported
  from its own package, never from this vendor-neutral one.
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
    "Axis": "ddmr.can.axis",
    "AxisBus": "ddmr.can.axis",
    "BusCounters": "ddmr.can.axis",
    "MotorDriver": "ddmr.can.drivers",
    "backends": "ddmr.can.drivers",
    "get_driver": "ddmr.can.drivers",
    "open_bus": "ddmr.can.bus",
    "Odometry": "ddmr.can.odometry",
    "odometry_track": "ddmr.can.odometry",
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
