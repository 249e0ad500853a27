"""Monte-Carlo batches on a Dask distributed cluster (the ``cluster`` extra).

Each task is :func:`ddmr.experiments.montecarlo.score` of one ``[start,
stop)`` block of run indices: the sweep (a few hundred bytes) travels with
each task and the task draws its own runs from the seed, so nothing of size
goes to a worker and only the metric rows come back. Results are put in
block order, so a sweep on any cluster is the same table as the sweep run
locally.

Nothing is scattered: a task holds all it needs, so when a worker dies the
scheduler can run its blocks again elsewhere, and :func:`dask_mapper`
submits a block again by its indices if Dask gives up on it
(``KilledWorker``, a cancelled future) while any worker remains. The
result is bit-identical either way (a block's runs depend only on the seed
and the indices).

A local cluster's worker processes never take SIGINT (they start with it
ignored, :func:`client`): a Ctrl-C at the terminal reaches
the whole process group, and the workers' own ``KeyboardInterrupt``
tracebacks would bury the one line that matters. The sweep's process takes
the interrupt, kills the workers (their results are not wanted) and closes
the cluster.
"""

from __future__ import annotations

import asyncio
import contextlib
import importlib.util
import logging
import os
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
from collections.abc import Iterator, Sequence
from typing import Any

from ddmr.experiments import montecarlo as mc

__all__ = ["INSTALL", "client", "dask_mapper", "require"]

#: How to get Dask's distributed scheduler.
INSTALL = "pip install 'ddmr[cluster]'"

#: How long a sweep waits for the first worker of a scheduler it joins (s).
WAIT_FOR_WORKERS = 60.0


def require(feature: str) -> None:
    """A ``ValueError`` naming the extra, before anything runs, if Dask is absent."""
    if importlib.util.find_spec("distributed") is None:
        raise ValueError(f"{feature} needs dask.distributed, which is not installed: {INSTALL}")


#: How often a block is submitted again after Dask gave up on it (its
#: workers died under it) before the sweep fails.
RESUBMITS = 5

#: How long closing a local cluster after an interrupt (its workers killed)
#: may take before it is given up (s).
CLOSE_TIMEOUT = 2.0


@contextlib.contextmanager
def _workers_ignore_sigint() -> Iterator[None]:
    """Worker processes started meanwhile begin with SIGINT ignored.

    Python installs its ``KeyboardInterrupt`` handler only where SIGINT is
    not ignored when it starts, and an ignored signal stays ignored across
    ``exec``. So the workers' interpreter is started through a two-line
    ``sh`` script that ignores SIGINT and ``exec``s this Python (the
    executable ``multiprocessing`` spawns, which Dask's nanny uses; restored
    afterwards). Nothing changes in this process, so a Ctrl-C at any time,
    while the cluster starts too, interrupts the sweep. Where the script
    cannot run (no ``sh``, a temporary folder mounted noexec), the workers
    start as they would, and :func:`dask_setup` ignores SIGINT in each as
    soon as it runs.
    """
    from multiprocessing import spawn

    sh = shutil.which("sh")
    if os.name != "posix" or sh is None:
        yield
        return
    with tempfile.TemporaryDirectory(prefix="ddmr-dask-") as folder:
        exe = os.path.join(folder, "python")
        with open(exe, "w") as f:
            f.write(f"#!{sh}\ntrap '' INT\nexec {shlex.quote(sys.executable)} \"$@\"\n")
        os.chmod(exe, 0o755)
        try:
            usable = subprocess.run([exe, "-c", ""], timeout=60).returncode == 0
        except (OSError, subprocess.SubprocessError):
            usable = False
        if not usable:
            yield
            return
        old = spawn.get_executable()
        spawn.set_executable(exe)
        try:
            yield
        finally:
            spawn.set_executable(os.fsdecode(old) if old is not None else sys.executable)


