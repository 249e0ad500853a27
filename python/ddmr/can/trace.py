"""CAN traces: every frame a command sends and receives, in files CAN tools read.

python-can's writers do the formats, chosen by the file's extension:
candump's ``-l`` log (``.log``, read by can-utils' ``canplayer`` and
``log2asc``), Vector's ASCII and binary logs (``.asc``, ``.blf``) and PEAK's
``.trc``. What python-can does not do is see what a program *sends*: a bus
hands its listeners only what it receives. :class:`TracedBus` is the thin
wrapper that passes both directions to the writer, each frame with its
direction, so a trace holds the whole conversation with the drives.
"""

from __future__ import annotations

import copy
import time
from pathlib import Path

import can

__all__ = ["TRACE_SUFFIXES", "TracedBus", "check_trace_path"]

#: File types a trace may be written as (python-can's writers).
TRACE_SUFFIXES = (".log", ".asc", ".blf", ".trc")


def check_trace_path(path: Path) -> Path:
    """A trace file to create: a known extension, and no file there already."""
    path = Path(path)
    if path.suffix.lower() not in TRACE_SUFFIXES:
        raise ValueError(
            f"trace must end in one of {', '.join(TRACE_SUFFIXES)} "
            f"(candump log, Vector ASC/BLF, PEAK TRC), got {path.name!r}"
        )
    if path.exists():
        raise ValueError(f"trace {str(path)!r} exists already: remove it or choose another name")
    return path


class TracedBus(can.BusABC):
    """``bus``, with every frame sent or received also written to ``path``.

    A frame that could not be sent is not traced (it never was on the bus).
    If writing the trace fails (a full disk), tracing stops and
    :attr:`error` says why; the bus goes on, since the drives matter more
    than the record of them.
    """

    def __init__(self, bus: can.BusABC, path: Path, channel: str):
        self.bus = bus
        self.path = Path(path)
        self.channel_name = channel
        self.frames = 0  #: frames written
        self.error: OSError | None = None
        self._writer: can.Listener | None = can.Logger(self.path)
        super().__init__(channel=channel)
        self.channel_info = f"{bus.channel_info} (traced to {self.path.name})"

    def _write(self, msg: can.Message) -> None:
        if self._writer is None:
            return
        try:
            self._writer.on_message_received(msg)
            self.frames += 1
        except OSError as e:
            self.error = e
            self._close_writer()

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        self.bus.send(msg, timeout)
        sent = copy.copy(msg)
        sent.timestamp = time.time()  # wall clock, as SocketCAN stamps received frames
        sent.is_rx = False
        sent.channel = self.channel_name
        self._write(sent)

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        msg = self.bus.recv(timeout)
        if msg is not None:
            if msg.channel is None:
                msg.channel = self.channel_name
            self._write(msg)
        return msg, False

    def _close_writer(self) -> None:
        writer, self._writer = self._writer, None
        if writer is not None:
            try:
                writer.stop()
            except OSError as e:
                self.error = self.error or e

    def shutdown(self) -> None:
        self._close_writer()
        self.bus.shutdown()
        super().shutdown()
