"""Emulated ODrive axes (CAN Simple, firmware 0.6) for the emulator's registry."""

from __future__ import annotations

from typing import Any

import can
import numpy as np

from ddmr.can.drivers.odrive.protocol import decode
from firmware_sim.drivers.odrive.axis import AxisConfig, AxisSim

__all__ = ["EMULATED", "AxisConfig", "AxisSim", "EmulatedODrive"]


class EmulatedODrive:
    """ODrive's axis model and CAN Simple's routing (node ids 0..=63)."""

    name = "odrive"
    config_type = AxisConfig

    def check_node(self, name: str, node: object) -> int:
        if not (isinstance(node, int) and 0 <= node <= 0x3F):
            raise ValueError(f"{name} must be an integer in 0..=63, got {node!r}")
        return node

    def axis(self, node: int, config: Any, rng: np.random.Generator) -> AxisSim:
        return AxisSim(node, config, rng)

    def route(self, msg: can.Message) -> tuple[int, Any]:
        # CanCodecError is a ValueError: the emulator counts it as malformed.
        d = decode(msg)
        return d.node, d

    def start(self, bus: can.BusABC, *, start: Any, robot: Any, dynamics: bool | None) -> Any:
        from firmware_sim.inprocess import start as start_in_process

        return start_in_process(bus, start=start, robot=robot, dynamics=dynamics, driver=self.name)

    def lockstep_firmware(self, elf: Any, *, fault: str | None = None, **kw: Any) -> Any:
        """The firmware ``elf`` (its ``qemu`` board) against these drives in
        lockstep: :func:`firmware_sim.qemu.lockstep` (the firmware speaks
        ODrive's CAN Simple), with ``fault`` (:func:`firmware_sim.faults.parse_fault`)
        injected if given; a bad spec is a ValueError before QEMU starts."""
        from firmware_sim.faults import injection, parse_fault
        from firmware_sim.qemu import lockstep

        if fault is not None:
            kw["inject"] = injection(parse_fault(fault), kw["rf"].rate)
        return lockstep(elf, **kw)

    def realtime_firmware(self, elf: Any, **kw: Any) -> Any:
        """The firmware ``elf`` against these drives in real time, each on
        its own clock: :func:`firmware_sim.qemu.realtime`."""
        from firmware_sim.qemu import realtime

        return realtime(elf, **kw)


#: The one instance the registry hands out.
EMULATED = EmulatedODrive()
