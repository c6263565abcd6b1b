"""Pinocchio implementation of the dynamics interface, with its regressors.

This module (and :mod:`adaptive_rfpt.robots`) are the only places that call
Pinocchio's algorithms. A :class:`RigidBodyDynamics` owns one ``pinocchio.Data``
workspace per model, so it is not thread-safe: give each thread its own.
"""

from __future__ import annotations

from functools import partial

import numpy as np
import pinocchio as pin

from ..robots import Robot
from .interface import Dynamics, ForwardDynamicsPlan, SingularInertiaError

#: Names of Pinocchio's 10 dynamic parameters of one body, in its order.
INERTIAL_PARAMETER_NAMES = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")


class RigidBodyDynamics(Dynamics):
    """H, C, g, inverse/forward dynamics and regressors of a :class:`Robot`.

    ``regressor(q, dq, ddq)`` is Pinocchio's joint-torque regressor
    ``R`` with ``R φ = H ddq + C dq + g`` for the stacked body parameters
    ``φ`` (:meth:`inertial_parameters`, 10 per joint, inertia about the joint
    frame).
    """

    def __init__(self, robot: Robot):
        self.robot = robot
        self.model = robot.model
        self.data = self.model.createData()
        # A copy without gravity gives the velocity/acceleration part of the
        # regressor alone (used by the Slotine-Li and split-gravity regressors).
        self._model_no_gravity = self.model.copy()
        self._model_no_gravity.gravity.linear = np.zeros(3)
        self._data_no_gravity = self._model_no_gravity.createData()
        self.joint_names = robot.joint_names
        self._zero = np.zeros(self.model.nv)
        # One-entry memo of R(q, 0, 0): a control cycle needs it twice at the same q
        # (split-gravity Y and Z); keyed by the bytes of q, so it is exact.
        self._gravity_key: bytes | None = None
        self._gravity_value: np.ndarray | None = None

    @property
    def gravity_vector(self) -> np.ndarray:
        """The model's gravity [m/s^2], shape (3,)."""
        return np.array(self.model.gravity.linear)

    @property
    def rotor_armature(self) -> np.ndarray:
        """The model's ``armature`` [kg m² or kg], shape (n,) (``crba`` adds it to H)."""
        return np.array(self.model.armature, dtype=float).reshape(self.n)

    # -- the interface ---------------------------------------------------------
    def inertia(self, q: np.ndarray) -> np.ndarray:
        return pin.crba(self.model, self.data, q).copy()

    def coriolis(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        return pin.computeCoriolisMatrix(self.model, self.data, q, dq).copy()

    def gravity(self, q: np.ndarray) -> np.ndarray:
        return pin.computeGeneralizedGravity(self.model, self.data, q).copy()

    def inverse_dynamics(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        return pin.rnea(self.model, self.data, q, dq, ddq).copy()

    def forward_dynamics(self, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> np.ndarray:
        ddq = pin.aba(self.model, self.data, q, dq, tau)
        # ABA returns NaN silently on a singular inertia matrix.
        if not np.isfinite(ddq).all():
            raise SingularInertiaError(
                f"forward dynamics is not finite at q={np.asarray(q)}, dq={np.asarray(dq)}, "
                f"tau={np.asarray(tau)}: singular inertia matrix or non-finite input"
            )
        return ddq.copy()

    def forward_dynamics_plan(self, q: np.ndarray, dq: np.ndarray,
                              tau: np.ndarray) -> ForwardDynamicsPlan:
        """ABA bound to ``q, dq, tau`` on a ``pinocchio.Data`` of its own; ``ddq`` is
        that data's acceleration buffer (no copy, no finiteness check)."""
        data = self.model.createData()
        call = partial(pin.aba, self.model, data, q, dq, tau)
        return ForwardDynamicsPlan(call, data.ddq, self, q, dq, tau)

    def nonlinear_effects(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """``C(q, dq) dq + g(q)``, shape (n,)."""
        return pin.nonLinearEffects(self.model, self.data, q, dq).copy()

    # -- parameters and regressors ----------------------------------------------
    def inertial_parameters(self) -> np.ndarray:
        """Stacked body parameters φ, shape (10 n,) (see INERTIAL_PARAMETER_NAMES)."""
        return np.concatenate(
            [self.model.inertias[i].toDynamicParameters() for i in range(1, self.model.njoints)]
        )

    def inertial_parameter_names(self) -> list[str]:
        """Names ``<joint>.<parameter>`` of φ, length 10 n."""
        return [f"{j}.{p}" for j in self.joint_names for p in INERTIAL_PARAMETER_NAMES]

    def regressor(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """Joint-torque regressor ``R(q, dq, ddq)``, shape (n, 10 n)."""
        return self._regressor_view(q, dq, ddq).copy()

    def inertial_regressor(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """``R(q, dq, ddq) - R(q, 0, 0)``: the regressor without gravity, (n, 10 n)."""
        return self._inertial_regressor_view(q, dq, ddq).copy()

    def gravity_regressor(self, q: np.ndarray) -> np.ndarray:
        """``R(q, 0, 0)``, shape (n, 10 n)."""
        return self._gravity_regressor_memo(q).copy()

    # Pinocchio returns a (1, 10) regressor of a one-joint model as a vector:
    # these always give (n, 10 n).
    def _regressor_view(self, q, dq, ddq) -> np.ndarray:
        R = pin.computeJointTorqueRegressor(self.model, self.data, q, dq, ddq)
        return R.reshape(self.n, -1)

    def _inertial_regressor_view(self, q, dq, ddq) -> np.ndarray:
        R = pin.computeJointTorqueRegressor(
            self._model_no_gravity, self._data_no_gravity, q, dq, ddq
        )
        return R.reshape(self.n, -1)

    def _gravity_regressor_memo(self, q) -> np.ndarray:
        """``R(q, 0, 0)`` from the one-entry memo (do not modify the array)."""
        key = np.ascontiguousarray(q, dtype=float).tobytes()
        if key != self._gravity_key:
            self._gravity_value = pin.computeJointTorqueRegressor(
                self.model, self.data, q, self._zero, self._zero
            ).reshape(self.n, -1).copy()
            self._gravity_key = key
        return self._gravity_value

    def slotine_li_regressor(
        self, q: np.ndarray, dq: np.ndarray, v: np.ndarray, dv: np.ndarray
    ) -> np.ndarray:
        """``Y`` with ``Y φ = H(q) dv + C(q, dq) v + g(q)``, shape (n, 10 n).

        Not ``R(q, v, dv)``, which gives ``C(q, v) v``. The velocity term of
        ``R`` is a quadratic form ``N(x)`` whose polar bilinear form is
        ``C(q, x) y`` (Pinocchio's C is Christoffel-consistent, docs/method.md §3),
        so ``C(q, dq) v = N((dq + v)/2) - N((dq - v)/2)``: two regressor calls,
        the second on the gravity-free model.
        """
        return self._slotine_li(self.model, self.data, q, dq, v, dv)

    def inertial_slotine_li_regressor(
        self, q: np.ndarray, dq: np.ndarray, v: np.ndarray, dv: np.ndarray
    ) -> np.ndarray:
        """``Y - R(q, 0, 0)``: the Slotine-Li regressor without gravity, (n, 10 n)."""
        return self._slotine_li(self._model_no_gravity, self._data_no_gravity, q, dq, v, dv)

    def _slotine_li(self, model, data, q, dq, v, dv) -> np.ndarray:
        plus = pin.computeJointTorqueRegressor(model, data, q, 0.5 * (dq + v), dv)
        plus = plus.reshape(self.n, -1).copy()
        minus = pin.computeJointTorqueRegressor(
            self._model_no_gravity, self._data_no_gravity, q, 0.5 * (dq - v), self._zero
        )
        plus -= minus.reshape(self.n, -1)
        return plus


__all__ = ["INERTIAL_PARAMETER_NAMES", "RigidBodyDynamics", "SingularInertiaError"]
