"""Monte-Carlo batches on a Dask distributed cluster (the ``cluster`` extra).

Each task is :func:`ddmr.experiments.montecarlo.score` of one ``[start,
stop)`` block: the sweep travels once to every worker (scattered, a few
hundred bytes) and each task draws its own runs from the seed, so nothing
of size goes to a worker and only the metric rows come back. Results are
gathered in block order, so a sweep on any cluster is the same table as
the sweep run locally.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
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
        local = LocalCluster(  # type: ignore[no-untyped-call]
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
        )
        with local, Client(local) as c:  # type: ignore[no-untyped-call]
            yield c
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
    """A :data:`ddmr.experiments.montecarlo.Mapper` that runs each block as a task on ``c``."""
    from distributed import as_completed

    def run(sw: mc.Sweep, parts: Sequence[tuple[int, int]]) -> list[dict[str, Any]]:
        shared = c.scatter(sw, broadcast=True)
        futures = [c.submit(mc.score, shared, a, b, pure=False) for a, b in parts]
        size = {f.key: b - a for f, (a, b) in zip(futures, parts)}
        with mc.bar(sw.runs, progress) as bar:
            for f in as_completed(futures):  # type: ignore[no-untyped-call]
                bar.update(size[f.key])
        rows: list[dict[str, Any]] = c.gather(futures)
        return rows

    return run
