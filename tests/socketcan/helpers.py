"""Processes and logs for the SocketCAN suite."""

from __future__ import annotations

import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import can
import numpy as np

from ddmr.can.logs import read_log


def ddmr(*args: str, log: Path) -> subprocess.Popen:
    """``ddmr ARGS`` as the installed command would run it (``python -m ddmr``)."""
    out = open(log, "w")
    return subprocess.Popen(
        [sys.executable, "-m", "ddmr", *args], stdout=out, stderr=subprocess.STDOUT, text=True
    )


def stop(p: subprocess.Popen, timeout: float = 10.0) -> int:
    if p.poll() is None:
        p.send_signal(signal.SIGTERM)
    try:
        return p.wait(timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        return p.wait()


def wait_for_heartbeats(channel: str, nodes: tuple[int, ...], timeout: float = 30.0) -> None:
    """Blocks until every node's Heartbeat is seen on the bus (the emulator is up)."""
    want = {n << 5 | 0x01 for n in nodes}
    end = time.monotonic() + timeout
    with can.Bus(interface="socketcan", channel=channel) as bus:
        while want and time.monotonic() < end:
            msg = bus.recv(timeout=0.5)
            if msg is not None:
                want.discard(msg.arbitration_id)
    if want:
        raise AssertionError(f"no heartbeat on {sorted(hex(i) for i in want)} in {timeout} s")


def candump(channel: str, filters: str, out: Path) -> subprocess.Popen:
    """can-utils' candump in log format (-L), writing to a file (a pipe would
    fill up and make candump drop frames)."""
    f = open(out, "w")
    return subprocess.Popen(["candump", "-L", f"{channel},{filters}"], stdout=f)


def stop_candump(p: subprocess.Popen, out: Path) -> str:
    p.send_signal(signal.SIGINT)
    p.wait(10)
    return out.read_text()


def columns(path: Path) -> dict[str, np.ndarray]:
    return {k: np.asarray(v) for k, v in read_log(path).items()}


def truth_at(gt: dict[str, np.ndarray], t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Ground-truth (x, y) at monotonic times ``t``, interpolated in the emulator log."""
    return np.interp(t, gt["t"], gt["x"]), np.interp(t, gt["t"], gt["y"])


def parse_candump(text: str) -> list[tuple[float, int, bytes]]:
    """``candump -L`` lines → (timestamp, id, data)."""
    frames = []
    for line in text.splitlines():
        parts = line.split()
        if len(parts) != 3 or "#" not in parts[2]:
            continue
        ident, data = parts[2].split("#", 1)
        if data.startswith("R"):
            continue
        frames.append((float(parts[0].strip("()")), int(ident, 16), bytes.fromhex(data)))
    return frames


def intervals(ts: list[float]) -> np.ndarray:
    return np.diff(np.asarray(ts))


def finite(x: float) -> bool:
    return math.isfinite(x)


def in_uml() -> bool:
    """Whether this runs inside User-Mode Linux (scripts/socketcan-uml's guest)."""
    return "User Mode Linux" in Path("/proc/cpuinfo").read_text()
