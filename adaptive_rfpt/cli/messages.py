"""What a command prints: results on stdout (:func:`show`, :func:`say` unless
``--quiet``), errors, warnings and notes on stderr, each one line prefixed
``adaptive-rfpt:``."""

from __future__ import annotations

import re
import sys
from typing import Any

from .errors import StdoutError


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
