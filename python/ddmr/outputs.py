"""Files the user asked for appear complete or not at all.

A result file (``ddmr sweep --output``, ``--csv``, ``--plots``, a run's
``--log``) is written under a temporary name in the same folder and renamed
onto its own name only once it is complete. ``rename(2)`` within one
filesystem is atomic, so a reader, a script waiting for the file, or the
user after a Ctrl-C or a full disk sees either the whole file or none (and
an older file of that name, if there was one, untouched). A temporary file
in another folder would not do: a rename across filesystems is a copy.

The standard library has the pieces (``os.replace``, ``os.link``,
``os.fsync``) but no helper joining them; ``atomicwrites``, the package that
did, is archived by its author. This module is that helper, kept small so
that every writer of ddmr and of the emulator uses the same one.

- :func:`replacing` gives a temporary path (for writers that take a path,
  such as ``numpy.savez`` or ``matplotlib``'s ``savefig``);
- :func:`writing` gives an open file;
- :func:`partial_path` and :func:`publish` serve a file written over a long
  time (a run's log): it grows under :func:`partial_path` and is published
  when the run ends.
"""

from __future__ import annotations

import contextlib
import errno
import os
import secrets
import signal
import stat
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

__all__ = [
    "PARTIAL_SUFFIX",
    "is_replaceable",
    "partial_path",
    "publish",
    "replacing",
    "target",
    "writing",
]

#: What a file being written carries after its own name until it is complete.
PARTIAL_SUFFIX = ".part"


def partial_path(path: str | os.PathLike[str]) -> Path:
    """Where a long-written file grows before :func:`publish`: ``FILE.part``
    beside ``FILE``. A fixed name (not a random one) so that a live reader
    can follow it, and a killed writer's rows are found next to the file
    they were meant for."""
    p = Path(path)
    return p.with_name(p.name + PARTIAL_SUFFIX)


def target(path: str | os.PathLike[str]) -> Path:
    """Where writing ``path`` lands: a symlink's target (renaming onto the link
    would replace the link with a file, leaving its target stale)."""
    p = Path(path)
    return Path(os.path.realpath(p)) if p.is_symlink() else p


def is_replaceable(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` may be written by renaming a new file onto it: it is
    absent or a regular file. ``--output /dev/stdout``, ``--log /dev/full``
    or a FIFO are written in place: a rename would replace the device node
    (as root, ``/dev/null`` itself) and leave the reader unserved."""
    try:
        return stat.S_ISREG(os.stat(path).st_mode)
    except FileNotFoundError:
        return True


def _temporary(path: Path) -> Path:
    """A new, empty file beside ``path``, created with the permissions a plain
    ``open`` would give (``mkstemp``'s are 0600), and ``path``'s suffix kept
    (``numpy.savez`` appends ``.npz`` to a name without it; ``savefig``
    picks the format by it)."""
    folder = path.parent
    for _ in range(100):
        tmp = folder / f".{path.name}.{secrets.token_hex(4)}.tmp{path.suffix}"
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
        os.close(fd)
        return tmp
    raise FileExistsError(f"no free temporary name beside {str(path)!r}")


def _sync(path: Path) -> None:
    # The data before the name: after a power cut the new name must not
    # point at blocks that never reached the disk.
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _sync_folder(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass  # some filesystems do not sync folders; the rename itself is done
    finally:
        os.close(fd)


def publish(tmp: str | os.PathLike[str], path: str | os.PathLike[str], *, overwrite: bool) -> None:
    """Gives the complete file ``tmp`` its name ``path`` (same folder).

    ``overwrite=False`` never replaces a file that is there: the name is
    taken by a hard link, which fails if it exists (``FileExistsError``, and
    ``tmp`` stays), then ``tmp`` is removed.
    """
    tmp, path = Path(tmp), Path(path)
    _sync(tmp)
    if overwrite:
        os.replace(tmp, path)
    else:
        try:
            os.link(tmp, path)
        except FileExistsError:
            # Named by the file that is there, not by the temporary one.
            raise FileExistsError(errno.EEXIST, os.strerror(errno.EEXIST), str(path)) from None
        except OSError:  # a filesystem without hard links: check, then rename
            if path.exists():
                raise FileExistsError(17, "File exists", str(path)) from None
            os.rename(tmp, path)
        else:
            os.unlink(tmp)
    _sync_folder(path.parent)


class _Signalled(BaseException):
    """SIGTERM or SIGHUP arrived while a file was being written."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


#: The signals that kill a process outright by default, and that
#: :func:`replacing` turns into an exception while it writes, so that its
#: temporary file is removed first (SIGINT is ``KeyboardInterrupt`` already).
_KILLING = tuple(getattr(signal, n) for n in ("SIGTERM", "SIGHUP") if hasattr(signal, n))


@contextlib.contextmanager
def _killing_signals_raise() -> Iterator[None]:
    """While the block runs, SIGTERM and SIGHUP (where their handler is the
    default, which would kill the process on the spot) raise; once the block
    has cleaned up, the signal is delivered again with the default handler,
    so the process still dies of it (exit status 128 + signal, as without)."""
    if threading.current_thread() is not threading.main_thread():
        yield  # handlers can only be set from the main thread
        return

    def handler(signum: int, frame: object) -> None:
        raise _Signalled(signum)

    old = {s: signal.getsignal(s) for s in _KILLING}
    ours = [s for s, h in old.items() if h is signal.SIG_DFL]
    for s in ours:
        signal.signal(s, handler)
    try:
        yield
    except _Signalled as e:
        for s in ours:
            signal.signal(s, signal.SIG_DFL)
        ours = []
        os.kill(os.getpid(), e.signum)
        raise  # only reached if the signal does not end the process
    finally:
        for s in ours:
            signal.signal(s, old[s])


@contextlib.contextmanager
def replacing(path: str | os.PathLike[str], *, overwrite: bool = True) -> Iterator[Path]:
    """A temporary path to write ``path``'s content to; renamed onto ``path``
    when the block ends normally, removed when it raises (``OSError`` of a
    full disk, ``KeyboardInterrupt``, anything) or SIGTERM or SIGHUP arrive."""
    path = target(path)
    if not is_replaceable(path):
        yield path  # a device or a FIFO: written in place (a rename would replace the node)
        return
    with _killing_signals_raise():
        tmp = _temporary(path)
        try:
            yield tmp
            publish(tmp, path, overwrite=overwrite)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise


@contextlib.contextmanager
def writing(
    path: str | os.PathLike[str], mode: str = "w", *, overwrite: bool = True, **kw: Any
) -> Iterator[IO[Any]]:
    """``open(tmp, mode, **kw)`` for :func:`replacing`'s temporary path: the file
    is closed, then published, when the block ends normally."""
    if not mode.startswith("w"):
        raise ValueError(f"mode must be a write mode ('w', 'wb', ...), got {mode!r}")
    with replacing(path, overwrite=overwrite) as tmp, open(tmp, mode, **kw) as f:
        yield f
