"""Every output complete or absent, and sweeps that outlive their workers.

A file the user asked for (``--output``, ``--csv``, ``--json``,
``--markdown``, ``--plots``, ``--log``, the firmware's matrix) is written
under a temporary name beside it and renamed into place only when complete
(:mod:`ddmr.outputs`). The disk fills up for real here: ``RLIMIT_FSIZE`` in
a child process makes ``write(2)`` fail with EFBIG (Python ignores
SIGXFSZ), as a full disk fails with ENOSPC. Interrupts are real signals.
Afterwards the folder holds what it held before: no partial file at the
target, no temporary beside it, an older file of that name untouched.

Dask: a sweep on a local cluster whose worker processes are SIGKILLed
while they hold its blocks still finishes, bit-identical to the sweep run
here; Ctrl-C to the whole process group ends it with one line, exit 130,
no worker's traceback.
"""

from __future__ import annotations

import os
import resource
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from ddmr import Gains, Robot, trajectories
from ddmr.can.logs import LineLog
from ddmr.experiments import montecarlo as mc

SPREADS = mc.Spreads(
    radius_error=0.02,
    separation_error=0.03,
    offset_position=0.05,
    offset_heading=0.1,
    encoder_cpr=8192,
    encoder_noise=2.0,
)


def _sweep(draws: int, duration: float) -> mc.Sweep:
    """Two gain points on a circle, every spread on: ``draws`` runs of each."""
    return mc.Sweep(
        trajectory=trajectories.circle(1.0, 0.2),
        gains=(Gains.pole_placement(0.7, 2.0), Gains.scheduled(0.9, 85.0)),
        robot=Robot(0.033, 0.080),
        q0=(1.05, -0.1, 1.8),
        spreads=SPREADS,
        seed=11,
        draws=draws,
        duration=duration,
        dt=0.01,
    )


ENV = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}  # no .pyc written under the limit


def limited(limit: int):
    def set_limit() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return set_limit


def ddmr(*args: str, cwd: Path, limit: int | None = None, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "ddmr", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
        env=ENV,
        preexec_fn=None if limit is None else limited(limit),
        **kw,
    )


def listing(folder: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(folder)): p.read_bytes() if p.is_file() else b"<dir>"
        for p in sorted(folder.rglob("*"))
    }


# --- the helper -------------------------------------------------------------------------


def test_a_complete_write_takes_the_name_and_leaves_no_temporary(tmp_path):
    from ddmr import outputs  # here, not at the top: the command-level tests need none of it

    target = tmp_path / "out.csv"
    target.write_text("old\n")
    with outputs.writing(target, "w") as f:
        f.write("new\n")
        assert target.read_text() == "old\n"  # not yet: the old file stays until complete
    assert listing(tmp_path) == {"out.csv": b"new\n"}


@pytest.mark.parametrize("error", [OSError(28, "No space left on device"), KeyboardInterrupt()])
def test_a_failed_write_leaves_the_folder_as_it_was(error, tmp_path):
    from ddmr import outputs  # here, not at the top: the command-level tests need none of it

    (tmp_path / "out.npz").write_bytes(b"old")
    before = listing(tmp_path)
    with pytest.raises(type(error)), outputs.replacing(tmp_path / "out.npz") as tmp:
        tmp.write_bytes(b"half of a")
        raise error
    assert listing(tmp_path) == before


def test_overwrite_false_never_replaces_a_file_that_appeared(tmp_path):
    from ddmr import outputs  # here, not at the top: the command-level tests need none of it

    target = tmp_path / "log.csv"
    with pytest.raises(FileExistsError), outputs.writing(target, "w", overwrite=False) as f:
        f.write("mine\n")
        target.write_text("theirs\n")  # another writer got there first
    assert listing(tmp_path) == {"log.csv": b"theirs\n"}