@contextlib.contextmanager
def _interrupt_deferred() -> Iterator[None]:
    """A Ctrl-C while the block runs raises ``KeyboardInterrupt`` when it ends.

    For the start of a local cluster: interrupted halfway, distributed keeps
    the half-made cluster and fails on it again at exit, with a traceback.
    Deferred, the cluster is whole, and :func:`client` closes it.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    old = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)
    if caught:
        raise KeyboardInterrupt


def _close_now(local: Any) -> None:
    """Closes ``local`` at once, after an interrupt or a failure: its
    workers' results are not wanted, so they are killed rather than left to
    finish the block at hand (seconds, for a large one), then the cluster is
    closed within :data:`CLOSE_TIMEOUT` (a close left to time out would be
    retried by distributed at exit, for 10 s more)."""
    for nanny in list(getattr(local, "workers", {}).values()):
        pid = getattr(getattr(nanny, "process", None), "pid", None)
        if isinstance(pid, int):
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)
    with contextlib.suppress(Exception):
        local.close(timeout=CLOSE_TIMEOUT)


def dask_setup(worker: Any) -> None:
    """A worker preload (``--preload ddmr.experiments.cluster``; a local
    cluster's workers load it, restarted ones included): SIGINT ignored, for
    a worker started by an event loop that did not inherit the block."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextlib.contextmanager
def client(scheduler: str | None = None, workers: int | None = None) -> Iterator[Any]:
    """A ``distributed.Client``: of a new ``LocalCluster`` of ``workers`` processes
    (``scheduler=None``), or of the scheduler at ``scheduler`` (``tcp://host:8786``,
    or a scheduler file).

    Each local worker gets one thread: the batch scorer already spreads a
    batch over every core the process may use.
    """
    from distributed import Client, LocalCluster

    if scheduler is None:
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ValueError(f"workers must be an int >= 1, got {workers!r}")
        with _workers_ignore_sigint():
            local = None
            try:
                with _interrupt_deferred():
                    local = LocalCluster(  # type: ignore[no-untyped-call]
                        n_workers=workers,
                        threads_per_worker=1,
                        processes=True,
                        dashboard_address=None,
                        # Its HTTP server (health checks) on a free port, not
                        # on 8787 with a warning when another cluster has it.
                        scheduler_kwargs={"dashboard_address": ":0"},
                        preload=[__name__],
                        # The workers' warnings: a worker the scheduler restarts
                        # or a task cancelled at close is the sweep's business.
                        silence_logs=logging.ERROR,
                    )
                with Client(local) as c:  # type: ignore[no-untyped-call]
                    yield c
            except BaseException:
                # Interrupted or failed: the workers' results are not wanted,
                # so they are killed, not waited for, and the scheduler (in
                # this process) does not log each result it can no longer
                # hand over: the one line is ddmr's.
                for name in ("distributed", "tornado"):  # tornado: distributed's callbacks
                    logging.getLogger(name).setLevel(logging.CRITICAL + 1)
                if local is not None:
                    _close_now(local)
                raise
            else:
                local.close()
        return
    # A scheduler file (``dask scheduler --scheduler-file``, as batch jobs
    # write it on a shared disk) holds the address: either is accepted.
    where = {"scheduler_file": scheduler} if os.path.isfile(scheduler) else {"address": scheduler}
    try:
        c = Client(**where, timeout="10s")  # type: ignore[no-untyped-call]
    except (OSError, TimeoutError) as e:
        raise ValueError(f"scheduler {scheduler!r}: cannot connect ({e})") from None
    with c:
        try:  # tasks sent to a scheduler without workers would wait forever
            c.wait_for_workers(1, timeout=WAIT_FOR_WORKERS)
        except TimeoutError:
            raise ValueError(
                f"scheduler {scheduler!r}: no worker joined within {WAIT_FOR_WORKERS:g} s"
            ) from None
        yield c


def dask_mapper(c: Any, progress: bool = False) -> mc.Mapper:
    """A :data:`ddmr.experiments.montecarlo.Mapper` that runs each block as a task on ``c``.

    A block whose task Dask gave up on is submitted again (at most
    :data:`RESUBMITS` times) while the cluster has a worker; with none left,
    or beyond that, the sweep fails with a ``RuntimeError`` naming the block.
    """
    from distributed import as_completed

    def submit(sw: mc.Sweep, a: int, b: int) -> Any:
        return c.submit(mc.score, sw, a, b, pure=False)

    def run(sw: mc.Sweep, parts: Sequence[tuple[int, int]]) -> list[dict[str, Any]]:
        block = {}
        for i, (a, b) in enumerate(parts):
            block[submit(sw, a, b)] = i
        rows: list[dict[str, Any] | None] = [None] * len(parts)
        tries = [0] * len(parts)
        done = as_completed(list(block))  # type: ignore[no-untyped-call]
        with mc.bar(sw.runs, progress) as bar:
            for f in done:
                i = block.pop(f)
                a, b = parts[i]
                if f.status == "finished":
                    rows[i] = f.result()
                    bar.update(b - a)
                    continue
                error = f.exception() if f.status == "error" else None
                if error is not None and not _lost(error):
                    raise error  # the block's own error (a bug): as it is
                if tries[i] >= RESUBMITS or not c.scheduler_info()["workers"]:
                    why = error or "its task was cancelled"
                    raise RuntimeError(f"runs {a}..{b - 1} could not be run on the cluster: {why}")
                tries[i] += 1
                g = submit(sw, a, b)
                block[g] = i
                done.add(g)  # type: ignore[no-untyped-call]
        return [r for r in rows if r is not None]

    return run


def _lost(why: BaseException) -> bool:
    """Whether a block failed because the cluster lost it (its workers died,
    its future was cancelled), not because of an error of its own."""
    from distributed.scheduler import KilledWorker

    return isinstance(why, (KilledWorker, asyncio.CancelledError))
