"""The simulated plant: true dynamics plus disturbances (docs/method.md §10)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..declarations import Component, Setting
from ..disturbances import ExternalForce, friction_forces, friction_table
from ..kernels import as_array, kernel

#: The plant's torque saturation (docs/method.md §10): whether the loop clips the
#: controller's torque to the URDF's effort limits.
SATURATION = Component(
    "saturation",
    settings=(
        Setting("saturation", np.int64, "auto", "clip the torque to the URDF's effort "
                "limits (auto: on, but for the bundled cart_beam_hamper, the paper's "
                "plant without limits)", choices=(True, False, "auto")),
    ),
    doc="Torque saturation at the actuators' effort limits.",
    section="§10",
)


@kernel
def saturate(limit, tau, out, saturated):
    """``out = min(max(τ, −limit), limit)`` per joint; ``saturated`` (n, int) counts the
    joints clipped. Returns whether any was."""
    hit = False
    for i in range(tau.shape[0]):
        x = tau[i]
        y = min(max(x, -limit[i]), limit[i])
        out[i] = y
        if y != x:
            saturated[i] += 1
            hit = True
    return hit


class Plant:
    """``ddq = H⁻¹(q)(Q − C dq − g − F_friction + Q_ext(t))`` on the true model.

    ``dynamics``: any :class:`~adaptive_rfpt.dynamics.Dynamics` (Pinocchio's ABA
    for a URDF); ``friction``: :class:`~adaptive_rfpt.disturbances.LuGreFriction`
    and :class:`~adaptive_rfpt.disturbances.ViscousCoulombFriction` models;
    ``external_force``: time [s] -> generalized force (n,). The friction states
    ``z`` are the plant's own. ``torque_limit`` (n,) [N m or N]: the
    actuators' effort limits (``inf`` where a joint has none; None: no
    saturation); the simulation loop clips the controller's torque to
    ``[-limit, limit]`` before the plant gets it (:func:`effort_limits` reads
    them from a URDF).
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
        self.state_size = sum(int(f.state_size) for f in self.friction)

    def initial_state(self) -> np.ndarray:
        """Friction states at rest (``z_0 = 0``), shape (state_size,)."""
        return np.zeros(self.state_size)

    def friction_table(self) -> np.ndarray:
        """The friction models as one :data:`~adaptive_rfpt.disturbances.FRICTION` table
        (checks their joints)."""
        return friction_table(self.friction, self.n)[0]

    def friction_force(self, dq: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Total friction (n,) and ``dz`` (state_size,)."""
        force, dz = np.empty(self.n), np.zeros(self.state_size)
        friction_forces(self.friction_table(), as_array(dq), as_array(z), force, dz)
        return force, dz

    def acceleration(
        self, t: float, q: np.ndarray, dq: np.ndarray, z: np.ndarray, tau: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(ddq, friction force, dz)`` of the plant at this state under ``tau``."""
        force, dz = self.friction_force(dq, z)
        applied = as_array(tau) - force
        if self.external_force is not None:
            applied = applied + np.asarray(self.external_force(t), dtype=float)
        return self.dynamics.forward_dynamics(q, dq, applied), force, dz


def effort_limits(robot) -> np.ndarray | None:
    """The URDF's effort limits of ``robot`` [N m or N], shape (n,): ``inf`` for
    joints whose limit is unset, zero or not finite; None if no joint has one."""
    limits = np.array(robot.effort_limits, dtype=float)
    limits = np.where(np.isfinite(limits) & (limits > 0.0), limits, np.inf)
    return None if np.all(np.isinf(limits)) else limits
