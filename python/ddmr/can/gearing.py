"""Between a wheel and its motor: the gearbox and the way the motor is mounted.

The controller and the odometry work in wheel rad/s and wheel turns; an
ODrive counts motor turns. A gearbox of ``gear_ratio`` motor turns per wheel
turn multiplies speeds on the way out and divides positions on the way in;
a motor mounted mirrored (``direction = -1``, one motor of most real robots,
whose shafts face each other) turns its wheel backwards for a positive
command, so its sign flips both ways. Nothing else in ddmr knows about
either: :class:`~ddmr.can.axis.Axis` applies them at the bus.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Gearing"]


@dataclass(frozen=True)
class Gearing:
    """One wheel's gearbox and motor direction."""

    gear_ratio: float = 1.0  #: motor turns per wheel turn
    direction: int = 1  #: +1, or -1 for a motor mounted mirrored

    def __post_init__(self) -> None:
        g = self.gear_ratio
        if (
            isinstance(g, bool)
            or not isinstance(g, (int, float))
            or not (math.isfinite(g) and g > 0)
        ):
            raise ValueError(f"gear_ratio must be finite and > 0, got {g!r}")
        if isinstance(self.direction, bool) or self.direction not in (1, -1):
            raise ValueError(f"direction must be 1 or -1, got {self.direction!r}")

    def motor_vel(self, wheel_rad_s: float, dtype: str = "float64") -> float:
        """The motor's turn/s for a wheel speed in rad/s: ω/2π·gear·direction.

        In that order and in the controller's scalar ``dtype`` (float32 as on a
        Cortex-M4F): ω/2π is the core's ``rad_to_rev``, so with no gear and no
        mirroring the value is the core's own Set_Input_Vel value, bit for bit
        (tests/can/test_can_robot.py checks it against the core).
        """
        t = np.float32 if dtype == "float32" else np.float64
        rev = t(wheel_rad_s) / t(math.tau)
        return float(rev * t(self.gear_ratio) * t(self.direction))

    def wheel_turns(self, motor_turns: float) -> float:
        """The wheel's turns for the motor's encoder turns: turns·direction/gear."""
        return motor_turns * self.direction / self.gear_ratio

    def motor_speed(self, wheel_rev_s: float) -> float:
        """A speed bound (|rev/s| at the wheel) as the motor's turn/s."""
        return wheel_rev_s * self.gear_ratio
