"""CAN traces: ``--trace`` writes every frame both ways; CAN tools and ``ddmr decode`` read them.

The truth is the commands' own frame counters (every frame the bus took
and gave), can-utils' ``log2asc`` reading the candump log, and python-can's
and cantools' readers; none of them is ddmr's.
"""

from __future__ import annotations

import errno
import itertools
import re
import shutil
import subprocess
import sys
from pathlib import Path

import can
import pytest

from ddmr.can.trace import COMPLETE_SUFFIXES, TracedBus


def ddmr(*args: str, cwd: Path, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "ddmr", *args], cwd=cwd, capture_output=True, text=True,
        timeout=timeout,
    )  # fmt: skip


def _run_counts(stdout: str) -> tuple[int, int]:
    m = re.search(r"frames: rx (\d+), tx (\d+)", stdout)
    assert m, stdout
    return int(m.group(1)), int(m.group(2))


@pytest.fixture(scope="module")
def traced_run(tmp_path_factory) -> tuple[Path, int, int]:
    """A 1 s run against the in-process emulator, traced as a candump log."""
    cwd = tmp_path_factory.mktemp("trace")
    r = ddmr(
        "run", "--interface", "virtual", "--channel", "trace-run", "--emulate",
        "--duration", "1", "--quiet", "--trace", "run.log", cwd=cwd,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    rx, tx = _run_counts(r.stdout)
    return cwd / "run.log", rx, tx


def test_the_trace_holds_every_frame_the_run_sent_and_received(traced_run):
    path, rx, tx = traced_run
    frames = list(can.LogReader(str(path)))
    assert len(frames) == rx + tx
    assert sum(not m.is_rx for m in frames) == tx
    # The controller's commands are in it: one Set_Input_Vel per wheel per step, and more.
    set_vel = [m for m in frames if not m.is_rx and m.arbitration_id & 0x1F == 0x0D]
    assert len(set_vel) >= 2 * 90


def test_ddmr_decode_prints_each_frame_decoded(traced_run, tmp_path):
    path, rx, tx = traced_run
    r = ddmr("decode", str(path), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert len(lines) == rx + tx
    assert sum(" tx " in line for line in lines) == tx
    assert any("Set_Input_Vel Input_Vel=" in line for line in lines)
    assert any("Heartbeat Axis_Error=0, Axis_State=CLOSED_LOOP_CONTROL" in line for line in lines)
    assert not any(" ? " in line for line in lines)  # every frame is one the DBC knows


def test_can_utils_read_the_candump_log_frame_for_frame(traced_run):
    log2asc = shutil.which("log2asc")
    if log2asc is None:
        pytest.skip("can-utils' log2asc is not installed (scripts/test installs can-utils)")
    path, rx, tx = traced_run
    out = subprocess.run(
        [log2asc, "-I", str(path), "trace-run"], capture_output=True, text=True, check=True
    ).stdout
    rows = [line for line in out.splitlines() if re.search(r"\s(Rx|Tx)\s", line)]
    assert len(rows) == rx + tx
    assert sum(" Tx " in row for row in rows) == tx


@pytest.mark.slow
@pytest.mark.parametrize("suffix", [".asc", ".blf"])
def test_the_emulator_traces_as_vector_logs(suffix, tmp_path):
    r = ddmr(
        "emulate", "--interface", "virtual", "--channel", f"trace-emu{suffix}",
        "--duration", "0.3", "--trace", f"emu{suffix}", cwd=tmp_path,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    m = re.search(r"frames rx (\d+) tx (\d+)", r.stderr)
    assert m, r.stderr
    rx, tx = int(m.group(1)), int(m.group(2))
    assert tx > 0
    frames = list(can.LogReader(str(tmp_path / f"emu{suffix}")))
    assert len(frames) == rx + tx
    decoded = ddmr("decode", f"emu{suffix}", cwd=tmp_path)
    assert decoded.returncode == 0, decoded.stderr
    assert len(decoded.stdout.splitlines()) == rx + tx


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("run.txt", "trace must end in one of .log, .asc, .blf, .trc"),
        ("exists.log", "trace 'exists.log' exists already"),
        ("nofolder/run.log", "no folder 'nofolder' to write 'run.log' in"),
        # python-can's TRC writer drops remote frames; the run sends status requests
        ("run.trc", "trace 'run.trc': python-can's .trc writer drops remote (RTR) frames"),
    ],
)
def test_a_bad_trace_path_is_one_line_before_anything_moves(name, message, tmp_path):
    (tmp_path / "exists.log").write_text("keep me\n")
    r = ddmr(
        "run", "--interface", "virtual", "--channel", "bad-trace", "--emulate",
        "--duration", "1", "--trace", name, cwd=tmp_path,
    )  # fmt: skip
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and message in r.stderr, r.stderr
    assert (tmp_path / "exists.log").read_text() == "keep me\n"
    assert not (tmp_path / "run.trc").exists()  # refused before the bus opened


@pytest.mark.parametrize("suffix", COMPLETE_SUFFIXES)
def test_the_complete_formats_keep_remote_frames(suffix, tmp_path):
    """What docs/can.md calls complete: python-can's own reader gets back
    every frame sent through a TracedBus, remote (RTR) requests included,
    in order and with their direction."""
    a = can.Bus(interface="virtual", channel=f"rtr{suffix}")
    b = can.Bus(interface="virtual", channel=f"rtr{suffix}")
    path = tmp_path / f"t{suffix}"
    traced = TracedBus(a, path, "can0")
    sent = [
        can.Message(arbitration_id=0x021, is_remote_frame=True, dlc=8, is_extended_id=False),
        can.Message(arbitration_id=0x02D, data=bytes(range(8)), is_extended_id=False),
        can.Message(arbitration_id=0x029, is_remote_frame=True, dlc=8, is_extended_id=False),
    ]
    try:
        for m in sent:
            traced.send(m)
    finally:
        traced.shutdown()
        b.shutdown()
    assert traced.error is None and traced.frames == len(sent)
    got = list(can.LogReader(str(path)))
    assert [(m.arbitration_id, m.is_remote_frame, m.is_rx) for m in got] == [
        (m.arbitration_id, m.is_remote_frame, False) for m in sent
    ]
    assert bytes(got[1].data) == bytes(range(8))


def test_decode_refuses_what_is_not_a_trace(tmp_path):
    (tmp_path / "notes.txt").write_text("hello\n")
    for args, message in (
        (["decode", "missing.log"], "trace 'missing.log' is not a file"),
        (["decode", "notes.txt"], "cannot read trace 'notes.txt'"),
    ):
        r = ddmr(*args, cwd=tmp_path)
        assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
        assert message in r.stderr


def test_a_full_disk_stops_the_trace_not_the_bus(tmp_path, monkeypatch):
    a = can.Bus(interface="virtual", channel="trace-full")
    b = can.Bus(interface="virtual", channel="trace-full")
    traced = TracedBus(a, tmp_path / "full.log", "trace-full")

    def full(msg: can.Message) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(traced._writer, "on_message_received", full)
    try:
        traced.send(can.Message(arbitration_id=0x00D, data=bytes(8), is_extended_id=False))
        traced.send(can.Message(arbitration_id=0x02D, data=bytes(8), is_extended_id=False))
        assert b.recv(1.0) is not None and b.recv(1.0) is not None  # both still went out
        # Sent frames reach the file once the receive queue is read past them
        # (so that the trace stays in time order): the loop's next read.
        assert traced.recv(0.0) is None
        assert traced.error is not None and traced.error.errno == errno.ENOSPC
        assert traced.frames == 0
    finally:
        traced.shutdown()
        b.shutdown()


def test_a_blf_writer_that_refuses_the_channel_cuts_the_trace_not_the_run(tmp_path):
    """python-can's BLF writer packs the channel's number in 16 bits:
    ``bus70000`` makes it raise ``struct.error`` on the first frame sent.
    The run goes on, stops both axes and says in one line where the trace
    ends; before, the error escaped the stop ("could not stop the axes")."""
    r = ddmr(
        "run", "--interface", "virtual", "--channel", "bus70000", "--emulate",
        "--duration", "1", "--quiet", "--trace", "t.blf", cwd=tmp_path,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr and "could not stop" not in r.stderr
    assert r.stderr.count("\n") == 1, r.stderr
    # sent and received frames alike name the channel: none is recorded
    assert "trace 't.blf' cut before any frame was recorded" in r.stderr, r.stderr
    assert "struct.error" in r.stderr, r.stderr
    assert "both axes zeroed and IDLE (confirmed by their heartbeats)" in r.stdout
    assert "side task: trace 't.blf' cut" in r.stdout


def test_an_existing_trace_is_refused_unless_overwrite(tmp_path):
    """As --log: the file a user already has is kept, and --overwrite replaces it."""
    import subprocess
    import sys

    trace = tmp_path / "run.log"
    trace.write_text("mine\n")
    base = [sys.executable, "-m", "ddmr", "run", "--interface", "virtual", "--emulate"]
    base += ["--channel", "trace-overwrite", "--duration", "0.3", "--quiet", "--trace", str(trace)]
    r = subprocess.run(base, capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "exists already: --overwrite replaces it" in r.stderr
    assert trace.read_text() == "mine\n"
    r = subprocess.run([*base, "--overwrite"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert trace.read_text().startswith("(")  # a candump log of this run


def test_at_a_terminal_a_long_frame_breaks_between_signals():
    from ddmr.commands.decode import _fit

    line = (
        "    0.000061 rx 001 node  0 Axis0_Heartbeat Axis_Error=0, Axis_State=IDLE, "
        "Procedure_Result=SUCCESS, Trajectory_Done_Flag=1"
    )
    for width in (60, 80, 100):
        parts = _fit(line, width).split("\n")
        assert all(len(p) <= width for p in parts)
        assert parts[0] == line[: len(parts[0])]  # the head as it was
        assert " ".join(p.strip() for p in parts) == line.strip()
        assert all("=" in p.split()[-1] for p in parts)  # never inside a signal
    assert _fit(line, 200) == line


@pytest.mark.parametrize("suffix", [".asc", ".log", ".blf"])
def test_a_trace_never_runs_backwards_in_time(tmp_path, suffix):
    """A frame received before a send but read after it is written first:
    tools that step through a trace (CANalyzer, canplayer) expect its
    timestamps in order."""
    import subprocess
    import sys

    import can

    trace = tmp_path / f"run{suffix}"
    cmd = [sys.executable, "-m", "ddmr", "run", "--interface", "virtual", "--emulate"]
    cmd += ["--channel", f"order{suffix}", "--duration", "1", "--quiet", "--trace", str(trace)]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    frames = list(can.LogReader(trace))
    stamps = [m.timestamp for m in frames]
    assert len(frames) > 300 and any(not m.is_rx for m in frames)
    back = [(i, a, b) for i, (a, b) in enumerate(itertools.pairwise(stamps)) if b < a]
    assert not back, back[:3]
