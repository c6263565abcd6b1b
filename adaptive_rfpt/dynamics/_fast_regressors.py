"""Raw regressor calls for the compiled control cycle (issue 7).

:func:`regressor_plan` describes a parameter space's regressors as Pinocchio
calls plus a sparse column map ``M`` (parent width × dim):

- ``Y(q, dq, v, a) = [A1 − A2 (, G)] M`` with ``A1 = R'(q, ½(dq + v), a)``,
  ``A2 = R0(q, ½(dq − v), 0)``, ``G = R(q, 0, 0)`` (split gravity only);
- ``Z(q, dq, ddq) = [A0 (, G)] M`` with ``A0 = R'(q, dq, ddq)``;

``R'`` is ``R`` (full parent) or ``R0`` (split gravity). The arrays returned
are Pinocchio's own buffers (or this plan's), valid until the next call of
this plan: the caller consumes them at once. This module is the dynamics
layer's side of the fast loop: the simulation layer never calls Pinocchio.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .interface import SingularInertiaError
from .parameter_spaces import BaseSpace, FullSpace, LinearSpace, SplitGravitySpace
from .rigid_body import RigidBodyDynamics


class RegressorPlan:
    """The Pinocchio calls of one cycle's regressors and the column map (CSC arrays)."""

    def __init__(self, dynamics: RigidBodyDynamics, split: bool, M: np.ndarray):
        self.dynamics = dynamics
        self.split = split
        self.n = dynamics.n
        self.dim = M.shape[1]
        # The column map as CSC: column j takes rows[ptr[j]:ptr[j+1]] times vals.
        ptr, rows, vals = [0], [], []
        for j in range(M.shape[1]):
            nz = np.flatnonzero(M[:, j])
            rows.extend(int(i) for i in nz)
            vals.extend(float(M[i, j]) for i in nz)
            ptr.append(len(rows))
        self.col_ptr = np.array(ptr, dtype=np.int64)
        self.col_rows = np.array(rows, dtype=np.int64)
        self.col_vals = np.array(vals, dtype=float)
        self.block = 10 * self.n  # width of A0, A1, A2 and G
        d = dynamics
        self._model, self._data = (d._model_no_gravity, d._data_no_gravity) if split else (
            d.model, d.data)
        self._m0, self._d0 = d._model_no_gravity, d._data_no_gravity
        self._zero = np.zeros(self.n)
        self._a1 = np.empty((self.n, self.block))

    def slotine_li_parts(self, q, half_sum, a, half_diff):
        """``(A1, A2)``; with split gravity A1 is a copy (both use the same data)."""
        A1 = pin.computeJointTorqueRegressor(self._model, self._data, q, half_sum, a)
        if self.split:
            np.copyto(self._a1, A1)
            A1 = self._a1
        A2 = pin.computeJointTorqueRegressor(self._m0, self._d0, q, half_diff, self._zero)
        return A1, A2

    def gravity(self, q):
        """``G = R(q, 0, 0)`` (split gravity only)."""
        d = self.dynamics
        return pin.computeJointTorqueRegressor(d.model, d.data, q, self._zero, self._zero)

    def response(self, q, dq, ddq):
        """``A0 = R'(q, dq, ddq)``."""
        return pin.computeJointTorqueRegressor(self._model, self._data, q, dq, ddq)


def regressor_plan(space) -> RegressorPlan | None:
    """The plan of ``space``, or None when it has none (closed form, nested maps, ...)."""
    if type(space) in (FullSpace, SplitGravitySpace):
        parent, M = space, np.eye(space.dim)
    elif type(space) is BaseSpace and type(space.parent) in (FullSpace, SplitGravitySpace):
        parent = space.parent
        M = np.zeros((parent.dim, space.dim))
        M[np.asarray(space.independent), np.arange(space.dim)] = 1.0
    elif type(space) is LinearSpace and type(space.parent) in (FullSpace, SplitGravitySpace):
        parent, M = space.parent, np.asarray(space.T, dtype=float)
    else:
        return None
    if not isinstance(parent.dynamics, RigidBodyDynamics):
        return None
    return RegressorPlan(parent.dynamics, type(parent) is SplitGravitySpace, M)


class ForwardDynamicsPlan:
    """ABA of a plant's dynamics into Pinocchio's buffer (no copy), or the
    dynamics' own ``forward_dynamics`` for other engines."""

    def __init__(self, dynamics):
        self.dynamics = dynamics
        if type(dynamics) is RigidBodyDynamics and "forward_dynamics" not in dynamics.__dict__:
            model, data = dynamics.model, dynamics.data
            self.call = lambda q, dq, tau: pin.aba(model, data, q, dq, tau)
        else:
            self.call = dynamics.forward_dynamics

    def failed(self, q, dq, tau) -> SingularInertiaError:
        """The error the dynamics raise at a non-finite result (their own message)."""
        try:
            self.dynamics.forward_dynamics(q, dq, tau)
        except SingularInertiaError as exc:
            return exc
        return SingularInertiaError(f"forward dynamics is not finite at q={q}, dq={dq}")
