"""One emulated ODrive axis: the state machine, velocity control and encoder.

What it copies from a real drive (ODrive 0.5/0.6 behaviour): IDLE and
CLOSED_LOOP_CONTROL states; velocity control with PASSTHROUGH and VEL_RAMP
input modes; the setpoint clamped to vel_limit and an overspeed error past
1.2 × vel_limit; an encoder quantised to 1/cpr; a watchdog fed by every frame
addressed to the axis that disarms it when commands stop; Estop and
Clear_Errors; Set_Absolute_Position; errors reported in the Heartbeat; and
an answer to every Get_* request of the 0.6 DBC (a remote frame or an empty
data frame), with plausible values for an unloaded motor. What it idealises:
the velocity loop tracks its setpoint exactly (no motor, no load), and the
power stage never faults. Commands it does not emulate (a control or input
mode other than velocity with PASSTHROUGH/VEL_RAMP, SDO, reboot, DFU,
re-addressing) are refused whole and counted in ``refused``, never half
applied. Time is passed in (sim time), so the axis is deterministic and
testable without a clock.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import can
import numpy as np

from ddmr.can.drivers.odrive.protocol import (
    MESSAGES,
    AxisError,
    AxisState,
    ControlMode,
    Decoded,
    InputMode,
    ProcedureResult,
    encode,
)
from ddmr.encoder import Encoder
from firmware_sim.drive import DriveConfig, VelocityLoop

__all__ = ["SUPPORTED_MODES", "VERSION", "AxisConfig", "AxisSim"]

#: ODrive's vel_limit_tolerance: overspeed error above this multiple of vel_limit.
VEL_LIMIT_TOLERANCE = 1.2

#: The (control mode, input mode) pairs the emulator runs.
SUPPORTED_MODES = {
    (ControlMode.VELOCITY_CONTROL, InputMode.PASSTHROUGH),
    (ControlMode.VELOCITY_CONTROL, InputMode.VEL_RAMP),
}

#: What Get_Version reports: CAN protocol 2, an ODrive Pro (4.4.58), firmware 0.6.10.
VERSION = {
    "protocol_version": 2,
    "hw_version_major": 4,
    "hw_version_minor": 4,
    "hw_version_variant": 58,
    "fw_version_major": 0,
    "fw_version_minor": 6,
    "fw_version_revision": 10,
    "fw_version_unreleased": 0,
}

#: Messages a drive sends: seen on our id, they are another sender's, not commands.
_REPORTS = frozenset({"Heartbeat", "TxSdo"} | {n for n in MESSAGES if n.startswith("Get_")})

#: Settings stored as sent (must be finite; limits also > 0): message → fields.
_SETTINGS = {
    "Set_Traj_Vel_Limit": ("traj_vel_limit",),
    "Set_Traj_Accel_Limits": ("traj_accel_limit", "traj_decel_limit"),
    "Set_Traj_Inertia": ("traj_inertia",),
    "Set_Pos_Gain": ("pos_gain",),
    "Set_Vel_Gains": ("vel_gain", "vel_integrator_gain"),
}


def _check(name: str, value: float, allowed: str, ok: bool) -> float:
    if not ok:
        raise ValueError(f"{name} must be {allowed}, got {value!r}")
    return value


#: The metadata of a field that is no option of ``ddmr emulate``.
_NO_FLAG = {"flag": None}


@dataclass(frozen=True)
class AxisConfig:
    """Settings of an emulated axis (an ODrive's config, not set over CAN Simple)."""

    #: ``ddmr emulate`` options (:mod:`ddmr.commands.flags`): the three
    #: whose metadata has a help; cpr and vel_limit come from the robot file.
    cpr: int = field(default=8192, metadata=_NO_FLAG)  #: encoder counts per turn
    vel_limit: float = field(default=2.0, metadata=_NO_FLAG)  #: rev/s, until Set_Limits
    current_limit: float = field(default=10.0, metadata=_NO_FLAG)  #: A, until Set_Limits
    vel_ramp_rate: float = field(default=10.0, metadata={"help": "rev/s² in VEL_RAMP input mode"})
    watchdog_timeout: float = field(
        default=0.2,
        metadata={"help": "s without a frame before an armed axis disarms; 0 disables"},
    )
    encoder_noise: float = field(
        default=0.0,
        metadata={"help": "std of the position's noise, counts", "group": "imperfections"},
    )
    bus_voltage: float = field(default=24.0, metadata=_NO_FLAG)  #: V (Get_Bus_Voltage_Current)
    #: A drawn from the DC bus while armed (no load)
    idle_current: float = field(default=0.05, metadata=_NO_FLAG)
    fet_temperature: float = field(default=35.0, metadata=_NO_FLAG)  #: °C (Get_Temperature)
    motor_temperature: float = field(default=30.0, metadata=_NO_FLAG)  #: °C (Get_Temperature)
    #: + node id, reported by Address
    serial_number: int = field(default=0x3938_3736_3500, metadata=_NO_FLAG)
    #: The velocity loop and the inertia it moves (:mod:`firmware_sim.drive`);
    #: None: the shaft turns at the setpoint at once (no drive dynamics).
    drive: DriveConfig | None = field(default=None, metadata=_NO_FLAG)

    def __post_init__(self) -> None:
        _check("cpr", self.cpr, "an integer >= 1", isinstance(self.cpr, int) and self.cpr >= 1)
        for name in ("vel_limit", "current_limit", "vel_ramp_rate"):
            v = getattr(self, name)
            _check(name, v, "finite and > 0", math.isfinite(v) and v > 0)
        for name in ("watchdog_timeout", "encoder_noise", "idle_current"):
            v = getattr(self, name)
            _check(name, v, "finite and >= 0", math.isfinite(v) and v >= 0)
        for name in ("bus_voltage", "fet_temperature", "motor_temperature"):
            v = getattr(self, name)
            _check(name, v, "finite", math.isfinite(v))
        sn = self.serial_number
        ok = isinstance(sn, int) and 0 <= sn < 2**48 - 64
        _check("serial_number", sn, "an integer in 0..2**48-64", ok)


class AxisSim:
    """An axis with node id ``node``. Positions in rev, velocities in rev/s."""

    def __init__(self, node: int, config: AxisConfig, rng: np.random.Generator | None = None):
        self.node = node
        self.config = config
        self.rng = rng if rng is not None else np.random.default_rng()
        # ddmr's encoder model (the batch scorer's too); its noise stream is
        # seeded from `rng`, drawn only for a noisy encoder.
        seed = int(self.rng.integers(2**63)) if config.encoder_noise > 0 else 0
        self.encoder = Encoder(config.cpr, config.encoder_noise, seed)
        self.loop = None if config.drive is None else VelocityLoop(config.drive)
        self.axis_state = AxisState.IDLE
        self.control_mode = ControlMode.POSITION  # a drive's power-on default
        self.input_mode = InputMode.PASSTHROUGH
        self.vel_limit = config.vel_limit
        self.current_limit = config.current_limit
        self.input_vel = 0.0
        self.vel_setpoint = 0.0
        self.vel = 0.0  #: actual velocity over the current tick
        self.pos = 0.0  #: true position (not quantised)
        self.pos_offset = 0.0  #: estimate minus true position (Set_Absolute_Position)
        self.settings: dict[str, float] = {}  #: trajectory limits and gains, as sent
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
        """One control tick starting at sim time ``t``, of length ``dt``.

        :meth:`command`, the motion, then :meth:`moved`; the emulator runs
        the motion of both axes at once in the core
        (:class:`ddmr.emulation.DriveTrain`), in the same arithmetic.
        """
        self.command(t, dt)
        if self.loop is None:
            vel = self.vel_setpoint
            turns = vel * dt
        elif self.armed:
            before = self.loop.pos
            vel = self.loop.step(self.vel_setpoint, dt, current_limit=self.current_limit)
            turns = self.loop.pos - before
        else:
            # Disarmed, the emulated motor is braked to a stop (a real one
            # would coast): the loop starts from rest when armed again.
            self.loop.reset()
            self.loop.vel = vel = turns = 0.0
        self.moved(vel, turns, t)

    def command(self, t: float, dt: float) -> None:
        """The tick's state machine: the watchdog, then the velocity setpoint."""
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

    def moved(self, vel: float, turns: float, t: float) -> None:
        """The tick's motion: the shaft at ``vel`` turn/s after ``turns``; overspeed trips."""
        self.vel = vel
        self.pos += turns
        if self.armed and abs(self.vel) > VEL_LIMIT_TOLERANCE * self.vel_limit:
            self.disarm(AxisError.VELOCITY_LIMIT_VIOLATION, t)

    # Frames --------------------------------------------------------------

    def encoder_counts(self) -> int:
        """The encoder's count: the position estimate quantised to 1/cpr (with noise if set)."""
        return int(self.encoder.count(self.pos + self.pos_offset))

    def heartbeat(self) -> can.Message:
        return encode(
            "Heartbeat",
            self.node,
            axis_error=int(self.axis_error),
            axis_state=int(self.axis_state),
            procedure_result=int(self.procedure_result),
            trajectory_done=1,
        )

    def log_state(self) -> tuple[int, int]:
        return int(self.axis_state), int(self.axis_error)

    def encoder_estimates(self) -> can.Message:
        return encode(
            "Get_Encoder_Estimates",
            self.node,
            pos=self.encoder_counts() / self.config.cpr,
            vel=self.vel,
        )

    def _reply(self, name: str) -> can.Message:
        """The answer to a request for ``name`` (a requestable message)."""
        cfg = self.config
        current = cfg.idle_current if self.armed else 0.0
        fields: dict[str, object]
        if name == "Heartbeat":
            return self.heartbeat()
        if name == "Get_Encoder_Estimates":
            return self.encoder_estimates()
        if name == "Get_Error":
            fields = {
                "active_errors": int(self.axis_error),
                "disarm_reason": int(self.disarm_reason),
            }
        elif name == "Get_Version":
            fields = VERSION
        elif name == "Address":
            fields = {"node_id": self.node, "serial_number": cfg.serial_number + self.node}
        elif name == "Get_Bus_Voltage_Current":
            fields = {"voltage": cfg.bus_voltage, "current": current}
        elif name == "Get_Temperature":
            fields = {
                "fet_temperature": cfg.fet_temperature,
                "motor_temperature": cfg.motor_temperature,
            }
        elif name == "Get_Powers":
            # No load: the bus supplies only the idle losses, nothing reaches the shaft.
            fields = {"electrical_power": cfg.bus_voltage * current, "mechanical_power": 0.0}
        elif name == "Get_Iq":
            fields = {"iq_setpoint": 0.0, "iq_measured": 0.0}
        else:  # Get_Torques: an unloaded wheel needs no torque
            fields = {"torque_target": 0.0, "torque_estimate": 0.0}
        return encode(name, self.node, **fields)

    def on_message(self, d: Decoded, t: float) -> list[can.Message]:
        """Applies a frame addressed to this axis at sim time ``t``; returns replies."""
        f = d.fields
        if d.is_request:
            self.last_feed = t
            return [self._reply(d.name)]
        if d.name in _REPORTS:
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
            self._set_modes(f["control_mode"], f["input_mode"])
        elif d.name == "Set_Limits":
            vl, cl = f["vel_limit"], f["current_limit"]
            if math.isfinite(vl) and vl > 0 and math.isfinite(cl) and cl > 0:
                self.vel_limit, self.current_limit = vl, cl
            else:
                self.refused += 1
        elif d.name in _SETTINGS:
            values = {k: f[k] for k in _SETTINGS[d.name]}
            limits = d.name.startswith("Set_Traj_") and d.name != "Set_Traj_Inertia"
            if all(math.isfinite(v) and (v > 0 or not limits) for v in values.values()):
                self.settings.update(values)
            else:
                self.refused += 1
        elif d.name == "Set_Absolute_Position":
            if math.isfinite(f["position"]):
                self.pos_offset = f["position"] - self.pos
            else:
                self.refused += 1
        elif d.name == "Estop":
            self.disarm(AxisError.ESTOP_REQUESTED, t)
        elif d.name == "Clear_Errors":
            self.axis_error = 0
            self.disarm_reason = 0
            self.procedure_result = ProcedureResult.SUCCESS
        else:
            # Set_Input_Pos and Set_Input_Torque (modes not emulated), RxSdo,
            # Reboot, Enter_DFU_Mode, Address (re-addressing).
            self.refused += 1
        return []

    def _set_modes(self, control: int, input_mode: int) -> None:
        """Both modes or neither: a pair the emulator does not run is refused."""
        if (control, input_mode) not in SUPPORTED_MODES:
            self.refused += 1
            return
        self.control_mode = ControlMode(control)
        self.input_mode = InputMode(input_mode)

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
