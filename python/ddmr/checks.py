"""Argument checks in ddmr's own wording, for packages built on ddmr.

Each raises a :class:`~ddmr.errors.ParameterError` (a ``ValueError``; a
``TypeError`` for a wrong type) whose message starts with the argument's
name and says what is allowed, and whose ``name``, ``allowed`` and
``value`` fields say the same as data, as every ddmr entry point does; an
emulator or a user's driver that checks its own arguments with these words
its errors the same way. They are the functions ddmr uses itself, made
public here so that nothing outside ddmr needs its private modules.
"""

from __future__ import annotations

from ddmr._args import finite, finite_tuple, positive, real
from ddmr.errors import ParameterError

__all__ = ["ParameterError", "finite", "finite_tuple", "positive", "real"]
