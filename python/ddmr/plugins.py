"""Commands and emulators that other packages add to ddmr, found by entry point.

ddmr never imports them by name. That keeps the dependency one-way: the
motor-driver emulator (``firmware_sim``, shipped in the same wheel) is a
client of the controller's public API, not a part of it, and a vendor's own
package can add a command or an emulator for its drives without touching
ddmr. The groups:

- ``ddmr.commands``: a module with ``register(subparsers)``, as ddmr's own
  command modules have (``ddmr emulate`` comes this way);
- ``ddmr.emulators``: a callable ``start(bus, *, start, robot, dynamics)``
  (``robot`` a :class:`ddmr.robotfile.RobotFile`) returning a running
  emulator with ``.pose`` (the robot's true pose) and ``.stop()`` (``ddmr
  run --emulate`` uses ``odrive``).
"""

from __future__ import annotations

import sys
from importlib import metadata
from types import ModuleType
from typing import Any, Callable

__all__ = ["COMMANDS", "EMULATORS", "command_modules", "emulator"]

COMMANDS = "ddmr.commands"
EMULATORS = "ddmr.emulators"


def _entry_points(group: str) -> list[metadata.EntryPoint]:
    if sys.version_info >= (3, 10):
        eps = metadata.entry_points(group=group)
    else:  # Python 3.9's entry_points() is a dict of groups
        eps = metadata.entry_points().get(group, ())
    return sorted(eps, key=lambda ep: ep.name)


def command_modules() -> list[ModuleType]:
    """The modules of every installed ``ddmr.commands`` entry point, by name."""
    return [ep.load() for ep in _entry_points(COMMANDS)]


def emulator(name: str = "odrive") -> Callable[..., Any]:
    """The ``start`` callable of the installed emulator ``name``.

    Raises ``LookupError`` naming the installed ones when there is none of
    that name (a source tree that was never installed has none at all).
    """
    for ep in _entry_points(EMULATORS):
        if ep.name == name:
            start: Callable[..., Any] = ep.load()
            return start
    found = ", ".join(ep.name for ep in _entry_points(EMULATORS)) or "none"
    raise LookupError(
        f"no emulator {name!r} is installed (entry point group {EMULATORS!r}; found: {found})"
    )
