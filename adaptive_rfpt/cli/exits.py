"""How a command ends: its exit code, and the code of an ``OSError`` that ended it.

Exit codes: 0 success; 1 a simulation diverged (its partial result is saved),
a sweep point failed, an output could not be written (:class:`~.errors.OutputError`:
a full disk), or an internal error (a bug: one line, ``--debug``
shows the traceback); 2 bad usage or input (:class:`~adaptive_rfpt.errors.InputError`
and nothing else); 3 ``run``: the simulation completed but lost tracking (it
ends farther from its nominal motion than the motion is large; the full set
of outputs is written, docs/method.md §15); 128 + N a signal N ended the run
(130 Ctrl-C, 143 SIGTERM, 129 SIGHUP; a run saves its partial result: the
signals are in :mod:`.signals`).
"""

from __future__ import annotations

import errno
import signal

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
EXIT_LOST_TRACKING = 3
EXIT_INTERRUPTED = 128 + signal.SIGINT


#: ``errno`` of a write that failed for lack of room: exit 1, not bad input.
WRITE_FAILURES = frozenset(getattr(errno, name) for name in ("ENOSPC", "EDQUOT", "EIO", "EFBIG")
                           if hasattr(errno, name))
#: Why a path given cannot be used, by ``errno``: bad input (exit 2), with the fix.
PATH_PROBLEMS = {
    errno.EROFS: "the file system is read-only: choose a folder on a writable one",
    errno.EACCES: "permission denied: choose a path you may write to",
    errno.EPERM: "permission denied: choose a path you may write to",
    errno.ENAMETOOLONG: "a name in the path is too long (at most 255 bytes): shorten it",
    errno.ENOTDIR: "a part of the path is a file, not a folder: choose another path",
    errno.EISDIR: "it is a folder, not a file: choose another path",
    errno.ELOOP: "the path is a loop of symbolic links: fix the link",
    errno.ENOENT: "it does not exist (was the working directory deleted?)",
}


def os_error_report(exc: OSError) -> tuple[int, str]:
    """The exit code and the one-line message of an ``OSError`` that ended a command."""
    where = f"{exc.filename}: " if exc.filename else ""
    if exc.errno in WRITE_FAILURES:
        target = where or "an output: "
        return EXIT_FAILED, f"could not write {target}{exc.strerror or exc}"
    fix = PATH_PROBLEMS.get(exc.errno)
    if fix is not None:
        return EXIT_USAGE, f"cannot use {where or 'a path: '}{fix}"
    return EXIT_FAILED, f"{where}{exc.strerror or exc}"
