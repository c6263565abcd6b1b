"""What a paced control loop needs of a robot: read the state with its timestamp,
send a torque (:class:`RobotInterface`).

A simulated robot (:class:`~.mujoco_robot.MuJoCoRobot`) and a real one (the
adapters of :mod:`.adapters`) implement the same four methods, so the loop of
:mod:`.runner` drives either. Arrays are in the robot's joint order (the
controller's model order), float64, shape (n,).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class RobotInterface(Protocol):
    """A robot driven one control period at a time.

    ``joint_names``: the joints, in the order of every array. :meth:`read` and
    :meth:`send` are called once per cycle and must not allocate (they fill
    and read arrays the loop owns).
    """

    joint_names: list[str]

    def start(self) -> None:
        """Connect and get ready for the first :meth:`read` (the clock starts)."""

    def read(self, q: np.ndarray, dq: np.ndarray) -> float:
        """Fill ``q`` [rad or m] and ``dq`` [rad/s or m/s] (n,) with the latest
        measured state; returns the time [s] it was measured, on the robot's own
        monotonic clock (any origin)."""

    def send(self, tau: np.ndarray) -> None:
        """Apply the torque ``tau`` [N m or N] (n,) until the next :meth:`send`."""

    def stop(self) -> None:
        """End the control (a real robot brakes or holds); safe to call twice."""


__all__ = ["RobotInterface"]
