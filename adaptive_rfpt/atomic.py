"""Atomic file writes: a file is either its old version or its complete new one.

Every file the package writes (results, partial results, summaries, figures,
replays, reports, scenario files, sweep tables and ``sweep.json``) goes to a
temporary file in the same folder and is moved into place with
``os.replace``, so an interrupted or failed write never leaves a truncated
file that looks valid. The temporary file is hidden (``.summary.json.k3x9_a.json``
for ``summary.json``) and keeps the target's suffix, so writers that infer the
format from it (Matplotlib) work. The new file gets the mode the umask gives
(``0o666 & ~umask``), as ``open`` would.

:func:`atomic_files` writes several files as a set (all or none, the renames
shielded from Ctrl-C), and :func:`folder_lock` keeps a second writer out of
a folder.
"""

from __future__ import annotations

import contextlib
import os
import signal
import tempfile
import threading
from collections.abc import Iterator, Sequence
from pathlib import Path

__all__ = ["FolderBusyError", "atomic_files", "atomic_path", "deferred_signals", "folder_lock",
           "umask_mode", "write_atomic"]

#: Signals held back while a set of files is moved into place.
DEFERRED_SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP")
                         if hasattr(signal, name))


class FolderBusyError(OSError):
    """Another process holds the folder's lock."""


def umask_mode() -> int:
    """The mode ``open`` gives a new file under the current umask."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def _temporary(path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix or ".tmp",
                               dir=path.parent)
    os.close(fd)
    return Path(tmp)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; when the block ends without an
    exception it replaces ``path``, otherwise it is removed. The folder is created."""
    path = Path(path)
    tmp = _temporary(path)
    try:
        yield tmp
        os.chmod(tmp, umask_mode())  # mkstemp creates 0600: use the usual mode
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


@contextlib.contextmanager
def deferred_signals() -> Iterator[None]:
    """Hold Ctrl-C, SIGTERM and SIGHUP back during the block (main thread); a signal
    that arrived is delivered, to the handler that was in place, when it ends.

    The signals are recorded by a Python handler rather than masked: a process
    signal is delivered to any thread that does not mask it (numba's and
    Pinocchio's threads), and Python runs its handlers in the main thread anyway.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    arrived: list[int] = []

    def record(signum, frame):
        arrived.append(signum)

    previous = {}
    try:
        for sig in DEFERRED_SIGNALS:
            previous[sig] = signal.signal(sig, record)
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        for sig in arrived:  # in the order they came (a handler that raises ends it)
            signal.raise_signal(sig)


@contextlib.contextmanager
def atomic_files(paths: Sequence[str | os.PathLike]) -> Iterator[list[Path]]:
    """Yield one temporary path per target of ``paths``; when the block ends without
    an exception they all replace their targets (with signals deferred, so a
    Ctrl-C never leaves half the set), otherwise they are all removed."""
    targets = [Path(p) for p in paths]
    temporaries: list[Path] = []
    try:
        for target in targets:
            temporaries.append(_temporary(target))
        yield temporaries
        mode = umask_mode()
        with deferred_signals():
            for tmp, target in zip(temporaries, targets, strict=True):
                os.chmod(tmp, mode)
                os.replace(tmp, target)
    finally:
        for tmp in temporaries:
            tmp.unlink(missing_ok=True)


def write_atomic(path: str | os.PathLike, data: str | bytes, *, encoding: str = "utf-8") -> Path:
    """Write text or bytes to ``path`` atomically (flushed to disk first); returns the path."""
    path = Path(path)
    raw = data.encode(encoding) if isinstance(data, str) else data
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as handle:
            handle.write(raw)
            handle.flush()
            os.fsync(handle.fileno())
    return path


@contextlib.contextmanager
def folder_lock(folder: str | os.PathLike) -> Iterator[Path]:
    """Hold an exclusive lock on ``folder`` (on the folder itself: no lock file is
    left in it) during the block; :class:`FolderBusyError` at once when another
    process holds it. The lock goes with the process (a killed writer never
    leaves the folder locked)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield folder
        return
    fd = os.open(folder, os.O_RDONLY)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise FolderBusyError(f"another process is writing into {folder}") from None
        yield folder
    finally:
        os.close(fd)
