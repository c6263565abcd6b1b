"""The progress lines of the commands (``run``, ``identify``, ...): one line redrawn
with ``\\r``, never wider than the terminal (a wrapped line would leave a trail of
lines)."""

from __future__ import annotations

import sys

from ..terminal_lines import fit, terminal_width


class ProgressLine:
    """One line on a terminal redrawn with ``\\r``: a bar of ``width`` characters
    (shrunk to fit, left out below 5) and a text, cut to ``columns`` (default: the
    terminal's, asked at each draw)."""

    def __init__(self, stream=None, width: int = 24, columns: int | None = None):
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self.columns = columns
        self._length = 0

    def draw(self, fraction: float, text: str) -> None:
        """Redraw the line: the bar ``fraction`` full (clipped to [0, 1]), then ``text``."""
        frac = min(max(fraction, 0.0), 1.0)
        columns = self.columns if self.columns is not None else terminal_width()
        bar = max(0, min(self.width, columns - 1 - len(text) - 2))
        filled = int(frac * bar + 0.5)
        line = fit((f"[{'#' * filled}{'.' * (bar - filled)}]" if bar >= 5 else "") + text,
                   columns)
        pad = max(self._length - len(line), 0)
        self.stream.write("\r" + line + " " * pad)
        self.stream.flush()
        self._length = len(line)

    def close(self) -> None:
        """End the line (if anything was drawn)."""
        if self._length:
            self.stream.write("\n")
            self.stream.flush()
            self._length = 0


class ProgressBar(ProgressLine):
    """The progress of a run: simulated time, real-time factor and the current
    max |e|."""

    def __call__(self, p) -> None:
        frac = min(max(p.t / p.duration, 0.0), 1.0) if p.duration > 0 else 1.0
        self.draw(frac, f" {100 * frac:3.0f}%  t = {p.t:.2f} / {p.duration:g} s  "
                        f"real-time x{p.real_time_factor:.2f}  max|e| = {p.max_abs_error:.2e}")


class StageProgress(ProgressLine):
    """The progress of a command made of stages: the stage and its share done."""

    def __call__(self, stage: str, fraction: float) -> None:
        self.draw(fraction, f" {100 * min(max(fraction, 0.0), 1.0):3.0f}%  {stage}")


def progress_wanted(args) -> bool:
    """A progress line only on a terminal, and not with ``--no-progress`` or ``--quiet``."""
    if getattr(args, "no_progress", False) or getattr(args, "quiet", False):
        return False
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False
