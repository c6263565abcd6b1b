"""Lines for a terminal: progress lines redrawn with ``\\r`` must fit its width
(a wrapped line leaves a trail of lines)."""

from __future__ import annotations

import shutil


def terminal_width() -> int:
    """Columns of the terminal (80 when unknown)."""
    try:
        return shutil.get_terminal_size(fallback=(80, 24)).columns
    except (OSError, ValueError):
        return 80


def fit(line: str, width: int | None = None) -> str:
    """``line`` cut to leave the last column of a ``width``-column terminal free
    (so ``\\r`` redraws it in place)."""
    room = max((terminal_width() if width is None else width) - 1, 10)
    return line if len(line) <= room else line[: room - 3] + "..."
