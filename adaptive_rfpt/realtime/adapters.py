"""Real robots behind the :class:`~.interface.RobotInterface`: a UR through
``ur-rtde`` and a Franka through ``pylibfranka``.

Neither can be exercised without the robot (nor is either package a dependency):
each class imports its driver when it is made, and a missing driver raises
:class:`DriverUnavailableError` naming the package to install. Both robots
compensate gravity themselves (UR's ``direct_torque``, libfranka's torque
control), so the controller's torque, which contains its own gravity estimate,
is sent with ``gravity(q)`` subtracted (give the controller model's gravity,
e.g. ``RigidBodyDynamics(robot).gravity``; ``None`` sends the torque as it is).
The methods allocate (the drivers return Python lists); the controller's cycle
itself does not.
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Callable

import numpy as np


class DriverUnavailableError(ImportError):
    """A robot driver (an optional package) is not installed."""


def _driver(module: str, package: str, robot: str):
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise DriverUnavailableError(
            f"the {robot} adapter needs the package {package} ({exc}): pip install {package}"
        ) from None


class _GravityFree:
    """The torque sent: the controller's minus the model's gravity at the last read."""

    def __init__(self, n: int, gravity: Callable[[np.ndarray], np.ndarray] | None):
        self.gravity = gravity
        self.q = np.zeros(n)
        self.out = np.zeros(n)

    def __call__(self, tau: np.ndarray) -> np.ndarray:
        if self.gravity is None:
            return tau
        np.subtract(tau, self.gravity(self.q), out=self.out)
        return self.out


class URRobot:
    """A UR arm (e-Series, PolyScope >= 5.23 with direct torque control) through
    ``ur-rtde``'s ``RTDEControlInterface.directTorque`` and
    ``RTDEReceiveInterface`` at ``host``; ``joint_names`` in the model's order
    (the UR's own, base to wrist 3). The UR runs its torque interface at 500 Hz:
    run the loop at ``--rate 500``."""

    def __init__(self, host: str, joint_names: list[str], *,
                 gravity: Callable[[np.ndarray], np.ndarray] | None = None,
                 friction_compensation: bool = True):
        control = _driver("rtde_control", "ur-rtde", "UR")
        receive = _driver("rtde_receive", "ur-rtde", "UR")
        self.joint_names = list(joint_names)
        self._control = control.RTDEControlInterface(host)
        self._receive = receive.RTDEReceiveInterface(host)
        self._torque = _GravityFree(len(self.joint_names), gravity)
        self.friction_compensation = bool(friction_compensation)

    def start(self) -> None:
        pass  # the connection is made in __init__

    def read(self, q: np.ndarray, dq: np.ndarray) -> float:
        q[:] = self._receive.getActualQ()
        dq[:] = self._receive.getActualQd()
        self._torque.q[:] = q
        return float(self._receive.getTimestamp())

    def send(self, tau: np.ndarray) -> None:
        self._control.directTorque(self._torque(tau).tolist(), self.friction_compensation)

    def stop(self) -> None:
        self._control.stopScript()


class FrankaRobot:
    """A Franka arm through ``pylibfranka``'s torque control at ``host``;
    ``joint_names`` in the model's order (panda_joint1 ... 7). ``readOnce``
    blocks until the robot's next 1 kHz state: the robot sets the pace, so run
    the loop at 1000 Hz."""

    def __init__(self, host: str, joint_names: list[str], *,
                 gravity: Callable[[np.ndarray], np.ndarray] | None = None):
        self._franka = _driver("pylibfranka", "pylibfranka", "Franka")
        self.joint_names = list(joint_names)
        self._robot = self._franka.Robot(host)
        self._control = None
        self._torque = _GravityFree(len(self.joint_names), gravity)

    def start(self) -> None:
        self._control = self._robot.start_torque_control()

    def read(self, q: np.ndarray, dq: np.ndarray) -> float:
        state, _ = self._control.readOnce()
        q[:] = state.q
        dq[:] = state.dq
        self._torque.q[:] = q
        return time.perf_counter()  # when the state arrived

    def send(self, tau: np.ndarray) -> None:
        self._control.writeOnce(self._franka.Torques(self._torque(tau).tolist()))

    def stop(self) -> None:
        if self._control is not None:
            self._robot.stop()
            self._control = None


__all__ = ["DriverUnavailableError", "FrankaRobot", "URRobot"]
