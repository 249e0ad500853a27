"""An ODrive axis on the host: the seam's :class:`~ddmr.can.axis.Axis` plus
CAN Simple's own commands (state, modes, limits, errors, requests), for
tools and tests that speak to a drive directly rather than through the runner.
"""

from __future__ import annotations

from ddmr.can.axis import Axis
from ddmr.can.drivers.odrive.protocol import AxisState, ControlMode, InputMode, encode

__all__ = ["ODriveAxis"]


class ODriveAxis(Axis):
    """One ODrive axis: the seam's axis and every CAN Simple command it takes."""

    def set_axis_state(self, state: AxisState) -> bool:
        return self.bus.send(encode("Set_Axis_State", self.node, state=int(state)))

    def set_controller_mode(self, control: ControlMode, input_mode: InputMode) -> bool:
        return self.bus.send(
            encode(
                "Set_Controller_Mode",
                self.node,
                control_mode=int(control),
                input_mode=int(input_mode),
            )
        )

    def set_limits(self, vel_limit_rev_s: float, current_limit: float) -> bool:
        return self.bus.send(
            encode(
                "Set_Limits",
                self.node,
                vel_limit=float(vel_limit_rev_s),
                current_limit=float(current_limit),
            )
        )

    def clear_errors(self) -> bool:
        return self.bus.send(encode("Clear_Errors", self.node, identify=0))

    def estop(self) -> bool:
        return self.bus.send(encode("Estop", self.node))

    def request(self, name: str) -> bool:
        """A remote frame asking for ``name`` (e.g. ``"Get_Error"``)."""
        return self.bus.send(encode(name, self.node, rtr=True))
