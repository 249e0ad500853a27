"""Argument checks in ddmr's own wording, for packages built on ddmr.

Each raises a ``ValueError`` (or ``TypeError`` for a wrong type) whose
message starts with the argument's name and says what is allowed, as every
ddmr entry point does; an emulator or a user's driver that checks its own
arguments with these words its errors the same way. They are the functions
ddmr uses itself, made public here so that nothing outside ddmr needs its
private modules.
"""

from __future__ import annotations

from ddmr._args import finite, finite_tuple, positive, real

__all__ = ["finite", "finite_tuple", "positive", "real"]
