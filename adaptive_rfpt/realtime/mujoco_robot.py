"""A MuJoCo-simulated robot behind the :class:`~.interface.RobotInterface`, stepping
in wall-clock time at the controller's period.

The robot's URDF is compiled by :class:`~adaptive_rfpt.dynamics.mujoco_dynamics.MuJoCoDynamics`
(the same plant as ``plant_engine = "mujoco"``). A torque that is sent is held
for one control period: :meth:`MuJoCoRobot.send` integrates that period at once
(``substeps`` MuJoCo steps), in the time the loop would otherwise sleep, so the
state the next :meth:`~MuJoCoRobot.read` returns is the one at the next period's
start. A loop that falls behind the wall clock finds the robot moved on: a read
first integrates, with the torque held, every period that has elapsed since.
The simulation idealises one thing: the new torque acts from the start of its
period, not from the moment it was sent (a real robot holds the previous torque
during the loop's latency).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from ..dynamics.mujoco_dynamics import MuJoCoDynamics


class MuJoCoRobot:
    """``robot`` (a :class:`~adaptive_rfpt.robots.Robot`) simulated by MuJoCo with
    control period ``period`` [s] split into ``substeps`` integration steps, on
    ``clock`` (default ``time.perf_counter``) [s].

    State: ``periods`` (control periods integrated since :meth:`start`), the
    simulated ``time`` [s] and MuJoCo's ``data`` (of ``dynamics``, which steps it).
    """

    def __init__(self, robot, period: float, *, substeps: int = 10,
                 clock: Callable[[], float] = time.perf_counter):
        if not (period > 0.0 and np.isfinite(period)):
            raise ValueError(f"period must be a positive number of seconds, got {period!r}")
        if int(substeps) < 1:
            raise ValueError(f"substeps must be >= 1, got {substeps!r}")
        self.dynamics = dynamics = MuJoCoDynamics(robot)  # names the fix without mujoco
        self.joint_names = list(robot.joint_names)
        self.model, self.data = dynamics.mj_model, dynamics.data
        self.period = float(period)
        self.substeps = int(substeps)
        self.model.opt.timestep = self.period / self.substeps
        self.clock = clock
        dof = np.array([int(self.model.joint(name).dofadr[0]) for name in self.joint_names])
        self._dof = dof
        # Views when the joints are contiguous in MuJoCo (copies without allocation).
        contiguous = bool(np.array_equal(dof, np.arange(dof[0], dof[0] + dof.size)))
        part = slice(int(dof[0]), int(dof[0]) + dof.size) if contiguous else dof
        self._qpos, self._qvel = self.data.qpos[part], self.data.qvel[part]
        self._force = self.data.qfrc_applied[part]
        self._views = contiguous
        self.periods = 0
        self._t0 = float("nan")

    @property
    def time(self) -> float:
        """The simulated time since :meth:`start` [s]."""
        return self.periods * self.period

    def reset(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Put the robot at ``q, dq`` (n,) with no torque applied."""
        self.dynamics.place(q, dq)

    def start(self) -> None:
        self._t0 = self.clock()
        self.periods = 0

    def read(self, q: np.ndarray, dq: np.ndarray) -> float:
        due = int((self.clock() - self._t0) / self.period)
        while self.periods < due:  # the loop fell behind: the robot moved on
            self._advance()
        if self._views:
            np.copyto(q, self._qpos)
            np.copyto(dq, self._qvel)
        else:
            np.take(self.data.qpos, self._dof, out=q)
            np.take(self.data.qvel, self._dof, out=dq)
        return self._t0 + self.time

    def send(self, tau: np.ndarray) -> None:
        if self._views:
            np.copyto(self._force, tau)
        else:
            self.data.qfrc_applied[self._dof] = tau
        self._advance()

    def stop(self) -> None:
        self.data.qfrc_applied[:] = 0.0

    def _advance(self) -> None:
        """Integrate one control period with the torque held."""
        self.dynamics.advance(self.substeps)
        self.periods += 1


__all__ = ["MuJoCoRobot"]
