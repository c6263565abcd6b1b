"""Scheduling the paced loop for latency, where the operating system allows it.

:class:`Scheduling` holds the settings: a real-time priority (``SCHED_FIFO``,
``os.sched_setscheduler``: the loop's thread preempts every normal process),
a CPU (``os.sched_setaffinity``: the loop stays on one core, its caches warm)
and locked memory (``mlockall(MCL_CURRENT | MCL_FUTURE)`` through ``ctypes``:
no page of the process is paged out or first touched inside a cycle; by
default on when a priority is set). :meth:`Scheduling.apply` applies them and
returns what it applied and how to undo it; the loop applies them around its
paced cycles only. A refused priority or CPU is a :class:`SchedulingError`
naming the permission and the fix; refused memory locking is reported in what
was applied (the run goes on).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass

from ..errors import InputError

#: ``mlockall`` flags (Linux): the pages mapped now, and every page mapped later.
MCL_CURRENT, MCL_FUTURE = 1, 2


class SchedulingError(InputError):
    """A scheduling setting that is invalid or that the operating system refused."""


def _fix_for_priority(priority: int) -> str:
    python = os.path.realpath(sys.executable)
    return (f"a real-time policy needs root, the CAP_SYS_NICE capability or an RLIMIT_RTPRIO "
            f"of at least {priority}: run as root, or 'sudo setcap cap_sys_nice+ep {python}', "
            f"or add '<user> - rtprio 99' to /etc/security/limits.conf and log in again; "
            f"or leave the priority out")


def _libc():
    return ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)


@dataclass(frozen=True)
class Scheduling:
    """``priority``: ``SCHED_FIFO`` priority (1-99; None: the normal policy);
    ``cpu``: the CPU to run on (None: any); ``lock_memory``: ``mlockall``
    (None: when a priority is set)."""

    priority: int | None = None
    cpu: int | None = None
    lock_memory: bool | None = None

    def __post_init__(self):
        if self.priority is not None:
            if isinstance(self.priority, bool) or not isinstance(self.priority, int):
                raise SchedulingError(f"priority must be a whole number, got {self.priority!r}")
            if not hasattr(os, "sched_setscheduler"):
                raise SchedulingError("a real-time priority needs Linux (os.sched_setscheduler): "
                                      "leave the priority out")
            low, high = (os.sched_get_priority_min(os.SCHED_FIFO),
                         os.sched_get_priority_max(os.SCHED_FIFO))
            if not low <= self.priority <= high:
                raise SchedulingError(f"priority must be a SCHED_FIFO priority from {low} to "
                                      f"{high}, got {self.priority}")
        if self.cpu is not None:
            if not hasattr(os, "sched_setaffinity"):
                raise SchedulingError("choosing a CPU needs Linux (os.sched_setaffinity): "
                                      "leave the CPU out")
            allowed = sorted(os.sched_getaffinity(0))
            if self.cpu not in allowed:
                raise SchedulingError(f"cpu {self.cpu!r} is not one this process may run on: "
                                      f"choose one of {allowed}")

    @property
    def locks_memory(self) -> bool:
        """Whether :meth:`apply` locks the memory."""
        return self.priority is not None if self.lock_memory is None else bool(self.lock_memory)

    @property
    def requested(self) -> bool:
        """Whether anything is to be applied."""
        return self.priority is not None or self.cpu is not None or self.locks_memory

    def check(self) -> None:
        """Apply the priority and the CPU and undo them at once: a
        :class:`SchedulingError` now, before anything starts, if the operating
        system refuses them (memory locking is left to :meth:`apply`)."""
        _, undo = Scheduling(self.priority, self.cpu, lock_memory=False).apply()
        undo()

    def apply(self) -> tuple[dict, Callable[[], None]]:
        """Apply the settings to the calling thread (memory: to the process).
        Returns what was applied (JSON-able: ``policy``, ``priority``, ``cpus``,
        ``memory_locked`` and, if locking was refused, ``memory_lock_error``)
        and a function that restores the state before."""
        undo: list[Callable[[], None]] = []

        def restore() -> None:
            while undo:
                undo.pop()()

        applied: dict = {"policy": "SCHED_OTHER", "priority": None, "cpus": None,
                         "memory_locked": False}
        try:
            if hasattr(os, "sched_getaffinity"):
                before = os.sched_getaffinity(0)
                applied["cpus"] = sorted(before)
                if self.cpu is not None:
                    self._set_affinity({self.cpu})
                    undo.append(lambda: os.sched_setaffinity(0, before))
                    applied["cpus"] = [self.cpu]
            if self.locks_memory:
                error = self._lock_memory()
                if error is None:
                    undo.append(lambda: _libc().munlockall())
                    applied["memory_locked"] = True
                else:
                    applied["memory_lock_error"] = error
            if self.priority is not None:
                policy, param = os.sched_getscheduler(0), os.sched_getparam(0)
                try:
                    os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(self.priority))
                except OSError as exc:
                    raise SchedulingError(f"SCHED_FIFO priority {self.priority} was refused "
                                          f"({exc.strerror}): {_fix_for_priority(self.priority)}"
                                          ) from None
                undo.append(lambda: os.sched_setscheduler(0, policy, param))
                applied.update(policy="SCHED_FIFO", priority=self.priority)
        except BaseException:
            restore()
            raise
        return applied, restore

    def _set_affinity(self, cpus: set[int]) -> None:
        try:
            os.sched_setaffinity(0, cpus)
        except OSError as exc:
            raise SchedulingError(f"running on cpu {self.cpu} was refused ({exc.strerror}): "
                                  f"choose one of {sorted(os.sched_getaffinity(0))}") from None

    @staticmethod
    def _lock_memory() -> str | None:
        """``mlockall(MCL_CURRENT | MCL_FUTURE)``; the reason it was refused, or None."""
        if not sys.platform.startswith("linux"):
            return "memory locking is implemented for Linux only"
        try:
            libc = _libc()
            if libc.mlockall(MCL_CURRENT | MCL_FUTURE) == 0:
                return None
            errno = ctypes.get_errno()
        except (OSError, AttributeError) as exc:
            return f"mlockall is not available ({exc})"
        return (f"mlockall refused ({os.strerror(errno)}): it needs root, CAP_IPC_LOCK or an "
                f"RLIMIT_MEMLOCK as large as the process ('ulimit -l unlimited', or 'memlock' "
                f"in /etc/security/limits.conf)")


__all__ = ["MCL_CURRENT", "MCL_FUTURE", "Scheduling", "SchedulingError"]
