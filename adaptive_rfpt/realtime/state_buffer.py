"""The loop's latest state for a viewer: ``t, q, qN`` in one preallocated float64
block, written by the cycle without allocation and read by another thread or
process at its own pace.

Layout (``2 + 2 n`` float64): ``[seq, t, q (n), qN (n)]``. ``seq`` counts the
writes twice: odd while a write is under way, even once it is complete, so a
reader that sees the same even ``seq`` before and after copying has one whole
state (a sequence lock; the writer never waits for the reader). The block is a
``multiprocessing`` shared array, so a viewer process can map it too. The
compiler may in principle reorder the stores of one write; a reader would then
show a state mixing two consecutive cycles (1 ms apart at 1 kHz), which a
viewer cannot tell from either.
"""

from __future__ import annotations

import multiprocessing

import numpy as np

from ..kernels import kernel

#: Entries before the state: the write count and the time.
HEADER = 2


@kernel
def publish_state(block, t, q, qN) -> None:
    """Write ``t`` [s], ``q`` (n,) and ``qN`` (n,) into ``block`` (2 + 2n,) under its
    sequence count."""
    n = q.shape[0]
    block[0] += 1.0  # odd: a write is under way
    block[1] = t
    for i in range(n):
        block[HEADER + i] = q[i]
        block[HEADER + n + i] = qN[i]
    block[0] += 1.0  # even: complete


class StateBuffer:
    """``n`` joints' latest ``t, q, qN`` in shared memory (see the module docs).

    ``shared``: the ``multiprocessing`` array (pass it to a process; rebuild with
    ``StateBuffer(n, shared)``); ``block``: the float64 view the loop writes
    with :func:`publish_state`.
    """

    def __init__(self, n: int, shared=None):
        self.n = int(n)
        size = HEADER + 2 * self.n
        self.shared = multiprocessing.RawArray("d", size) if shared is None else shared
        self.block = np.frombuffer(self.shared, dtype=np.float64, count=size)

    @property
    def writes(self) -> int:
        """Complete writes so far."""
        return int(self.block[0]) // 2

    def publish(self, t: float, q: np.ndarray, qN: np.ndarray) -> None:
        """Write one state (the cycle calls :func:`publish_state` directly)."""
        publish_state(self.block, float(t), q, qN)

    def snapshot(self, q: np.ndarray, qN: np.ndarray, tries: int = 100) -> tuple[int, float] | None:
        """Copy the latest complete state into ``q, qN`` (n,); returns ``(seq, t)``,
        or None before the first write (or when every try met a write under way)."""
        block, n = self.block, self.n
        for _ in range(tries):
            seq = block[0]
            if seq == 0.0:
                return None
            if seq % 2.0:
                continue
            t = float(block[1])
            q[:] = block[HEADER:HEADER + n]
            qN[:] = block[HEADER + n:HEADER + 2 * n]
            if block[0] == seq:
                return int(seq), t
        return None


__all__ = ["HEADER", "StateBuffer", "publish_state"]
