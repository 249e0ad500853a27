"""The physics of a motor-driver emulator, from the core: for ``firmware_sim``.

Why a public module: an emulator may use ddmr's public API only
(CONTRIBUTING.md), and its arithmetic belongs in the core, where it runs
with the GIL released instead of holding it, one 8 kHz substep at a time,
while the 100 Hz controller in the same process waits.

- :class:`VelocityLoop`: one ODrive axis's PI velocity loop and shaft
  (motor turns, turn/s, Nm, A), in ODrive's order of operations; the
  attributes ``vel``, ``pos``, ``integrator``, ``torque`` and ``limited``
  may be set (a disarmed drive clears its loop).
- :class:`GroundTruth`: the robot's true pose, one RK4 step of the unicycle
  per span of held wheel speeds (rad/s), with a per-wheel radius scale.
- :class:`DriveTrain`: both axes (a loop each, or None for a shaft that
  turns at its setpoint at once) and the plant, one control tick per
  :meth:`DriveTrain.tick` with the GIL released; the wheels' speeds are held
  over the ticks in which they do not change and driven as one RK4 step
  when they do, or at :meth:`DriveTrain.flush`.

Every formula's operation order is in ``crates/ddmr-core/src/drive.rs``.
"""

from ddmr._core import DriveTrain, GroundTruth, VelocityLoop

__all__ = ["DriveTrain", "GroundTruth", "VelocityLoop"]
