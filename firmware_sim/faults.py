"""Faults injected against the firmware in lockstep (``ddmr run --firmware
ELF --emulate --fault ...``, the QEMU tests).

Each is one of the host loop's fault-matrix rows (docs/fault-matrix.md),
made by the emulator at a chosen step of the run, on one axis:

- ``stale-encoder``: the axis's encoder estimates stop (its heartbeats go on);
- ``heartbeat-lost``: the axis's heartbeats stop (its estimates go on);
- ``axis-error``: the drive faults on its own (a gate-driver fault): it
  disarms, and its next heartbeat carries the error;
- ``estop``: a third node sends the axis an Estop frame;
- ``short-frames``: the axis's estimates arrive cut to 4 bytes, which no
  codec can read (the firmware counts them as malformed).

A spec is ``KIND[:AXIS][@SECONDS]``: the axis ``right`` (default) or
``left``, from ``SECONDS`` of robot time (default 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import can

from ddmr.can.drivers.odrive.protocol import AxisError, encode
from firmware_sim.emulator import Emulator
from firmware_sim.qemu import Inject, Sends

__all__ = ["FAULTS", "FaultSpec", "injection", "parse_fault"]

#: Each fault's words, for ``--help`` and the docs.
FAULTS = {
    "stale-encoder": "the axis's encoder estimates stop",
    "heartbeat-lost": "the axis's heartbeats stop",
    "axis-error": "the drive faults (DRV_FAULT) and disarms",
    "estop": "another node sends the axis an Estop",
    "short-frames": "the axis's estimates arrive cut to 4 bytes",
}
AXES = ("right", "left")
#: What a spec looks like, for error messages.
SHAPE = f"KIND[:AXIS][@SECONDS], KIND one of {', '.join(FAULTS)}, AXIS right or left"


@dataclass(frozen=True)
class FaultSpec:
    """A fault, the axis it hits and when (s of robot time) it starts."""

    kind: str
    axis: str = "right"
    at: float = 1.0

    def __post_init__(self) -> None:
        if self.kind not in FAULTS:
            raise ValueError(f"fault must be {SHAPE}; got kind {self.kind!r}")
        if self.axis not in AXES:
            raise ValueError(f"fault's axis must be right or left, got {self.axis!r}")
        if not (math.isfinite(self.at) and self.at >= 0):
            raise ValueError(f"fault's time must be finite and >= 0 s, got {self.at!r}")


def parse_fault(text: str) -> FaultSpec:
    """``KIND[:AXIS][@SECONDS]`` as a :class:`FaultSpec`; a ValueError naming
    the shape for anything else."""
    rest, _, when = text.partition("@")
    kind, _, axis = rest.partition(":")
    try:
        at = float(when) if when else 1.0
    except ValueError:
        raise ValueError(f"fault must be {SHAPE}; got time {when!r}") from None
    return FaultSpec(kind.strip(), axis.strip() or "right", at)


def injection(spec: FaultSpec, rate: float) -> Inject:
    """The lockstep's per-step hook (:data:`firmware_sim.qemu.Inject`) that
    makes ``spec`` from step round(at·rate) on."""
    start = round(spec.at * rate)
    side = AXES.index(spec.axis)

    def inject(k: int, emu: Emulator) -> Sends:
        beats = [True, True]
        sends: list[bool | can.Message] = [True, True]
        ax = (emu.right, emu.left)[side]
        if k >= start:
            if spec.kind == "stale-encoder":
                sends[side] = False
            elif spec.kind == "heartbeat-lost":
                beats[side] = False
            elif spec.kind == "short-frames":
                est = ax.encoder_estimates()
                sends[side] = can.Message(
                    arbitration_id=est.arbitration_id, is_extended_id=False, data=est.data[:4]
                )
        if k == start and spec.kind == "axis-error":
            ax.disarm(AxisError.DRV_FAULT, emu.sim_t)
        if k == start and spec.kind == "estop":
            node, d = emu.driver.route(encode("Estop", ax.node))
            emu.axes[node].on_message(d, emu.sim_t)
        return (beats[0], beats[1]), sends[0], sends[1]

    return inject
