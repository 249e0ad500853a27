"""The emulated drives and robot from a robot file (:mod:`ddmr.robotfile`).

``ddmr emulate --robot FILE`` and ``ddmr run --emulate --robot FILE`` build
the emulator here, from the same file the controller reads: the geometry,
the gearbox, the motors' directions, the encoder's counts per motor turn,
and, when the file has an ``[emulator]`` table, ODrive's velocity loop
(:class:`~firmware_sim.drive.DriveConfig`). Only configuration: the
arithmetic stays in :mod:`firmware_sim.drive`, :mod:`firmware_sim.drivers.odrive.axis`
and :mod:`firmware_sim.emulator`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import fields

from ddmr.robotfile import RobotFile
from firmware_sim.drive import DriveConfig
from firmware_sim.drivers import get_emulated
from firmware_sim.emulator import DEFAULT_START, EmulatorConfig, make_config

__all__ = ["drive_config", "emulator_config", "vel_limit"]


def drive_config(rf: RobotFile) -> DriveConfig:
    """The file's ``[emulator]`` velocity loop, through the file's gearbox.

    Keys the table leaves out take ODrive's defaults (:class:`DriveConfig`);
    a value DriveConfig refuses is reported against the file.
    """
    known = {f.name for f in fields(DriveConfig)}
    kw = {k: v for k, v in rf.emulator.items() if k in known}
    try:
        return DriveConfig(**kw, gear_ratio=rf.gear_ratio)
    except ValueError as e:
        raise ValueError(f"{rf.source}: [emulator] {e}") from None


def vel_limit(rf: RobotFile, driver: str = "odrive") -> float:
    """The emulated drives' own vel_limit (rev/s), until a Set_Limits changes it.

    The file's ``vel_limit`` if it has one; else the emulator's default, 2,
    raised to 1.5 × the motors' top speed (the wheel limit through the
    gearbox) where that is more, so that the drive trips its overspeed error
    (1.2 × vel_limit) only well past anything the controller commands.
    """
    if rf.vel_limit is not None:
        return rf.vel_limit
    own = float(get_emulated(driver).config_type().vel_limit)  # the emulated drive's default
    top = rf.motor_speed_limit()
    return own if top is None else max(own, 1.5 * top)


def emulator_config(
    rf: RobotFile,
    *,
    start: Sequence[float] = DEFAULT_START,
    dynamics: bool | None = None,
    **kw: object,
) -> EmulatorConfig:
    """The emulator for robot ``rf``; ``kw`` sets any other field of
    :func:`~firmware_sim.emulator.make_config` (and wins over the file).

    ``dynamics``: drive dynamics on or off; None: on if the file has an
    ``[emulator]`` table.
    """
    on = bool(rf.emulator) if dynamics is None else dynamics
    settings: dict[str, object] = {
        "cpr": rf.encoder_cpr,
        "vel_limit": vel_limit(rf, str(kw.get("driver", "odrive"))),
        "drive": drive_config(rf) if on else None,
        "robot": rf.robot,
        "gear_ratio": rf.gear_ratio,
        "directions": rf.directions,
    }
    if on and "current_limit" in rf.emulator:
        settings["current_limit"] = rf.emulator["current_limit"]
    elif rf.current_limit is not None:
        settings["current_limit"] = rf.current_limit
    settings.update(kw)
    return make_config(left_node=rf.left.node, right_node=rf.right.node, start=start, **settings)
