"""The optional packages of ``ddmr sweep`` and ``ddmr compare``.

A plain ``pip install ddmr`` brings numpy and the CAN stack only (every
law, the LTV law's Riccati solution included, is computed in the core);
plots, python-control's pole placer and progress bars come with the
``experiments`` extra. Each feature asks here before it starts, so a user
learns which extra is missing before a long run rather than after it.
"""

from __future__ import annotations

import importlib.util

__all__ = ["INSTALL", "MODULES", "MissingExtraError", "installed", "missing", "require"]

#: How to get every optional package at once.
INSTALL = "pip install 'ddmr[experiments]'"

#: Importable name → the project it comes from.
MODULES = {
    "matplotlib": "matplotlib",
    "control": "python-control",
    "tqdm": "tqdm",
}


class MissingExtraError(ModuleNotFoundError):
    """A feature needs a package of the ``experiments`` extra that is not installed."""


def installed(module: str) -> bool:
    """Whether ``module`` can be imported (without importing it: matplotlib is slow)."""
    return importlib.util.find_spec(module) is not None


def missing(module: str, feature: str = "") -> str:
    """One line saying what is missing, for what, and how to install it."""
    if feature:
        return f"{feature} needs {MODULES[module]}, which is not installed: {INSTALL}"
    return f"{MODULES[module]} is not installed: {INSTALL}"


def require(module: str, feature: str) -> None:
    """Raises :class:`MissingExtraError` if ``feature`` cannot run for want of ``module``."""
    if not installed(module):
        raise MissingExtraError(missing(module, feature), name=module)
