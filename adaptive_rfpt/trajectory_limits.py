"""A nominal motion that leaves the robot's joint limits, warned before a run starts.

Leaving the limits is allowed (the simulated plant has no joint stops) but
probably not meant: :class:`TrajectoryLimitWarning` says which joint, by how
much and when.
"""

from __future__ import annotations

import warnings

import numpy as np

__all__ = [
    "TrajectoryLimitWarning",
    "trajectory_limit_warnings",
    "warn_trajectory_limits",
]

#: Samples of the trajectory per simulated second for the limit check (at
#: least 1001, at most 20001 over the run).
SAMPLES_PER_SECOND = 200
#: Violations below this [rad or m] are rounding, not leaving the limits.
LIMIT_TOLERANCE = 1e-9


class TrajectoryLimitWarning(UserWarning):
    """The nominal motion leaves a joint's position limits."""


def trajectory_limit_warnings(trajectory, robot, duration: float) -> list[str]:
    """Messages for the joints whose nominal position ``qN(t)``, ``0 <= t <= duration``,
    leaves ``[lower, upper]`` of ``robot`` (joints whose limits are unset,
    ``lower >= upper`` or not finite, are skipped)."""
    lower = np.asarray(robot.lower_limits, dtype=float)
    upper = np.asarray(robot.upper_limits, dtype=float)
    limited = np.isfinite(lower) & np.isfinite(upper) & (lower < upper)
    if not limited.any() or not (np.isfinite(duration) and duration > 0):
        return []
    samples = int(min(max(duration * SAMPLES_PER_SECOND, 1000), 20000)) + 1
    times = np.linspace(0.0, duration, samples)
    q = np.array([np.asarray(trajectory(float(t))[0], dtype=float) for t in times])
    if q.ndim != 2 or q.shape[1] != lower.size:
        return []
    below = np.where(limited, lower - q, 0.0)
    above = np.where(limited, q - upper, 0.0)
    messages = []
    for j, name in enumerate(robot.joint_names):
        worst_below, worst_above = below[:, j].max(), above[:, j].max()
        if max(worst_below, worst_above) <= LIMIT_TOLERANCE:
            continue
        side = below if worst_below >= worst_above else above
        k = int(np.argmax(side[:, j]))
        outside = (below[:, j] > LIMIT_TOLERANCE) | (above[:, j] > LIMIT_TOLERANCE)
        first = float(times[int(np.argmax(outside))])
        messages.append(
            f"the trajectory leaves the limits of joint {name!r} [{lower[j]:.4g}, {upper[j]:.4g}]: "
            f"qN reaches {q[k, j]:.4g} at t = {times[k]:.3g} s (first outside at t = "
            f"{first:.3g} s); the plant has no joint stops, so the run goes on: shrink the "
            "trajectory's amplitudes or move its offsets if that is not meant"
        )
    return messages


def warn_trajectory_limits(trajectory, robot, duration: float) -> list[str]:
    """:func:`trajectory_limit_warnings`, each issued as a :class:`TrajectoryLimitWarning`."""
    messages = trajectory_limit_warnings(trajectory, robot, duration)
    for message in messages:
        warnings.warn(message, TrajectoryLimitWarning, stacklevel=3)
    return messages
