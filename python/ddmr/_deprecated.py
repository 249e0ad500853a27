"""The one name for a tracking law is ``law``; ``gains`` is its deprecated alias.

``simulate``, ``reference.Run`` and ``can.RunConfig`` took the law as
``gains`` when the paper's gain forms were the only law; any
:class:`ddmr.Law` goes there now, so the argument says ``law``. The old
spelling keeps working for one release with a :class:`DeprecationWarning`.
"""

from __future__ import annotations

import warnings
from typing import Any

__all__ = ["gains_alias", "resolve_law"]

_MESSAGE = "{where}: 'gains' is deprecated, pass the law as 'law' (a Gains or a Law)"


def resolve_law(where: str, law: Any, gains: Any, stacklevel: int = 3) -> Any:
    """``law``, or ``gains`` with a DeprecationWarning; exactly one of them."""
    if gains is not None:
        warnings.warn(_MESSAGE.format(where=where), DeprecationWarning, stacklevel=stacklevel)
        if law is not None:
            raise TypeError(f"{where}: give 'law' or its deprecated alias 'gains', not both")
        return gains
    if law is None:
        raise TypeError(f"{where}: missing the tracking law ('law': a Gains or a Law)")
    return law


def gains_alias(cls: type, where: str) -> None:
    """Adds a read-only ``gains`` attribute to a class whose law is ``law``.

    Set after ``@dataclass`` has run, so that the dataclass's own ``gains``
    init-only argument keeps its ``None`` default.
    """

    def gains(self: Any) -> Any:
        warnings.warn(_MESSAGE.format(where=where), DeprecationWarning, stacklevel=2)
        return self.law

    cls.gains = property(gains, doc="Deprecated alias of ``law``.")  # type: ignore[attr-defined]
