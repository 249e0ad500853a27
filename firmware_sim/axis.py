"""One emulated ODrive axis: the state machine, velocity control and encoder.

What it copies from a real drive (ODrive 0.5/0.6 behaviour): IDLE and
CLOSED_LOOP_CONTROL states; velocity control with PASSTHROUGH and VEL_RAMP
input modes; the setpoint clamped to vel_limit and an overspeed error past
1.2 × vel_limit; an encoder quantised to 1/cpr; a watchdog fed by every frame
addressed to the axis that disarms it when commands stop; Estop and
Clear_Errors; and errors reported in the Heartbeat. What it idealises: the
velocity loop tracks its setpoint exactly (no motor, no load), and the power
stage never faults. Time is passed in (sim time), so the axis is
deterministic and testable without a clock.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import can
import numpy as np

from ddmr.can.protocol import (
    AxisError,
    AxisState,
    ControlMode,
    Decoded,
    InputMode,
    ProcedureResult,
    encode,
)

__all__ = ["AxisConfig", "AxisSim"]

#: ODrive's vel_limit_tolerance: overspeed error above this multiple of vel_limit.
VEL_LIMIT_TOLERANCE = 1.2


def _check(name: str, value: float, allowed: str, ok: bool) -> float:
    if not ok:
        raise ValueError(f"{name} must be {allowed}, got {value!r}")
    return value


@dataclass(frozen=True)
class AxisConfig:
    """Settings of an emulated axis (an ODrive's config, not set over CAN Simple)."""

    cpr: int = 8192  #: encoder counts per turn
    vel_limit: float = 2.0  #: rev/s, until Set_Limits changes it
    current_limit: float = 10.0  #: A, until Set_Limits changes it
    vel_ramp_rate: float = 10.0  #: rev/s² in VEL_RAMP input mode
    watchdog_timeout: float = 0.2  #: s; 0 disables the watchdog
    encoder_noise: float = 0.0  #: std of Gaussian noise on the position, in counts
    bus_voltage: float = 24.0  #: V, reported by Get_Bus_Voltage_Current

    def __post_init__(self) -> None:
        _check("cpr", self.cpr, "an integer >= 1", isinstance(self.cpr, int) and self.cpr >= 1)
        for name in ("vel_limit", "current_limit", "vel_ramp_rate"):
            v = getattr(self, name)
            _check(name, v, "finite and > 0", math.isfinite(v) and v > 0)
        for name in ("watchdog_timeout", "encoder_noise"):
            v = getattr(self, name)
            _check(name, v, "finite and >= 0", math.isfinite(v) and v >= 0)


class AxisSim:
    """An axis with node id ``node``. Positions in rev, velocities in rev/s."""

    def __init__(self, node: int, config: AxisConfig, rng: np.random.Generator | None = None):
        self.node = node
        self.config = config
        self.rng = rng if rng is not None else np.random.default_rng()
        self.axis_state = AxisState.IDLE
        self.control_mode = ControlMode.POSITION  # a drive's power-on default
        self.input_mode = InputMode.PASSTHROUGH
        self.vel_limit = config.vel_limit
        self.current_limit = config.current_limit
        self.input_vel = 0.0
        self.vel_setpoint = 0.0
        self.vel = 0.0  #: actual velocity over the current tick
        self.pos = 0.0  #: true position (not quantised)
        self.axis_error = 0
        self.disarm_reason = 0
        self.procedure_result = ProcedureResult.SUCCESS
        self.last_feed = -math.inf
        self.disarm_time = math.nan  #: sim time of the last disarm
        self.refused = 0  #: commands ignored (bad values, unsupported states)

    @property
    def armed(self) -> bool:
        return self.axis_state == AxisState.CLOSED_LOOP_CONTROL

    def disarm(self, error: int, t: float = math.nan) -> None:
        """Sets ``error``, stops the motor and drops to IDLE (at sim time ``t``)."""
        self.disarm_time = t
        self.axis_error |= error
        self.disarm_reason = error
        self.axis_state = AxisState.IDLE
        self.procedure_result = ProcedureResult.DISARMED
        self.input_vel = self.vel_setpoint = self.vel = 0.0

    # Control tick --------------------------------------------------------

    def step(self, t: float, dt: float) -> None:
        """One control tick starting at sim time ``t``, of length ``dt``."""
        cfg = self.config
        if self.armed and cfg.watchdog_timeout > 0 and t - self.last_feed > cfg.watchdog_timeout:
            self.disarm(AxisError.WATCHDOG_TIMER_EXPIRED, t)
        if self.armed and self.control_mode == ControlMode.VELOCITY:
            target = min(max(self.input_vel, -self.vel_limit), self.vel_limit)
            if self.input_mode == InputMode.PASSTHROUGH:
                self.vel_setpoint = target
            elif self.input_mode == InputMode.VEL_RAMP:
                step = cfg.vel_ramp_rate * dt
                self.vel_setpoint += min(max(target - self.vel_setpoint, -step), step)
            # Other input modes leave the setpoint where it is.
        else:
            # IDLE, or closed loop holding a position: the wheel stands still.
            self.vel_setpoint = 0.0
        self.vel = self.vel_setpoint
        if self.armed and abs(self.vel) > VEL_LIMIT_TOLERANCE * self.vel_limit:
            self.disarm(AxisError.VELOCITY_LIMIT_VIOLATION, t)
        self.pos += self.vel * dt

    # Frames --------------------------------------------------------------

    def encoder_counts(self) -> int:
        """The encoder's count: the position quantised to 1/cpr (with noise if set)."""
        x = self.pos * self.config.cpr
        if self.config.encoder_noise > 0:
            x += self.rng.normal(0.0, self.config.encoder_noise)
        return math.floor(x)

    def heartbeat(self) -> can.Message:
        return encode(
            "Heartbeat",
            self.node,
            axis_error=int(self.axis_error),
            axis_state=int(self.axis_state),
            procedure_result=int(self.procedure_result),
            trajectory_done=1,
        )

    def encoder_estimates(self) -> can.Message:
        return encode(
            "Get_Encoder_Estimates",
            self.node,
            pos=self.encoder_counts() / self.config.cpr,
            vel=self.vel,
        )

    def _reply(self, name: str) -> can.Message:
        if name == "Heartbeat":
            return self.heartbeat()
        if name == "Get_Encoder_Estimates":
            return self.encoder_estimates()
        if name == "Get_Error":
            return encode(
                "Get_Error",
                self.node,
                active_errors=int(self.axis_error),
                disarm_reason=int(self.disarm_reason),
            )
        return encode(
            "Get_Bus_Voltage_Current",
            self.node,
            voltage=self.config.bus_voltage,
            current=0.0,
        )

    def on_message(self, d: Decoded, t: float) -> list[can.Message]:
        """Applies a frame addressed to this axis at sim time ``t``; returns replies."""
        f = d.fields
        if d.is_request:
            self.last_feed = t
            return [self._reply(d.name)]
        if d.name in ("Heartbeat", "Get_Encoder_Estimates", "Get_Error", "Get_Bus_Voltage_Current"):
            return []  # another drive's report on our id: not a command
        self.last_feed = t
        if d.name == "Set_Input_Vel":
            if math.isfinite(f["vel"]):
                self.input_vel = f["vel"]
            else:
                self.refused += 1
        elif d.name == "Set_Axis_State":
            self._request_state(f["state"], t)
        elif d.name == "Set_Controller_Mode":
            try:
                self.control_mode = ControlMode(f["control_mode"])
                self.input_mode = InputMode(f["input_mode"])
            except ValueError:
                self.refused += 1
        elif d.name == "Set_Limits":
            vl, cl = f["vel_limit"], f["current_limit"]
            if math.isfinite(vl) and vl > 0 and math.isfinite(cl) and cl > 0:
                self.vel_limit, self.current_limit = vl, cl
            else:
                self.refused += 1
        elif d.name == "Estop":
            self.disarm(AxisError.ESTOP_REQUESTED, t)
        elif d.name == "Clear_Errors":
            self.axis_error = 0
            self.disarm_reason = 0
            self.procedure_result = ProcedureResult.SUCCESS
        return []

    def _request_state(self, state: int, t: float) -> None:
        if state == AxisState.CLOSED_LOOP_CONTROL:
            if self.axis_error:
                # A drive refuses to arm with active errors.
                self.procedure_result = ProcedureResult.DISARMED
                self.refused += 1
                return
            if not self.armed:
                self.input_vel = self.vel_setpoint = 0.0
            self.axis_state = AxisState.CLOSED_LOOP_CONTROL
            self.procedure_result = ProcedureResult.SUCCESS
        elif state == AxisState.IDLE:
            self.axis_state = AxisState.IDLE
            self.input_vel = self.vel_setpoint = self.vel = 0.0
            self.procedure_result = ProcedureResult.SUCCESS
        else:
            self.refused += 1  # calibration and other states are not emulated
