"""Progress of a sweep on stderr: points done / total, failures, time left.

On a terminal one line, cut to its width, is redrawn as points finish;
elsewhere (a log file, a pipe, CI) nothing is written until the final line.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

from ..terminal_lines import fit


def format_duration(seconds: float) -> str:
    """``"42 s"``, ``"3 min 05 s"``, ``"2 h 07 min"``."""
    if seconds != seconds or seconds == float("inf"):
        return "?"
    seconds = max(0.0, seconds)
    if seconds < 60:
        return f"{seconds:.0f} s" if seconds >= 10 else f"{seconds:.1f} s"
    minutes, secs = divmod(int(round(seconds)), 60)
    if minutes < 60:
        return f"{minutes} min {secs:02d} s"
    hours, minutes = divmod(minutes, 60)
    return f"{hours} h {minutes:02d} min"


class SweepProgress:
    """Counts finished points and reports them (``enabled=None``: only on a TTY)."""

    def __init__(self, total: int, resumed: int, to_run: int, *, stream: TextIO | None = None,
                 enabled: bool | None = None, label: str = "sweep", resumed_diverged: int = 0,
                 columns: int | None = None):
        self.stream = stream if stream is not None else sys.stderr
        self.columns = columns  # of the terminal (None: asked when drawing)
        if enabled is None:
            isatty = getattr(self.stream, "isatty", None)
            enabled = bool(isatty and isatty())
        self.live = enabled
        self.total = total
        self.resumed = resumed
        self.to_run = to_run
        self.label = label
        self.run = 0
        self.failed = 0
        self.diverged = resumed_diverged  # counted over all done points
        self.lost = 0  # points that lost tracking (of this run)
        self.start = time.perf_counter()
        self._width = 0
        if self.live:
            self._draw()

    @property
    def done(self) -> int:
        return self.resumed + self.run

    @property
    def elapsed(self) -> float:
        return time.perf_counter() - self.start

    def eta(self) -> float:
        """Estimated seconds left for the points of this run."""
        if self.run == 0:
            return float("nan")
        return self.elapsed / self.run * (self.to_run - self.run)

    def update(self, status: str) -> None:
        self.run += 1
        if status == "failed":
            self.failed += 1
        elif status == "diverged":
            self.diverged += 1
        elif status == "lost-tracking":
            self.lost += 1
        if self.live:
            self._draw()

    def _line(self) -> str:
        parts = [f"{self.label}: {self.done}/{self.total} points"]
        if self.resumed:
            parts.append(f"{self.resumed} resumed")
        parts.append(f"{self.diverged} diverged")
        if self.lost:
            parts.append(f"{self.lost} lost tracking")
        parts.append(f"{self.failed} failed")
        if self.run < self.to_run:
            parts.append(f"about {format_duration(self.eta())} left")
        return ", ".join(parts)

    def _draw(self) -> None:
        line = fit(self._line(), self.columns)
        pad = max(0, self._width - len(line))
        self.stream.write("\r" + line + " " * pad)
        self.stream.flush()
        self._width = len(line)

    def close(self, note: str = "") -> None:
        """The final line (always written)."""
        summary = (f"{self.label}: {self.done}/{self.total} points done ({self.resumed} "
                   f"resumed, {self.run} run), {self.diverged} diverged, "
                   + (f"{self.lost} lost tracking, " if self.lost else "")
                   + f"{self.failed} failed "
                   f"in {format_duration(self.elapsed)}")
        if note:
            summary += f"; {note}"
        if self.live:
            pad = max(0, self._width - len(summary))
            self.stream.write("\r" + summary + " " * pad + "\n")
        else:
            self.stream.write(summary + "\n")
        self.stream.flush()
