"""What every command shares: exit codes, argument types, messages, signals.

Exit codes: 0 success; 1 a simulation diverged (its partial result is saved),
a sweep point failed, or an internal error (a bug: one line, ``--debug``
shows the traceback); 2 bad usage or input (:class:`~adaptive_rfpt.errors.InputError`
and nothing else); 3 ``run``: the simulation completed but lost tracking (it
ends farther from its nominal motion than the motion is large; the full set
of outputs is written, docs/method.md §15); 128 + N a signal N ended the run
(130 Ctrl-C, 143 SIGTERM, 129 SIGHUP; a run saves its partial result).
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import re
import signal
import sys
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ..errors import InputError

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
EXIT_LOST_TRACKING = 3
EXIT_INTERRUPTED = 128 + signal.SIGINT
#: Signals that stop a command as Ctrl-C does (exit 128 + the signal).
STOP_SIGNALS = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGHUP")
                     if hasattr(signal, name))


class CLIError(InputError):
    """Bad usage or input: printed as ``adaptive-rfpt: error: ...``, exit code 2."""


class OutputError(InputError):
    """An output could not be written (a full disk, a folder made read-only, ...)."""


class Stopped(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised where Ctrl-C would be (so a run saves its partial result)."""

    def __init__(self, signum: int):
        super().__init__(f"stopped by {signal.Signals(signum).name}")
        self.signum = signum


#: The signal that stopped the current command (None: none, or Ctrl-C).
_received: list[int] = []


def stop_signal() -> int:
    """The signal that interrupted the command: SIGTERM, SIGHUP or SIGINT."""
    return _received[-1] if _received else signal.SIGINT


def interrupted_code() -> int:
    """The exit code of an interrupted command: 128 + the signal."""
    return 128 + stop_signal()


@contextlib.contextmanager
def stop_signals_raise() -> Iterator[None]:
    """During the block SIGTERM and SIGHUP raise :class:`Stopped` (like Ctrl-C)."""
    _received.clear()
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        _received.append(signum)
        raise Stopped(signum)

    old = {sig: signal.signal(sig, handler) for sig in STOP_SIGNALS}
    try:
        yield
    finally:
        for sig, previous in old.items():
            signal.signal(sig, previous)


# -- messages ------------------------------------------------------------------------


def say(args, *parts: Any) -> None:
    """Print to stdout unless ``--quiet``."""
    if not getattr(args, "quiet", False):
        print(*parts, flush=True)


def error(message: str) -> None:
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

    if text in BUNDLED or text.lstrip().startswith("<"):
        return text
    path = Path(text).expanduser()
    if text.lower().endswith((".urdf", ".xacro")) or os.sep in text or "/" in text or path.exists():
        return str(path.resolve())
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
