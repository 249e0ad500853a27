"""Keeping a fixed-rate loop's tail short: the garbage collector held still
during the run, and an opt-in real-time scheduling priority.

Why the collector: CPython's cyclic collector runs whenever allocations
outnumber deallocations by a threshold, at whatever point of a tick that
happens, and a full collection walks every object the process holds (NumPy,
python-can, cantools: hundreds of thousands after start-up), milliseconds
of work with the GIL held. :class:`GcPause` collects once and freezes what
start-up built (:func:`gc.freeze`: those objects are never scanned again),
then turns automatic collection off for the run; the loop's own objects are
freed by reference counting as they go. Stopping restores the collector as
it was found (also after a fault or an exception), and the next collection
then finds any cycle the run did leave.

Why a real-time priority: on a loaded host the loop's thread waits behind
other processes for a core when its deadline comes. ``SCHED_FIFO`` runs it
before every normal task as soon as it is runnable. It needs privilege
(root, ``CAP_SYS_NICE`` or an ``RLIMIT_RTPRIO`` allowance), so it is opt-in
(``ddmr run --realtime``), and where it is refused the run goes on at normal priority
after one line saying so.
"""

from __future__ import annotations

import gc
import os
import sys

__all__ = ["PRIORITY", "GcPause", "request_realtime"]

#: SCHED_FIFO priority (1–99): above every normal task, below threaded
#: interrupt handlers (50 on a PREEMPT_RT kernel) and the kernel's per-CPU
#: threads (99).
PRIORITY = 10


def request_realtime(priority: int = PRIORITY) -> str | None:
    """Puts the calling thread under ``SCHED_FIFO`` at ``priority``.

    Threads it starts afterwards inherit the policy (start the emulator's
    thread after this, so that the two threads sharing the GIL run at the
    same priority). Returns None when done, else why not, in a few words.
    """
    if not (isinstance(priority, int) and 1 <= priority <= 99):
        raise ValueError(f"priority must be an integer in 1..=99, got {priority!r}")
    setter = getattr(os, "sched_setscheduler", None)
    if setter is None:
        return f"SCHED_FIFO is not available on {sys.platform}"
    try:
        setter(0, os.SCHED_FIFO, os.sched_param(priority))
    except PermissionError:
        return "not permitted (needs root, CAP_SYS_NICE or an RLIMIT_RTPRIO allowance)"
    except OSError as e:
        return e.strerror or str(e)
    return None


class GcPause:
    """The cyclic collector held still between :meth:`start` and :meth:`stop`.

    Both are idempotent, so a ``finally`` may call :meth:`stop` whether or
    not the run got as far as :meth:`start`.
    """

    def __init__(self) -> None:
        self.active = False
        self._was_enabled = True
        self._was_frozen = 0

    def start(self) -> None:
        """Collects start-up's garbage, freezes what is left, stops automatic collection."""
        if self.active:
            return
        self._was_enabled = gc.isenabled()
        self._was_frozen = gc.get_freeze_count()
        gc.collect()
        gc.freeze()
        gc.disable()
        self.active = True

    def stop(self) -> None:
        """The collector as :meth:`start` found it."""
        if not self.active:
            return
        self.active = False
        if not self._was_frozen:
            # Frozen objects cannot be told apart: a caller's own freeze is kept whole.
            gc.unfreeze()
        if self._was_enabled:
            gc.enable()

    def __enter__(self) -> GcPause:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()
