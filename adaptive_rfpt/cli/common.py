"""What every command shares: exit codes, argument types, messages, signals.

Exit codes: 0 success; 1 a simulation diverged (its partial result is saved),
a sweep point failed, an output could not be written (:class:`OutputError`:
a full disk), or an internal error (a bug: one line, ``--debug``
shows the traceback); 2 bad usage or input (:class:`~adaptive_rfpt.errors.InputError`
and nothing else); 3 ``run``: the simulation completed but lost tracking (it
ends farther from its nominal motion than the motion is large; the full set
of outputs is written, docs/method.md §15); 128 + N a signal N ended the run
(130 Ctrl-C, 143 SIGTERM, 129 SIGHUP; a run saves its partial result).
"""

from __future__ import annotations

import argparse
import errno
import math
import os
import re
import signal
import sys
from pathlib import Path
from typing import Any

from ..errors import InputError
from .signals import (  # noqa: F401 - re-exported: the commands take them from here
    STOP_SIGNALS,
    Stopped,
    holding_signals,
    interrupted_code,
    raise_if_stopped,
    stop_requested,
    stop_signal,
    stop_signals_raise,
)

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
EXIT_LOST_TRACKING = 3
EXIT_INTERRUPTED = 128 + signal.SIGINT


class CLIError(InputError):
    """Bad usage or input: printed as ``adaptive-rfpt: error: ...``, exit code 2."""


class OutputError(Exception):
    """An output could not be written (a full disk, a folder made read-only, ...): not
    bad input, so the command exits with 1 (one line naming what is missing)."""


#: The most logged rows ``plot`` and ``replay`` read from a result (checked before
#: reading: a file may declare any number).
MAX_RESULT_ROWS = 2_000_000


# -- messages ------------------------------------------------------------------------


class StdoutError(OutputError):
    """The standard output cannot be written (``> /dev/full``)."""


def show(*parts: Any, end: str = "\n") -> None:
    """Print to stdout; :class:`StdoutError` when it cannot be written (a closed
    pipe stays a ``BrokenPipeError``: the reader has all it wanted)."""
    try:
        print(*parts, end=end, flush=True)
    except BrokenPipeError:
        raise
    except OSError as exc:
        raise StdoutError(f"cannot write to the standard output: {exc.strerror or exc}"
                          ) from None


def say(args, *parts: Any) -> None:
    """Print to stdout unless ``--quiet``."""
    if not getattr(args, "quiet", False):
        show(*parts)


#: The longest error message printed (a message quoting a huge value is cut).
MESSAGE_LIMIT = 2000


#: The longest unbroken word of a message printed (a huge value quoted in it is cut).
WORD_LIMIT = 200
_LONG_WORD = re.compile(rf"\S{{{WORD_LIMIT + 1},}}")


def _cut_word(match: re.Match) -> str:
    word = match.group(0)
    return f"{word[:100]}...[{len(word) - 150} characters]...{word[-50:]}"


def error(message: str) -> None:
    """Print one error line (long values quoted in it cut, see :data:`WORD_LIMIT`)."""
    message = _LONG_WORD.sub(_cut_word, " ".join(message.splitlines()))
    if len(message) > MESSAGE_LIMIT:
        message = (f"{message[:MESSAGE_LIMIT - 200]} ... [{len(message) - MESSAGE_LIMIT + 100} "
                   f"characters left out] ... {message[-100:]}")
    print(f"adaptive-rfpt: error: {message}", file=sys.stderr, flush=True)


def warn(message: str) -> None:
    print(f"adaptive-rfpt: warning: {message}", file=sys.stderr, flush=True)


def note(message: str) -> None:
    print(f"adaptive-rfpt: {message}", file=sys.stderr, flush=True)


def print_warnings(caught, seen: set[str] | None = None) -> None:
    """Print each caught warning once (a robot loaded twice warns twice); ``seen``:
    messages already printed, updated."""
    seen = set() if seen is None else seen
    for message in dict.fromkeys(str(w.message) for w in caught):
        if message not in seen:
            seen.add(message)
            warn(message)


def oserror_text(exc: OSError) -> str:
    """``PATH: reason`` of an ``OSError``."""
    where = f"{exc.filename}: " if exc.filename else ""
    return f"{where}{exc.strerror or exc}"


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


# -- argument types ------------------------------------------------------------------


def positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value) or value <= 0.0:
        raise argparse.ArgumentTypeError(f"must be a positive finite number, got {text!r}")
    return value


def nonnegative_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value) or value < 0.0:
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text!r}")
    return value


def whole_number(minimum: int, maximum: int | None = None):
    """An argparse type: a whole number in ``[minimum, maximum]``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum}, got {value}")
        if maximum is not None and value > maximum:
            raise argparse.ArgumentTypeError(f"must be <= {maximum}, got {value}")
        return value

    return parse


#: A TCP port.
port = whole_number(1, 65535)


def robot_argument(text: str) -> str:
    """A ``--robot`` value: bundled or example-robot-data name, URDF string, or a
    path (made absolute)."""
    from ..robots import BUNDLED

    if not text.strip():
        raise CLIError("--robot: is empty: give a robot name (adaptive-rfpt robots) or a "
                       "URDF path")
    if text in BUNDLED or text.lstrip().startswith("<"):
        return text
    path = Path(text).expanduser()
    try:
        if (text.lower().endswith((".urdf", ".xacro")) or os.sep in text or "/" in text
                or path.exists()):
            return str(path.resolve())
    except (RuntimeError, OSError) as exc:  # a loop of symbolic links
        raise CLIError(f"--robot: cannot resolve the URDF path {text}: {exc}") from None
    return text


#: What argparse takes for a negative number (its own pattern misses ``-1e-4`` and
#: ``-inf``, so ``--dt -1e-4`` said "expected one argument" instead of the real problem).
NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$|^-(inf|infinity|nan)$",
                             re.IGNORECASE)


def subparser(subs, name: str, help_text: str, epilog: str, *, description: str | None = None):
    """A sub-command's parser (with ``--debug``)."""
    parser = subs.add_parser(name, help=help_text, description=description or help_text,
                             epilog=epilog, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser._negative_number_matcher = NEGATIVE_NUMBER  # no option of ours looks like one
    parser.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                        help="print the traceback of an internal error")
    return parser
