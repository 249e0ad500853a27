"""Stop signals for ``ddmr run``: SIGINT, SIGTERM and SIGHUP end a run safely.

Python's defaults are what made them unsafe: SIGINT raises KeyboardInterrupt
wherever the main thread happens to be (a second one during the shutdown
cut it short), SIGTERM and SIGHUP (a dropped ssh session) kill the process
with both wheels still turning. Here every one of them only sets an event,
which the loop reads once a tick.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["STOP_SIGNALS", "StopSignals", "stop_signals"]

#: The signals that stop a run: Ctrl-C, kill, and a dropped terminal (ssh).
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class StopSignals:
    """Set by the first stop signal, which it names; later ones change
    nothing. The handler only sets an event, so no signal can interrupt the
    shutdown (Python's default SIGINT handler raises KeyboardInterrupt
    wherever the main thread is, SIGTERM and SIGHUP kill the process without
    a stop). Duck-types :class:`threading.Event`'s ``is_set`` for
    :func:`ddmr.can.runner.run`."""

    def __init__(self) -> None:
        self.event = threading.Event()
        self.signum: int | None = None

    def handle(self, signum: int, _frame: object) -> None:
        if self.signum is None:
            self.signum = signum
        self.event.set()

    def is_set(self) -> bool:
        return self.event.is_set()

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name if self.signum is not None else "stop request"


@contextmanager
def stop_signals() -> Iterator[StopSignals]:
    """SIGINT, SIGTERM and SIGHUP set a :class:`StopSignals` instead of killing
    the process (or raising KeyboardInterrupt mid-shutdown); the previous
    handlers come back on exit. Main thread only, as Python's signals are."""
    stop = StopSignals()
    old = {s: signal.signal(s, stop.handle) for s in STOP_SIGNALS}
    try:
        yield stop
    finally:
        for s, h in old.items():
            signal.signal(s, h)
