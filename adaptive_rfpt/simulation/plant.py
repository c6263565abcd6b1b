"""The simulated plant: true dynamics plus disturbances (SPEC section 5)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..disturbances import ExternalForce


class Plant:
    """``ddq = H⁻¹(q)(Q − C dq − g − F_friction + Q_ext(t))`` on the true model.

    ``dynamics``: any :class:`~adaptive_rfpt.dynamics.Dynamics` (Pinocchio's ABA
    for a URDF); ``friction``: models with ``evaluate(dq, z)`` and
    ``state_size``; ``external_force``: time [s] -> generalized force (n,).
    The friction states ``z`` are the plant's own. ``torque_limit`` (n,)
    [N m or N]: the actuators' effort limits (``inf`` where a joint has
    none; None: no saturation); the simulation loop clips the controller's
    torque to ``[-limit, limit]`` before the plant gets it
    (:func:`effort_limits` reads them from a URDF).
    """

    def __init__(
        self, dynamics, friction: Sequence = (), external_force: ExternalForce | None = None,
        torque_limit=None,
    ):
        self.dynamics = dynamics
        self.friction = list(friction)
        self.external_force = external_force
        self.n = dynamics.n
        if torque_limit is not None:
            torque_limit = np.array(torque_limit, dtype=float).reshape(-1)
            if torque_limit.shape != (self.n,) or np.any(np.isnan(torque_limit)) or np.any(
                torque_limit <= 0.0
            ):
                raise ValueError(
                    f"torque_limit must hold {self.n} positive limits (inf: none), got "
                    f"{torque_limit.tolist()}"
                )
        self.torque_limit = torque_limit
        sizes = [int(f.state_size) for f in self.friction]
        self._slices = []
        start = 0
        for size in sizes:
            self._slices.append(slice(start, start + size))
            start += size
        self.state_size = start

    def initial_state(self) -> np.ndarray:
        """Friction states at rest (``z_0 = 0``), shape (state_size,)."""
        return np.zeros(self.state_size)

    def friction_force(self, dq: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Total friction (n,) and ``dz`` (state_size,)."""
        force = np.zeros(self.n)
        dz = np.empty(self.state_size)
        for model, sl in zip(self.friction, self._slices, strict=True):
            f, d = model.evaluate(dq, z[sl])
            force += f
            dz[sl] = d
        return force, dz

    def acceleration(
        self, t: float, q: np.ndarray, dq: np.ndarray, z: np.ndarray, tau: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(ddq, friction force, dz)`` of the plant at this state under ``tau``."""
        if self.friction:
            force, dz = self.friction_force(dq, z)
            applied = tau - force
        else:
            force, dz = np.zeros(self.n), np.zeros(0)
            applied = tau
        if self.external_force is not None:
            applied = applied + np.asarray(self.external_force(t), dtype=float)
        return self.dynamics.forward_dynamics(q, dq, applied), force, dz


def effort_limits(robot) -> np.ndarray | None:
    """The URDF's effort limits of ``robot`` [N m or N], shape (n,): ``inf`` for
    joints whose limit is unset, zero or not finite; None if no joint has one."""
    limits = np.array(robot.effort_limits, dtype=float)
    limits = np.where(np.isfinite(limits) & (limits > 0.0), limits, np.inf)
    return None if np.all(np.isinf(limits)) else limits
