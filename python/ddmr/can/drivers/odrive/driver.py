"""ODrive CAN Simple as a :class:`~ddmr.can.drivers.MotorDriver`.

CAN Simple acknowledges no command: configuration is read back by nothing,
so the host sends it several times (it is idempotent); the axis state is read
back from the Heartbeat, which a remote frame asks for at once.
"""

from __future__ import annotations

from collections.abc import Sequence

import can

from ddmr.can.drivers import (
    DriveFault,
    Encoder,
    FrameError,
    MotorDriver,
    Other,
    Report,
    Status,
    VelocityInput,
)
from ddmr.can.drivers.odrive.axis import ODriveAxis
from ddmr.can.drivers.odrive.protocol import (
    AxisError,
    AxisState,
    CanCodecError,
    ControlMode,
    InputMode,
    decode,
    encode,
)

__all__ = ["DRIVER", "ODriveDriver"]

_INPUT = {
    VelocityInput.PASSTHROUGH: InputMode.PASSTHROUGH,
    VelocityInput.VEL_RAMP: InputMode.VEL_RAMP,
}


class ODriveDriver:
    """ODrive's frames for the seam (node ids 0..=63, 11-bit ids)."""

    name = "odrive"
    #: ODrive's factory defaults (the 0.6 DBC's cycle times: 100 ms, 10 ms).
    status_period = 0.1
    encoder_period = 0.01
    axis_type = ODriveAxis

    def check_node(self, name: str, node: object) -> int:
        if not (isinstance(node, int) and 0 <= node <= 0x3F):
            raise ValueError(f"{name} must be an integer in 0..=63, got {node!r}")
        return node

    def velocity_command(self, node: int, motor_turns_s: float) -> can.Message:
        return encode("Set_Input_Vel", node, vel=motor_turns_s, torque_ff=0.0)

    def read(self, msg: can.Message) -> Report:
        try:
            d = decode(msg)
        except CanCodecError as e:
            raise FrameError(str(e)) from e
        f = d.fields
        if d.is_request:
            return Other(d.node)
        if d.name == "Heartbeat":
            state = int(f["axis_state"])
            return Status(
                d.node,
                state,
                armed=state == AxisState.CLOSED_LOOP_CONTROL,
                idle=state == AxisState.IDLE,
                faults=int(f["axis_error"]),
            )
        if d.name == "Get_Encoder_Estimates":
            return Encoder(d.node, f["pos"], f["vel"])
        if d.name == "Get_Error":
            return DriveFault(d.node, int(f["active_errors"]), int(f["disarm_reason"]))
        return Other(d.node)

    def configure(
        self, node: int, mode: VelocityInput, limits: tuple[float, float] | None
    ) -> Sequence[can.Message]:
        frames = [
            encode("Clear_Errors", node, identify=0),
            encode(
                "Set_Controller_Mode",
                node,
                control_mode=int(ControlMode.VELOCITY),
                input_mode=int(_INPUT[mode]),
            ),
        ]
        if limits is not None:
            vel, current = limits
            frames.append(
                encode("Set_Limits", node, vel_limit=float(vel), current_limit=float(current))
            )
        return frames

    def arm(self, node: int, retry: bool) -> Sequence[can.Message]:
        closed = encode("Set_Axis_State", node, state=int(AxisState.CLOSED_LOOP_CONTROL))
        return [encode("Clear_Errors", node, identify=0), closed] if retry else [closed]

    def disarm(self, node: int) -> Sequence[can.Message]:
        return [encode("Set_Axis_State", node, state=int(AxisState.IDLE))]

    def status_request(self, node: int) -> can.Message | None:
        return encode("Heartbeat", node, rtr=True)

    def describe_faults(self, faults: int) -> str:
        return repr(AxisError(faults))

    def state_name(self, state: int) -> str:
        return str(state)


#: The one instance the registry hands out.
DRIVER: MotorDriver = ODriveDriver()
