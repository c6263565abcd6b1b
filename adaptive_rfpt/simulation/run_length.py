"""The rules that tie the loop's settings together, each written once.

Each rule is a function that returns the problem in words (None: none), so
that :func:`~.runner.simulate` and the plant events raise it naming their
argument and the scenario layer names the key path (``dt``, ``events[0].time``,
``sensor.faults[1].start``):

- :func:`step_problem`: the step ``dt`` is not longer than the ``duration``;
- :func:`run_cycles` and :func:`end_problem`: something planned for a cycle
  (a plant event, a sensor fault) happens before the run ends.

The settings themselves are declared in :mod:`.loop_settings`.
"""

from __future__ import annotations


def step_problem(dt: float, duration: float) -> str | None:
    """The problem of a step ``dt`` [s] longer than the run's ``duration`` [s] (None: none)."""
    if dt > duration:
        return f"{dt} s is longer than the duration {duration} s"
    return None


def run_cycles(duration: float, dt: float) -> int:
    """The control cycles of a run of ``duration`` [s] with step ``dt`` [s], as the loop
    counts them: ``round(duration / dt)``."""
    return int(round(duration / dt))


def end_problem(first_cycle: int, time: float, cycles: int, dt: float) -> str | None:
    """The problem of something planned from cycle ``first_cycle`` on (at ``time`` [s])
    that a run of ``cycles`` cycles of ``dt`` [s] ends before (None: it happens)."""
    if first_cycle >= cycles:
        return (f"{time:g} s is not before the end of the run ({cycles * dt:g} s): it would "
                "never happen")
    return None


__all__ = ["end_problem", "run_cycles", "step_problem"]
