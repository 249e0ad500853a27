"""The exceptions ddmr raises for bad input, with what was wrong as data.

The core (Rust) and the Python checks raise the same classes, so a caller, a
test or the parity harness can ask *which* argument was refused and *why*
(``e.name``, ``e.allowed``, ``e.value``) instead of parsing the message; the
message itself stays the sentence a user reads ("dt must be finite and > 0,
got -1"). Both classes are ``ValueError``\\ s, so ``except ValueError`` code
written before they existed keeps working.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ddmr.simulation import SimResult

__all__ = ["ParameterError", "SimulationError"]


class ParameterError(ValueError):
    """An argument (or a runtime input such as a measured pose) out of its range.

    Attributes:
        name: the argument as the API spells it (``"dt"``, ``"q0"``,
            ``"measured pose"``).
        allowed: the allowed range in words (``"finite and > 0"``).
        value: the value that was refused, or ``None`` where the check does
            not keep it (a pose with a NaN somewhere).
        row: for a batch call, the row that was refused; else ``None``.
    """

    def __init__(
        self,
        message: str,
        name: str,
        allowed: str,
        value: object = None,
        row: int | None = None,
    ) -> None:
        super().__init__(message)
        self.name = name
        self.allowed = allowed
        self.value = value
        self.row = row

    def __reduce__(self) -> tuple[type[ParameterError], tuple[object, ...]]:
        # Exceptions pickle as cls(*args); args hold only the message, so
        # the fields would be lost between processes (pytest-xdist, pools).
        return (type(self), (str(self), self.name, self.allowed, self.value, self.row))

    @property
    def fields(self) -> tuple[str, str, object, int | None]:
        """``(name, allowed, value, row)``: what two errors must agree on to be the same."""
        return (self.name, self.allowed, self.value, self.row)


class SimulationError(ValueError):
    """The core refused a step of a closed-loop run (a non-finite state or command).

    Attributes:
        step: the index of the refused step.
        result: every sample recorded before ``step`` (a
            :class:`ddmr.SimResult` of ``step`` samples), bit for bit the
            start of the run.
        error: the core's refusal itself, as a :class:`ParameterError`.
    """

    def __init__(self, message: str, step: int, result: SimResult, error: ParameterError) -> None:
        super().__init__(message)
        self.step = step
        self.result = result
        self.error = error

    def __reduce__(self) -> tuple[type[SimulationError], tuple[object, ...]]:
        return (type(self), (str(self), self.step, self.result, self.error))
