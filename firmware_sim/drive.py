"""What a drive does between a velocity setpoint and the wheel: ODrive's velocity loop.

A real drive does not turn its shaft at the commanded speed at once. ODrive's
controller (firmware 0.5/0.6 ``controller.cpp``) runs a PI loop on the
velocity error at the current-loop rate, limits the torque it asks for to
what the motor's current limit allows, and the rotor, with the wheel and
the robot's share of mass reflected through the gearbox, accelerates under
that torque. This module is that loop and that mechanics, nothing else: the
input modes (PASSTHROUGH, VEL_RAMP) and the velocity limit stay in
:class:`firmware_sim.drivers.odrive.axis.AxisSim`, which hands this loop the setpoint.

Per substep of ``h`` seconds (ODrive: 1/8000 s), in ODrive's order:

- ``v_err = vel_setpoint − vel``;
- ``torque = vel_gain·v_err + integrator``, clamped to ±``max_torque``;
- the integrator decays by 0.99 while the torque is clamped (ODrive's
  anti-windup), else grows by ``vel_integrator_gain·h·v_err``;
- the shaft: ``vel += (torque − load)/(2π·J)·h`` (turn/s, J in kg·m² at the
  motor), then ``pos += vel·h`` (semi-implicit Euler, exact for a constant
  acceleration).

The encoder's velocity estimate is taken as the shaft's true velocity (a
real drive's PLL lags it by well under a millisecond).

The arithmetic runs in ddmr's core (:class:`ddmr.emulation.VelocityLoop`,
in the order above, to the bit of the Python loop it replaced), so that a
tick of both axes can run with the GIL released
(:class:`ddmr.emulation.DriveTrain`); this module keeps the configuration
and the Python face.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ddmr import emulation

__all__ = ["DriveConfig", "VelocityLoop"]

#: ODrive's integrator decay per current-loop cycle while the torque is limited.
INTEGRATOR_DECAY = 0.99


@dataclass(frozen=True)
class DriveConfig:
    """An ODrive axis's velocity loop and the inertia it moves.

    Defaults are ODrive's own (firmware 0.5/0.6: ``controller.config`` and
    ``motor.config`` defaults), except the inertias, which ODrive does not
    know: they are the motor's and the robot's.
    """

    #: Nm per turn/s (``controller.config.vel_gain``, default 1/6).
    vel_gain: float = 1.0 / 6.0
    #: Nm per turn/s per s (``controller.config.vel_integrator_gain``, default 2/6).
    vel_integrator_gain: float = 2.0 / 6.0
    #: A (``motor.config.current_lim``, default 10).
    current_limit: float = 10.0
    #: Nm/A (``motor.config.torque_constant``, default 0.04; 8.27/Kv for a given motor).
    torque_constant: float = 0.04
    #: kg·m² of the rotor (a 5065-class hobby BLDC motor: about 1e-4).
    rotor_inertia: float = 1e-4
    #: kg·m² at the wheel: the wheel and the robot's share of its mass (m/2·r²).
    wheel_inertia: float = 0.0
    #: Motor turns per wheel turn.
    gear_ratio: float = 1.0
    #: Current-loop period (s): ODrive's controller runs at 8 kHz.
    substep: float = 1.0 / 8000.0

    def __post_init__(self) -> None:
        for name in ("vel_gain", "current_limit", "torque_constant", "rotor_inertia",
                     "gear_ratio", "substep"):  # fmt: skip
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be finite and > 0, got {v!r}")
        for name in ("vel_integrator_gain", "wheel_inertia"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {v!r}")

    @property
    def max_torque(self) -> float:
        """Nm at the motor: the current limit times the torque constant."""
        return self.current_limit * self.torque_constant

    @property
    def inertia(self) -> float:
        """kg·m² seen by the motor: the rotor, plus the wheel's side through the gearbox."""
        return self.rotor_inertia + self.wheel_inertia / (self.gear_ratio * self.gear_ratio)


def _state(name: str, doc: str) -> property:
    """An attribute of the core's loop, read and written through."""
    return property(
        lambda self: getattr(self.core, name),
        lambda self, v: setattr(self.core, name, v),
        doc=doc,
    )


class VelocityLoop:
    """One axis's velocity loop and shaft; velocities in motor turn/s, torques in Nm.

    ``vel``, ``pos``, ``integrator``, ``torque`` and ``limited`` are the
    state of :attr:`core`, the core's loop, which :class:`ddmr.emulation.DriveTrain`
    advances in place.
    """

    def __init__(self, config: DriveConfig | None = None):
        self.config = c = config if config is not None else DriveConfig()
        #: The core's loop holding the state.
        self.core = emulation.VelocityLoop(
            vel_gain=c.vel_gain,
            vel_integrator_gain=c.vel_integrator_gain,
            torque_constant=c.torque_constant,
            rotor_inertia=c.rotor_inertia,
            wheel_inertia=c.wheel_inertia,
            gear_ratio=c.gear_ratio,
            substep=c.substep,
        )

    vel = _state("vel", "shaft velocity (turn/s)")
    pos = _state("pos", "shaft position (turns)")
    integrator = _state("integrator", "``vel_integrator_torque`` (Nm)")
    torque = _state("torque", "the last torque commanded (Nm)")
    limited = _state("limited", "whether that torque was clamped")

    def reset(self) -> None:
        """Disarmed: the loop's state is cleared (the shaft keeps its momentum)."""
        self.core.reset()

    def step(
        self,
        vel_setpoint: float,
        dt: float,
        load: float = 0.0,
        current_limit: float | None = None,
    ) -> float:
        """Runs the loop for ``dt`` s toward ``vel_setpoint``; the shaft's velocity then.

        ``dt`` is split into equal substeps no longer than ``config.substep``;
        ``load`` is a torque against the shaft (Nm); ``current_limit`` (A)
        overrides the configured one (a drive's Set_Limits changes it).
        """
        amps = self.config.current_limit if current_limit is None else current_limit
        return self.core.step(vel_setpoint, dt, load, amps)
