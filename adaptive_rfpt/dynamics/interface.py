"""The generic rigid-body dynamics interface every other layer consumes.

``H(q) ddq + C(q, dq) dq + g(q) = tau`` (docs/method.md §1), all arrays in
model joint order, SI units (N, N m, rad, m).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


class SingularInertiaError(FloatingPointError):
    """Forward dynamics met an inertia matrix that is not positive definite."""


@dataclass
class ForwardDynamicsPlan:
    """Forward dynamics bound to fixed input arrays, for a loop that calls it every cycle.

    ``call()`` computes ``ddq = H⁻¹(tau − C dq − g)`` for the current contents of
    the bound ``q, dq, tau`` into ``ddq`` (n,), which stays the same array. A
    Pinocchio plan does not check the result: a singular inertia matrix or a
    non-finite input gives a non-finite ``ddq`` (:meth:`failure` says why);
    other engines may raise :class:`SingularInertiaError` from ``call``.
    """

    call: Callable[[], object]
    ddq: np.ndarray
    dynamics: Dynamics
    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray

    def failure(self) -> SingularInertiaError:
        """The error of a non-finite ``ddq`` (the dynamics' own message)."""
        try:
            self.dynamics.forward_dynamics(self.q.copy(), self.dq.copy(), self.tau.copy())
        except SingularInertiaError as exc:
            return exc
        return SingularInertiaError(
            f"forward dynamics is not finite at q={self.q}, dq={self.dq}, tau={self.tau}"
        )


class Dynamics(ABC):
    """Inertia, Coriolis and gravity terms of a fixed-base robot with ``n`` joints."""

    #: Joint names in model order.
    joint_names: list[str]

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joint_names)

    @property
    def rotor_armature(self) -> np.ndarray:
        """Reflected rotor inertia per joint [kg m² or kg], shape (n,), part of
        ``inertia(q)``'s diagonal (docs/method.md §15); zero unless the model has it."""
        return np.zeros(self.n)

    @abstractmethod
    def inertia(self, q: np.ndarray) -> np.ndarray:
        """Inertia matrix ``H(q)``, shape (n, n), symmetric."""

    @abstractmethod
    def coriolis(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Christoffel Coriolis matrix ``C(q, dq)`` (paper eq. 2), shape (n, n)."""

    @abstractmethod
    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Generalized gravity ``g(q)``, shape (n,)."""

    def inverse_dynamics(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """``tau = H ddq + C dq + g``, shape (n,)."""
        return self.inertia(q) @ ddq + self.coriolis(q, dq) @ dq + self.gravity(q)

    def forward_dynamics(self, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """``ddq = H^-1 (tau - C dq - g)``, shape (n,).

        Raises :class:`SingularInertiaError` when ``H(q)`` is singular.
        """
        rhs = tau - self.coriolis(q, dq) @ dq - self.gravity(q)
        try:
            ddq = np.linalg.solve(self.inertia(q), rhs)
        except np.linalg.LinAlgError:
            raise SingularInertiaError(f"singular inertia matrix at q={q}") from None
        return ddq

    def forward_dynamics_plan(self, q: np.ndarray, dq: np.ndarray,
                              tau: np.ndarray) -> ForwardDynamicsPlan:
        """:meth:`forward_dynamics` bound to the arrays ``q, dq, tau`` (n,) (see
        :class:`ForwardDynamicsPlan`)."""
        ddq = np.zeros(self.n)

        def call():
            ddq[:] = self.forward_dynamics(q, dq, tau)

        return ForwardDynamicsPlan(call, ddq, self, q, dq, tau)