def test_a_device_is_written_in_place_not_replaced(tmp_path):
    """``--output /dev/null`` must not rename a file onto the device node."""
    from ddmr import outputs  # here, not at the top: the command-level tests need none of it

    with outputs.writing("/dev/null", "w") as f:
        f.write("gone\n")
    assert Path("/dev/null").is_char_device()


def test_a_symlink_keeps_its_link_and_its_target_gets_the_content(tmp_path):
    from ddmr import outputs  # here, not at the top: the command-level tests need none of it

    real = tmp_path / "real.csv"
    real.write_text("old\n")
    (tmp_path / "link.csv").symlink_to(real)
    with outputs.writing(tmp_path / "link.csv", "w") as f:
        f.write("new\n")
    assert (tmp_path / "link.csv").is_symlink() and real.read_text() == "new\n"


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT])
def test_a_signal_mid_write_removes_the_temporary_and_still_ends_the_process(sig, tmp_path):
    code = (
        "import os, signal, sys\n"
        "from ddmr import outputs\n"
        "with outputs.writing(sys.argv[1], 'w') as f:\n"
        "    f.write('x' * 100000)\n"
        f"    os.kill(os.getpid(), {int(sig)})\n"
        "    f.write('never')\n"
    )
    (tmp_path / "o.csv").write_text("old\n")
    r = subprocess.run([sys.executable, "-c", code, str(tmp_path / "o.csv")], capture_output=True)
    # Killed by the signal, as without ddmr.outputs (an uncaught KeyboardInterrupt
    # ends Python by SIGINT too).
    assert r.returncode == -sig, r.stderr
    assert listing(tmp_path) == {"o.csv": b"old\n"}


# --- every writer of the commands, on a disk that fills up -------------------------------

SWEEP = ["sweep", "--zeta", "0.5,0.7", "--omega-n", "1,2", "--duration", "2", "--no-progress"]
MC = ["sweep", "--monte-carlo", "3000", "--duration", "1", "--no-progress"]


