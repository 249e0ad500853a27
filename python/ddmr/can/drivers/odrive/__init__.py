"""ODrive CAN Simple (firmware 0.6) behind the motor-driver seam.

- :mod:`~ddmr.can.drivers.odrive.protocol`: every message of the 0.6 DBC, through the core's codec.
- :mod:`~ddmr.can.drivers.odrive.driver`: :data:`DRIVER`, the seam's
  :class:`~ddmr.can.drivers.MotorDriver`.
- :mod:`~ddmr.can.drivers.odrive.axis`: :class:`ODriveAxis`, an axis with ODrive's own commands.
"""

from __future__ import annotations

from ddmr.can.drivers.odrive.axis import ODriveAxis
from ddmr.can.drivers.odrive.driver import DRIVER, ODriveDriver

__all__ = ["DRIVER", "ODriveAxis", "ODriveDriver"]
