"""Cycles on a fixed grid of wall-clock deadlines: sleep, then a short spin.

Cycle ``k`` is released at ``t0 + k T`` and its deadline is the next release,
``t0 + (k + 1) T`` (``T`` the period). :meth:`Pacer.wait` sleeps until ``spin``
seconds before the release (the operating system's sleep overshoots by tens of
microseconds) and spins on the clock for the rest. A cycle that ends late does
not move the grid: the next one is released at once, and later cycles catch up.
"""

from __future__ import annotations

import time
from collections.abc import Callable

#: Default spin [s] before each release (Linux sleeps overshoot by ~50-100 µs).
SPIN = 200e-6


class Pacer:
    """Releases of period ``period`` [s] on ``clock`` [s]; ``spin`` [s] of busy wait."""

    def __init__(self, period: float, *, spin: float = SPIN,
                 clock: Callable[[], float] = time.perf_counter,
                 sleep: Callable[[float], None] = time.sleep):
        if not period > 0.0:
            raise ValueError(f"period must be > 0 s, got {period!r}")
        if not spin >= 0.0:
            raise ValueError(f"spin must be >= 0 s, got {spin!r}")
        self.period, self.spin = float(period), float(spin)
        self.clock, self.sleep = clock, sleep
        self.t0 = float("nan")

    def start(self, t0: float | None = None) -> None:
        """Put release 0 at ``t0`` (default: now) [s]."""
        self.t0 = self.clock() if t0 is None else float(t0)

    def release(self, k: int) -> float:
        """The release time of cycle ``k`` [s]."""
        return self.t0 + k * self.period

    def deadline(self, k: int) -> float:
        """The time [s] by which cycle ``k`` must have sent its torque."""
        return self.t0 + (k + 1) * self.period

    def wait(self, k: int) -> float:
        """Return at the release of cycle ``k`` (at once when it is past); the time
        [s] it returned."""
        target = self.t0 + k * self.period
        clock = self.clock
        now = clock()
        if target - now > self.spin:
            self.sleep(target - now - self.spin)
            now = clock()
        while now < target:
            now = clock()
        return now


__all__ = ["SPIN", "Pacer"]
