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
    The friction states ``z`` are the plant's own.
    """

    def __init__(
        self, dynamics, friction: Sequence = (), external_force: ExternalForce | None = None
    ):
        self.dynamics = dynamics
        self.friction = list(friction)
        self.external_force = external_force
        self.n = dynamics.n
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
