"""The log of a run: one row every ``every`` cycles, written by the compiled cycle.

Row ``k`` holds the state at ``t_k`` (before that cycle's integration step)
and what cycle ``k`` computed from it (docs/method.md §12). The cycle writes
rows into a small chunk (:data:`JOINT_LOG` per joint, plus ``t`` and Θ^) with
:func:`log_row`; :meth:`CycleLog.flush` copies full chunks into the final
arrays, one contiguous (rows, n) array per name of ``JOINT_ARRAYS``. The
arrays are preallocated to exactly the rows asked for, zero-filled lazily by
the operating system, so a field that stays zero (the friction of a plant
without friction) costs no memory.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..kernels import kernel, record
from .result import JOINT_ARRAYS, SimulationResult

#: Rows of the chunk the cycle writes into before a flush.
CHUNK_ROWS = 1024
#: One logged row of one joint: the fields of ``JOINT_ARRAYS``.
JOINT_LOG = np.dtype([(name, np.float64) for name in JOINT_ARRAYS])
#: Settings and state of the log: a row every ``every`` cycles, ``countdown``
#: cycles to the next, ``row`` rows in the chunk.
LOG = np.dtype([("every", np.int64), ("countdown", np.int64), ("row", np.int64)])


@kernel
def log_row(log, t, q, dq, ddq, qN, dqN, ddqN, S, tau, ddq_des, a, friction, theta):
    """Write this cycle's row when one is due (``e = qN − q``); returns whether the
    chunk is full (flush it before the next row).

    ``log = (record, chunk, times, thetas)`` (:attr:`CycleLog.kernel_data`).
    """
    rec, chunk, times, thetas = log
    s = rec[0]
    if s["countdown"] > 0:
        s["countdown"] -= 1
        return False
    s["countdown"] = s["every"] - 1
    r = s["row"]
    row = chunk[r]
    times[r] = t
    for i in range(q.shape[0]):
        x = row[i]
        x["q"] = q[i]
        x["dq"] = dq[i]
        x["ddq"] = ddq[i]
        x["qN"] = qN[i]
        x["dqN"] = dqN[i]
        x["ddqN"] = ddqN[i]
        x["e"] = qN[i] - q[i]
        x["S"] = S[i]
        x["tau"] = tau[i]
        x["ddq_des"] = ddq_des[i]
        x["a"] = a[i]
        x["friction"] = friction[i]
    for k in range(theta.shape[0]):
        thetas[r, k] = theta[k]
    s["row"] = r + 1
    return r + 1 == chunk.shape[0]


class CycleLog:
    """Preallocated log rows for ``cycles`` cycles, one every ``every`` cycles, of a
    robot with ``n`` joints and ``p`` parameters; ``zero_fields``: names of
    ``JOINT_ARRAYS`` known to stay zero (not copied)."""

    def __init__(self, cycles: int, every: int, n: int, p: int, *, chunk: int = CHUNK_ROWS,
                 zero_fields=()):
        capacity = (cycles - 1) // every + 1 if cycles > 0 else 0
        self.every = every
        self.rows = 0
        self.t = np.zeros(capacity)
        self.joint = {name: np.zeros((capacity, n)) for name in JOINT_ARRAYS}
        self.theta_hat = np.zeros((capacity, p))
        self._copied = [name for name in JOINT_ARRAYS if name not in set(zero_fields)]
        size = max(1, min(chunk, capacity))
        self.record = record(LOG)
        self.record[0]["every"] = every
        self.chunk = np.zeros((size, n), dtype=JOINT_LOG)
        self.times = np.zeros(size)
        self.thetas = np.zeros((size, p))

    @property
    def capacity(self) -> int:
        """Rows preallocated."""
        return self.t.size

    @property
    def kernel_data(self) -> tuple:
        """``(record, chunk, times, thetas)``: what :func:`log_row` takes."""
        return (self.record, self.chunk, self.times, self.thetas)

    def flush(self) -> None:
        """Move the chunk's rows into the arrays."""
        s = self.record[0]
        count = int(s["row"])
        if count == 0:
            return
        r = self.rows
        if r + count > self.capacity:
            raise RuntimeError(f"log full: {self.capacity} rows preallocated, "
                               f"{r + count} written")
        self.t[r:r + count] = self.times[:count]
        for name in self._copied:
            self.joint[name][r:r + count] = self.chunk[name][:count]
        self.theta_hat[r:r + count] = self.thetas[:count]
        self.rows = r + count
        s["row"] = 0

    def result(self, **kwargs: Any) -> SimulationResult:
        """The rows written so far (flushed); a full log hands over its arrays
        without a copy."""
        self.flush()
        r = self.rows

        def rows(arr: np.ndarray) -> np.ndarray:
            return arr if r == len(arr) else arr[:r].copy()

        arrays = {name: rows(arr) for name, arr in self.joint.items()}
        return SimulationResult(t=rows(self.t), theta_hat=rows(self.theta_hat), **arrays, **kwargs)


__all__ = ["CHUNK_ROWS", "JOINT_LOG", "LOG", "CycleLog", "log_row"]
