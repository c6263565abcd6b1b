"""A robot's joint log as identification reads it (docs/method.md §17).

:class:`JointLog` holds the samples in the robot's joint order; ``dq`` and
``ddq`` are None where the log did not have them (the filter of
:mod:`.filtering` derives them). :class:`LogError` is the bad-input error of
every reader: its one-line message names the column, row or topic.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError


class LogError(InputError):
    """A log that cannot be identified from; the message names the column, row or topic."""


@dataclass
class JointLog:
    """Samples of a robot's joints: ``t`` (K,) [s]; ``q``, ``tau`` (K, n) [rad or m,
    N m or N]; ``dq``, ``ddq`` (K, n) or None (not in the log); ``joint_names`` in
    the model's order; ``ignored``: the log's columns (or fields) not used;
    ``source``: where it came from (for messages)."""

    t: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    joint_names: list[str]
    dq: np.ndarray | None = None
    ddq: np.ndarray | None = None
    ignored: list[str] = field(default_factory=list)
    source: str = "log"

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joint_names)

    def __len__(self) -> int:
        return len(self.t)

    def check(self) -> None:
        """Times strictly increasing and every value finite; :class:`LogError` names the
        first bad row (1-based data row, as a spreadsheet counts after the header)."""
        if len(self.t) == 0:
            raise LogError(f"{self.source}: no samples")
        arrays = {"t": self.t[:, None], "q": self.q, "tau": self.tau}
        if self.dq is not None:
            arrays["dq"] = self.dq
        if self.ddq is not None:
            arrays["ddq"] = self.ddq
        for what, values in arrays.items():
            bad = ~np.isfinite(values)
            if bad.any():
                row, col = np.argwhere(bad)[0]
                name = "t" if what == "t" else f"{self.joint_names[col]}.{what}"
                raise LogError(f"{self.source}: row {row + 1} has a non-finite value (NaN or "
                               f"inf) in column {name}: remove the row or fill it in")
        steps = np.diff(self.t)
        if steps.size and not np.all(steps > 0.0):
            row = int(np.flatnonzero(steps <= 0.0)[0]) + 1
            kind = "repeats" if steps[row - 1] == 0.0 else "goes back from"
            raise LogError(f"{self.source}: row {row + 1}: the time {kind} row {row}'s "
                           f"(t = {self.t[row]:.9g} s after {self.t[row - 1]:.9g} s): times "
                           "must strictly increase (sort the log and drop duplicate rows)")

    def slice(self, rows: slice | np.ndarray) -> JointLog:
        """The samples ``rows`` as a new log."""
        def part(x):
            return None if x is None else x[rows]

        return JointLog(self.t[rows], self.q[rows], self.tau[rows], list(self.joint_names),
                        part(self.dq), part(self.ddq), list(self.ignored), self.source)


__all__ = ["JointLog", "LogError"]
