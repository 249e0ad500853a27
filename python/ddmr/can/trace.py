"""CAN traces: every frame a command sends and receives, in files CAN tools read.

python-can's writers do the formats, chosen by the file's extension:
candump's ``-l`` log (``.log``, read by can-utils' ``canplayer`` and
``log2asc``), Vector's ASCII and binary logs (``.asc``, ``.blf``) and PEAK's
``.trc``. What python-can does not do is see what a program *sends*: a bus
hands its listeners only what it receives. :class:`TracedBus` is the thin
wrapper that passes both directions to the writer, each frame with its
direction, so a trace holds the whole conversation with the drives.

A trace is a side task: whatever its writer raises (a full disk, a file-size
limit, python-can's BLF writer refusing a channel name with ``struct.error``)
stops the trace, never the frames. :attr:`TracedBus.error` keeps the cause and
:meth:`TracedBus.cut` says in one line where the record ends.

python-can's TRC writer drops remote (RTR) frames: a ``.trc`` trace of a
command that sends requests would not be complete, so such a command refuses
it (:func:`check_trace_path` with ``sends_requests``).
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable
from pathlib import Path

import can

__all__ = ["COMPLETE_SUFFIXES", "TRACE_SUFFIXES", "TracedBus", "check_trace_path"]

#: File types a trace may be written as (python-can's writers).
TRACE_SUFFIXES = (".log", ".asc", ".blf", ".trc")
#: Those whose writer keeps every frame, remote (RTR) frames included: not
#: ``.trc``, whose python-can writer skips remote frames.
COMPLETE_SUFFIXES = (".log", ".asc", ".blf")


def check_trace_path(path: Path, sends_requests: bool = False, overwrite: bool = False) -> Path:
    """A trace file to create: a known extension, and no file there already
    unless ``overwrite`` (the user's ``--overwrite``) says to replace it.

    ``sends_requests``: the command sends remote frames (status requests), so
    only a format in :data:`COMPLETE_SUFFIXES` can record it whole.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in TRACE_SUFFIXES:
        raise ValueError(
            f"trace must end in one of {', '.join(TRACE_SUFFIXES)} "
            f"(candump log, Vector ASC/BLF, PEAK TRC), got {path.name!r}"
        )
    if sends_requests and suffix not in COMPLETE_SUFFIXES:
        raise ValueError(
            f"trace {path.name!r}: python-can's {suffix} writer drops remote (RTR) frames, "
            f"and this run sends status requests: use one of {', '.join(COMPLETE_SUFFIXES)}"
        )
    if path.exists() and not overwrite:
        raise ValueError(
            f"trace {str(path)!r} exists already: --overwrite replaces it (or choose another name)"
        )
    if path.is_dir():
        raise ValueError(f"trace {str(path)!r} is a folder, not a file")
    return path


class TracedBus(can.BusABC):
    """``bus``, with every frame sent or received also written to ``path``.

    A frame that could not be sent is not traced (it never was on the bus).
    If writing the trace fails in any way (a full disk, ``RLIMIT_FSIZE``, a
    writer's own exception), tracing stops and :attr:`error` says why; the
    bus goes on, since the drives matter more than the record of them, and
    no exception of the writer reaches the caller (it may be the stop path).
    """

    def __init__(
        self,
        bus: can.BusABC,
        path: Path,
        channel: str,
        clock: Callable[[], float] = time.monotonic,
    ):
        self.bus = bus
        self.path = Path(path)
        self.channel_name = channel
        self.clock = clock
        self.frames = 0  #: frames handed to the writer without an error
        self.error: BaseException | None = None
        #: ``clock()`` when the last frame went to the writer, and when the
        #: trace was cut (NaN: not yet)
        self.last_frame = math.nan
        self.cut_at = math.nan
        self._writer: can.Listener | None = can.Logger(self.path)
        self._sent: list[can.Message] = []  #: sent frames not yet written (see send)
        super().__init__(channel=channel)
        self.channel_info = f"{bus.channel_info} (traced to {self.path.name})"

    def _write(self, msg: can.Message) -> None:
        if self._writer is None:
            return
        try:
            self._writer.on_message_received(msg)
        except Exception as e:  # any writer failure is the trace's, not the bus's
            self._fail(e)
            return
        self.frames += 1
        self.last_frame = self.clock()

    def _fail(self, e: BaseException) -> None:
        if self.error is None:
            self.error = e
            self.cut_at = self.clock()
        self._close_writer()

    def cut(self, t0: float = math.nan) -> str | None:
        """One line saying the trace was cut, by what, and the last frame it
        holds (as loop time when ``t0``, the loop's start on :attr:`clock`,
        is given); None while the trace is whole.

        The writers buffer, so frames handed over shortly before the failure
        may be missing too: the line says so rather than claim more.
        """
        if self.error is None:
            return None
        e = self.error
        kind = type(e)
        name = (
            kind.__name__ if kind.__module__ == "builtins" else f"{kind.__module__}.{kind.__name__}"
        )
        why = str(e) if isinstance(e, OSError) else f"{name}: {e}"
        if math.isnan(self.last_frame):
            last = "before any frame was recorded"
        elif math.isnan(t0):
            last = f"after {self.frames} frames"
        elif self.last_frame >= t0:
            last = f"after {self.frames} frames, the last at t = {self.last_frame - t0:.3f} s"
        else:
            last = f"after {self.frames} frames, the last before the control loop started"
        buffered = "; frames in the writer's buffer then may be missing too" if self.frames else ""
        return f"trace {self.path.name!r} cut {last} ({why}{buffered}); the bus went on without it"

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        self.bus.send(msg, timeout)
        sent = copy.copy(msg)
        sent.timestamp = time.time()  # wall clock, as SocketCAN stamps received frames
        sent.is_rx = False
        sent.channel = self.channel_name
        # Held until the receive queue is read past its time: a frame that
        # arrived before this send, but is read after it, goes first in the
        # file, so the trace's timestamps never run backwards.
        self._sent.append(sent)

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        msg = self.bus.recv(timeout)
        if msg is None:
            self._flush_sent(math.inf)  # the queue is empty: nothing older can come
            return None, False
        if msg.channel is None:
            msg.channel = self.channel_name
        self._flush_sent(msg.timestamp)
        self._write(msg)
        return msg, False

    def _flush_sent(self, before: float) -> None:
        """Writes the held sent frames stamped before ``before`` (all, for inf)."""
        while self._sent and self._sent[0].timestamp <= before:
            self._write(self._sent.pop(0))

    def _close_writer(self) -> None:
        if self.error is None:
            self._flush_sent(math.inf)
        self._sent.clear()
        writer, self._writer = self._writer, None
        if writer is not None:
            try:
                writer.stop()
            except Exception as e:  # the buffer's last flush: the trace is cut there
                if self.error is None:
                    self.error = e
                    self.cut_at = self.clock()

    def shutdown(self) -> None:
        self._close_writer()
        self.bus.shutdown()
        super().shutdown()