@pytest.mark.parametrize(
    ("argv", "target"),
    [
        ([*MC, "--output", "o.csv"], "o.csv"),
        ([*MC, "--output", "o.npz"], "o.npz"),
        ([*SWEEP, "--csv", "o.csv"], "o.csv"),
        ([*SWEEP, "--json", "o.json"], "o.json"),
    ],
    ids=["mc-csv", "mc-npz", "sweep-csv", "sweep-json"],
)
@pytest.mark.parametrize("old", [False, True], ids=["new", "over-old"])
def test_a_full_disk_leaves_no_partial_output(argv, target, old, tmp_path):
    if old:
        (tmp_path / target).write_bytes(b"an older result\n")
    before = listing(tmp_path)
    full = ddmr(*argv, cwd=tmp_path)  # without the limit: the file is bigger than it
    assert full.returncode == 0, full.stderr
    size = (tmp_path / target).stat().st_size
    (tmp_path / target).unlink()
    if old:
        (tmp_path / target).write_bytes(b"an older result\n")
    r = ddmr(*argv, cwd=tmp_path, limit=size // 2)
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr and r.stderr.count("\n") == 1
    assert "File too large" in r.stderr
    assert listing(tmp_path) == before


def test_a_full_disk_leaves_no_partial_report(tmp_path):
    argv = ["sweep", "--paper", "--no-progress", "--markdown", "report.md"]
    full = ddmr(*argv, cwd=tmp_path)
    assert full.returncode == 0, full.stderr
    size = (tmp_path / "report.md").stat().st_size
    (tmp_path / "report.md").unlink()
    r = ddmr(*argv, cwd=tmp_path, limit=size // 2)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert "File too large" in r.stderr
    assert listing(tmp_path) == {}


def test_a_full_disk_leaves_no_partial_plot(tmp_path):
    """The limit between the plots' sizes: the small ones are written whole,
    the first too big for it leaves nothing, and nothing after it is tried."""
    pytest.importorskip("matplotlib")
    argv = ["sweep", "--paper", "--no-progress", "--plots", "plots"]
    full = ddmr(*argv, cwd=tmp_path)
    assert full.returncode == 0, full.stderr
    sizes = sorted(p.stat().st_size for p in (tmp_path / "plots").glob("*.png"))
    assert len(sizes) >= 2
    whole = dict(listing(tmp_path / "plots"))
    for p in (tmp_path / "plots").glob("*.png"):
        p.unlink()
    r = ddmr(*argv, cwd=tmp_path, limit=(sizes[0] + sizes[-1]) // 2)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    left = listing(tmp_path / "plots")
    assert all(data == whole[name] for name, data in left.items()), sorted(left)
    assert len(left) < len(whole)


def test_the_firmware_matrix_is_never_half_written(tmp_path):
    from ddmr.parity.firmware import MATRIX_RS

    matrix = tmp_path / MATRIX_RS
    matrix.parent.mkdir(parents=True)
    matrix.write_text("// the previous matrix\n")
    code = "import sys; from ddmr.parity import firmware; sys.exit(firmware.main(sys.argv[1:]))"
    r = subprocess.run(
        [sys.executable, "-c", code, str(tmp_path)],
        capture_output=True,
        text=True,
        env=ENV,
        preexec_fn=limited(1000),
    )
    assert r.returncode != 0
    assert listing(matrix.parent) == {matrix.name: b"// the previous matrix\n"}
    ok = subprocess.run([sys.executable, "-c", code, str(tmp_path)], capture_output=True, env=ENV)
    assert ok.returncode == 0 and matrix.read_text().startswith("//")
    assert len(matrix.read_bytes()) > 1000 and listing(matrix.parent).keys() == {matrix.name}


def test_an_interrupt_while_writing_the_output_leaves_no_file(tmp_path, monkeypatch):
    """Ctrl-C lands while ``mc.write`` is writing rows (where a header-only CSV used to be left)."""
    import csv

    table = mc.sweep(_sweep(draws=50, duration=1.0))
    real_writer = csv.writer

    class Interrupted:
        def __init__(self, f):
            self.w = real_writer(f)

        def writerow(self, row):
            self.w.writerow(row)

        def writerows(self, rows):
            for i, r in enumerate(rows):
                if i == 20:
                    os.kill(os.getpid(), signal.SIGINT)  # a real SIGINT: KeyboardInterrupt
                self.w.writerow(r)

    monkeypatch.setattr(mc.csv, "writer", Interrupted)
    with pytest.raises(KeyboardInterrupt):
        mc.write(tmp_path / "o.csv", table)
    assert listing(tmp_path) == {}


# --- the run's log ------------------------------------------------------------------------


def test_a_log_whose_header_cannot_be_written_leaves_nothing(tmp_path):
    r = ddmr(
        "run", "--interface", "virtual", "--channel", "log-header", "--emulate", "--quiet",
        "--duration", "0.2", "--log", "run.csv", cwd=tmp_path, limit=10,
    )  # fmt: skip
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr and "File too large" in r.stderr
    assert listing(tmp_path) == {}


def test_a_log_takes_its_name_when_closed_and_not_before(tmp_path):
    from ddmr import outputs  # here, not at the top: the command-level tests need none of it

    path = tmp_path / "run.csv"
    path.write_text("the previous run\n")
    log = LineLog(path, ("t", "x"), overwrite=True, atomic=True)
    log.write((0.0, 1.0))
    assert path.read_text() == "the previous run\n"  # the old log, whole, until the end
    assert outputs.partial_path(path).read_text() == "t,x\n0.0,1.0\n"
    log.close()
    assert listing(tmp_path) == {"run.csv": b"t,x\n0.0,1.0\n"}


def test_the_emulators_log_is_complete_under_its_name_or_refused_before_the_bus(tmp_path):
    """``ddmr emulate --log``: rows go to FILE.part and FILE appears only when
    the emulator stops (replacing an old FILE); a FILE.part already there (a
    killed emulator's rows) is refused in one line before any bus opens."""
    argv = ["emulate", "--interface", "virtual", "--channel", "emu-log", "--duration", "0.3"]
    (tmp_path / "truth.csv").write_text("an old log\n")
    done = ddmr(*argv, "--log", "truth.csv", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    files = listing(tmp_path)
    assert set(files) == {"truth.csv"}
    lines = files["truth.csv"].decode().splitlines()
    assert lines[0].startswith("t,") and len(lines) > 10
    assert all(line.count(",") == lines[0].count(",") for line in lines)

    (tmp_path / "truth.csv.part").write_text("t,x\n0.0,1.0\n")
    refused = ddmr(*argv, "--log", "truth.csv", cwd=tmp_path)
    assert refused.returncode == 2
    assert refused.stderr.count("\n") == 1 and "truth.csv.part exists" in refused.stderr
    assert (tmp_path / "truth.csv.part").read_text() == "t,x\n0.0,1.0\n"


# --- Dask: lost workers and Ctrl-C ----------------------------------------------------------


@pytest.mark.slow
def test_a_sweep_survives_two_workers_killed_under_it_and_is_bit_identical():
    pytest.importorskip("distributed")
    from ddmr.experiments import cluster

    sw = _sweep(draws=3000, duration=4.0)
    here = mc.sweep(sw, chunk=100_000)
    killed: list[int] = []
    busy_when_killed: list[int] = []
    finished = threading.Event()

    def kill_two(c) -> None:
        """SIGKILL a worker that is running blocks, wait until it has left, twice."""
        for _ in range(2):
            while not finished.is_set():
                processing = {w: ts for w, ts in c.processing().items() if ts}
                if processing:
                    break
                time.sleep(0.02)
            else:
                return
            addr = next(iter(processing))
            pid = c.run(os.getpid, workers=[addr])[addr]
            busy_when_killed.append(len(processing[addr]))
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)
            while addr in c.scheduler_info()["workers"] and not finished.is_set():
                time.sleep(0.02)

    with cluster.client(workers=2) as c:
        killer = threading.Thread(target=kill_two, args=(c,), daemon=True)
        killer.start()
        try:
            there = mc.sweep(sw, chunk=150, mapper=cluster.dask_mapper(c))
        finally:
            finished.set()
            killer.join(30)
    assert len(killed) == 2 and all(busy_when_killed), (killed, busy_when_killed)
    assert here.keys() == there.keys()
    for k in here:
        if k == "error":  # each run's error text, or ""
            assert list(here[k]) == list(there[k])
        else:
            assert np.array_equal(here[k], there[k], equal_nan=True), k
            assert here[k].dtype == there[k].dtype, k


@pytest.mark.slow
def test_ctrl_c_to_the_process_group_is_one_line_exit_130_without_worker_tracebacks(tmp_path):
    pytest.importorskip("distributed")
    p = subprocess.Popen(
        [sys.executable, "-m", "ddmr", *MC[:2], "50000", "--duration", "20", "--chunk", "500",
         "--cluster", "local", "--workers", "2", "--no-progress"],
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True,  # its own process group, as a terminal's foreground job
    )  # fmt: skip
    err = ""
    try:
        # Wait until both workers run blocks: their processes are children of the sweep.
        while len(_children(p.pid)) < 2 and p.poll() is None:
            time.sleep(0.1)
        time.sleep(1.0)  # a moment for the blocks to be under way (not asserted on)
        os.killpg(p.pid, signal.SIGINT)
        _, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
    assert p.returncode == 130, err
    assert err == "ddmr sweep: interrupted\n", err


def _children(pid: int) -> list[int]:
    out = subprocess.run(["ps", "-o", "pid=", "--ppid", str(pid)], capture_output=True, text=True)
    return [int(x) for x in out.stdout.split()]
