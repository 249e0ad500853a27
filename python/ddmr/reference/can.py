"""The arithmetic of ``ddmr_core::can`` at the bus: rad/s to the f32 rev/s an
ODrive takes, and the bytes of Set_Input_Vel.

The rest of the codec is bit packing with no arithmetic; its layout is
checked against the ODrive DBC file by the CAN suites.
"""

from __future__ import annotations

import numpy as np

from ddmr._typing import FloatArray, Values
from ddmr.reference import kinematics

__all__ = ["SET_INPUT_VEL", "arbitration_id", "set_input_vel", "to_bus_f32"]

#: The command id of Set_Input_Vel.
SET_INPUT_VEL = 0x0D


def to_bus_f32(x: Values) -> FloatArray:
    """``to_bus_f32``: a core scalar rounded once to the bus's f32 (nearest-even)."""
    return np.asarray(x).astype(np.float32)


def arbitration_id(node: int, cmd: int) -> int:
    """The 11-bit id ``node_id << 5 | cmd_id``."""
    return (node << 5) | cmd


def set_input_vel(node: int, wheel_rad_s: Values, torque_ff: float) -> tuple[int, bytes]:
    """``Message::set_input_vel_rad(...).encode(node)``: the id and 8 data bytes.

    vel = f32(rad_to_rev(ω)) with rad_to_rev computed in ω's dtype (the
    controller's scalar), then the two f32 little-endian: vel, torque_ff.
    Like the core, refuses (ValueError) a field that is NaN or infinite in f32.
    """
    vel = to_bus_f32(kinematics.rad_to_rev(np.asarray(wheel_rad_s)))
    with np.errstate(over="ignore"):
        torque = np.float32(torque_ff)
    for name, x in (("vel", vel), ("torque_ff", torque)):
        if not np.isfinite(x):
            raise ValueError(f"{name} must be finite (not NaN or infinite)")
    data = np.array([vel, torque], dtype="<f4").tobytes()
    return arbitration_id(node, SET_INPUT_VEL), data
