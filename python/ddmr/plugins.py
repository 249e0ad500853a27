"""Commands that other packages add to ddmr, found by entry point.

ddmr never imports them by name. That keeps the dependency one-way: the
motor-driver emulator (``firmware_sim``, shipped in the same wheel) is a
client of the controller's public API, not a part of it, and a vendor's own
package can add a command for its drives without touching ddmr. The group
``ddmr.commands`` names a module with ``register(subparsers)``, as ddmr's
own command modules have (``ddmr emulate`` comes this way). Drivers and
their emulators have their own group, ``ddmr.drivers``
(:mod:`ddmr.can.drivers`).
"""

from __future__ import annotations

from importlib import metadata
from types import ModuleType

__all__ = ["COMMANDS", "command_modules"]

COMMANDS = "ddmr.commands"


def command_modules() -> list[ModuleType]:
    """The modules of every installed ``ddmr.commands`` entry point, by name."""
    eps = sorted(metadata.entry_points(group=COMMANDS), key=lambda ep: ep.name)
    return [ep.load() for ep in eps]
