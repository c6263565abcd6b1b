"""What a run will need before anything is allocated: cycles, log rows, memory.

Layer 0 (imports only :mod:`adaptive_rfpt.errors`). :func:`run_budget` counts, from the
duration, the step, the log interval and the robot's size, the control
cycles, the logged rows and the bytes of the log; :func:`check_run_budget`
refuses a run beyond the limits with :class:`RunBudgetError`, whose message
gives the number, the limit and the fix, and whose ``setting`` names the
setting to change (``duration`` or ``log_every``: a scenario reports the error
at that key).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

from .errors import InputError

__all__ = ["MAX_CYCLES", "RunBudget", "RunBudgetError", "check_run_budget", "memory_limit",
           "run_budget"]

#: Most control cycles of one run (10^9: hours of wall time even compiled).
MAX_CYCLES = 10**9
#: Logged per-joint arrays of a result (simulation.result.JOINT_ARRAYS), plus t.
JOINT_ARRAYS = 12
#: Bytes of one logged number (float64).
BYTES = 8


class RunBudgetError(InputError):
    """A run would need more cycles, rows or memory than the limit; ``quantity``
    names what (``cycles``, ``rows``, ``memory``), ``setting`` the setting to
    change (``duration``, ``log_every``)."""

    def __init__(self, message: str, quantity: str, setting: str):
        super().__init__(message)
        self.quantity = quantity
        self.setting = setting


@dataclass(frozen=True)
class RunBudget:
    """The size of a run: ``cycles`` (float: may be astronomically large),
    ``rows`` logged and ``memory`` [bytes] of the log (NaN when the robot's
    size is not known yet)."""

    cycles: float
    rows: float
    memory: float


def memory_limit() -> int:
    """Bytes a run's log may take: half of this machine's memory (8 GiB if unknown)."""
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):
        total = 16 * 2**30
    return int(total // 2)


def run_budget(duration: float, dt: float, log_every: int = 1, n_joints: int | None = None,
               n_parameters: int | None = None) -> RunBudget:
    """The cycles (``round(duration / dt)``, as the loop counts them), the logged
    rows (one every ``log_every`` cycles, from cycle 0) and the log's bytes."""
    ratio = duration / dt if dt > 0 else math.inf
    cycles = float(round(ratio)) if math.isfinite(ratio) else math.inf
    rows = math.floor((cycles - 1) / log_every) + 1 if math.isfinite(cycles) and cycles > 0 \
        else (math.inf if cycles > 0 else 0.0)
    memory = math.nan
    if n_joints is not None and n_parameters is not None:
        memory = rows * (JOINT_ARRAYS * n_joints + n_parameters + 1) * BYTES
    return RunBudget(cycles, float(rows), memory)


def _bytes(x: float) -> str:
    if not math.isfinite(x):
        return "inf bytes"
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20)):
        if x >= size:
            return f"{x / size:.3g} {unit}"
    return f"{x:.0f} bytes"


def check_run_budget(duration: float, dt: float, log_every: int = 1,
                     n_joints: int | None = None, n_parameters: int | None = None, *,
                     max_cycles: int = MAX_CYCLES, max_memory: int | None = None) -> RunBudget:
    """The budget, or :class:`RunBudgetError` when the run has more than
    ``max_cycles`` cycles, fewer than two logged rows, or a log larger than
    ``max_memory`` bytes (default :func:`memory_limit`)."""
    budget = run_budget(duration, dt, log_every, n_joints, n_parameters)
    if not budget.cycles <= max_cycles:
        raise RunBudgetError(f"{budget.cycles:.3g} control cycles (duration {duration:g} s / "
                             f"dt {dt:g} s); the limit is {max_cycles:.3g}: shorten the duration "
                             "or raise dt", "cycles", "duration")
    if budget.cycles < 2:
        raise RunBudgetError(f"the run has {budget.cycles:.0f} control cycle (duration "
                             f"{duration:g} s / dt {dt:g} s); a result needs two logged rows: "
                             "make the duration at least twice dt", "rows", "duration")
    if budget.rows < 2:
        raise RunBudgetError(
            f"log_every = {log_every} leaves {budget.rows:.0f} logged row of the run's "
            f"{budget.cycles:.0f} control cycles; a result needs two rows: log_every must be "
            f"at most {max(int(budget.cycles) - 1, 1)}", "rows", "log_every")
    limit = memory_limit() if max_memory is None else max_memory
    if budget.memory > limit:
        raise RunBudgetError(f"{budget.rows:.3g} logged rows need {_bytes(budget.memory)} of "
                             f"memory; the limit is {_bytes(limit)}: raise log_every or "
                             "shorten the duration", "memory", "log_every")
    return budget
