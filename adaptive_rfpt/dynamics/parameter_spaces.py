"""Parameter spaces: a parameter vector Θ and its regressors (docs/method.md §4).

A space gives ``names``, ``dim``, the regressor ``Z(q, dq, ddq)`` with
``Z Θ = H ddq + C dq + g`` and the Slotine-Li regressor
``Y(q, dq, v, dv)`` with ``Y Θ = H dv + C(q, dq) v + g``, both (n, dim), the
inertia basis ``B(q)`` (n, n, dim) with ``H(q) = B(q) @ Θ``, each also as a
preallocating ``*_into`` method, and :meth:`ParameterSpace.parameters_of`,
the Θ of a physical model.

The spaces over a Pinocchio model describe their columns by a
:class:`~.column_maps.ColumnMap` (:meth:`ParameterSpace.column_map`) of raw
Pinocchio regressor columns; their regressors are assembled from
:class:`~.regressor_terms.RegressorTerms` blocks. A space without a map (the
closed-form paper space) implements ``regressor`` and
``slotine_li_regressor`` itself and its terms wrap them.
"""

from __future__ import annotations

from abc import ABC

import numpy as np

from ..kernels import as_array
from ..robots.cart_beam_hamper import JOINT_NAMES as CART_BEAM_HAMPER_JOINTS
from .closed_form import PAPER_PARAMETER_NAMES, CartBeamHamperDynamics
from .column_maps import (
    ColumnMap,
    assemble_inertia_basis,
    assemble_regressor,
    assemble_slotine_li,
    polarization_velocities,
)
from .interface import Dynamics
from .regressor_terms import DirectTerms, PinocchioTerms, RegressorTerms
from .rigid_body import RigidBodyDynamics

#: Number of random states and relative pivot tolerance of the base space
#: (docs/method.md §4: cart-beam-hamper base dimension 7 / 11 with these values).
BASE_SAMPLES = 300
BASE_TOLERANCE = 1e-9
#: Random states of the least-squares fit in :meth:`ParameterSpace.parameters_of`.
FIT_SAMPLES = 60


def position_limits(dynamics: Dynamics) -> tuple[np.ndarray, np.ndarray]:
    """Joint position range used for sampling states: the model's limits,
    clipped to [-π, π] (also where a limit is missing or infinite)."""
    if hasattr(dynamics, "position_limits"):
        lower, upper = dynamics.position_limits()
    elif isinstance(dynamics, RigidBodyDynamics):
        lower, upper = dynamics.robot.lower_limits, dynamics.robot.upper_limits
    else:
        lower, upper = np.full(dynamics.n, -np.pi), np.full(dynamics.n, np.pi)
    lower = np.where(np.isfinite(lower), np.maximum(lower, -np.pi), -np.pi)
    upper = np.where(np.isfinite(upper), np.minimum(upper, np.pi), np.pi)
    bad = lower >= upper
    return np.where(bad, -np.pi, lower), np.where(bad, np.pi, upper)


def random_states(
    dynamics: Dynamics, count: int, seed: int = 0
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """``count`` seeded states ``(q, dq, ddq)``: q uniform in the limits,
    dq and ddq standard normal."""
    rng = np.random.default_rng(seed)
    lower, upper = position_limits(dynamics)
    n = dynamics.n
    return [
        (rng.uniform(lower, upper), rng.standard_normal(n), rng.standard_normal(n))
        for _ in range(count)
    ]


class ParameterSpace(ABC):
    """A parameter vector Θ of ``dynamics`` (whose kinematics the regressors use)."""

    names: list[str]
    dynamics: Dynamics

    @property
    def dim(self) -> int:
        """Number of parameters."""
        return len(self.names)

    # -- how the regressors are computed ---------------------------------------------
    def column_map(self) -> ColumnMap | None:
        """The space's columns as a map of raw Pinocchio regressor columns, or None
        (a space with its own closed-form regressors)."""
        return None

    def regressor_terms(self) -> RegressorTerms:
        """A new set of raw blocks for this space's regressors (owned by the caller:
        a compiled cycle fills and assembles them itself)."""
        cmap = self.column_map()
        if cmap is None:
            return DirectTerms(self)
        return PinocchioTerms(self.dynamics.model, cmap)

    def _own_terms(self) -> RegressorTerms:
        """The blocks of this space's own ``*_into`` methods (built once)."""
        terms = self.__dict__.get("_terms")
        if terms is None:
            terms = self.__dict__["_terms"] = self.regressor_terms()
        return terms

    @property
    def _has_column_map(self) -> bool:
        return not isinstance(self._own_terms(), DirectTerms)

    # -- the regressors --------------------------------------------------------------
    def regressor(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """``Z(q, dq, ddq)``, shape (n, dim)."""
        out = np.empty((self.dynamics.n, self.dim))
        self.regressor_into(q, dq, ddq, out)
        return out

    def slotine_li_regressor(
        self, q: np.ndarray, dq: np.ndarray, v: np.ndarray, dv: np.ndarray
    ) -> np.ndarray:
        """``Y(q, dq, v, dv)``, shape (n, dim)."""
        out = np.empty((self.dynamics.n, self.dim))
        self.slotine_li_regressor_into(q, dq, v, dv, out)
        return out

    def regressor_into(self, q, dq, ddq, out: np.ndarray) -> None:
        """:meth:`regressor` into ``out`` (n, dim)."""
        t = self._own_terms()
        t.response_blocks(q, dq, ddq)
        assemble_regressor(t.column_map.nonzeros, t.extras, t.PT, t.GT, as_array(dq),
                           as_array(ddq), out)

    def slotine_li_regressor_into(self, q, dq, v, dv, out: np.ndarray) -> None:
        """:meth:`slotine_li_regressor` into ``out`` (n, dim)."""
        t = self._own_terms()
        dq, v = as_array(dq), as_array(v)
        polarization_velocities(dq, v, t.plus, t.minus)
        t.slotine_li_blocks(q, dq, v, dv, t.plus, t.minus)
        assemble_slotine_li(t.column_map.nonzeros, t.extras, t.PT, t.MT, t.GT, dq, v,
                            as_array(dv), out)

    def inertia_basis(self, q: np.ndarray) -> np.ndarray:
        """``B(q)`` of shape (n, n, dim) with ``H(q) = B(q) @ Θ`` (the model's inertia
        matrix is linear in Θ: ``B[:, j] = Z(q, 0, e_j) − Z(q, 0, 0)``)."""
        n = self.dynamics.n
        out = np.empty((n, n, self.dim))
        self.inertia_basis_into(q, out)
        return out

    def inertia_basis_into(self, q, out: np.ndarray) -> None:
        """:meth:`inertia_basis` into ``out`` (n, n, dim)."""
        t = self._own_terms()
        t.inertia_blocks(q, t.inertia_rawT)
        assemble_inertia_basis(t.column_map.nonzeros, t.extras, t.inertia_rawT, t.GT_zero, out)

    def true_parameters(self) -> np.ndarray:
        """Θ of the space's own dynamics, shape (dim,)."""
        return self.parameters_of(self.dynamics)

    def parameters_of(self, model: Dynamics) -> np.ndarray:
        """Θ of ``model`` in this space, shape (dim,).

        The least-squares fit of ``Z Θ`` to the model's inverse dynamics over
        :data:`FIT_SAMPLES` seeded random states (minimum-norm where Θ is not
        identifiable); exact when the model fits the space.
        """
        _check_same_joints(self.dynamics, model)
        rows, rhs = [], []
        for q, dq, ddq in random_states(self.dynamics, FIT_SAMPLES, seed=12345):
            rows.append(self.regressor(q, dq, ddq))
            rhs.append(model.inverse_dynamics(q, dq, ddq))
        A, b = np.vstack(rows), np.concatenate(rhs)
        scale = np.linalg.norm(A, axis=0)
        scale[scale == 0.0] = 1.0
        theta, *_ = np.linalg.lstsq(A / scale, b, rcond=None)
        return theta / scale

    def fit_residual(self, model: Dynamics, theta: np.ndarray) -> float:
        """Relative RMS residual of ``Z Θ`` against the model's torques on fresh states."""
        err, ref = [], []
        for q, dq, ddq in random_states(self.dynamics, FIT_SAMPLES, seed=54321):
            tau = model.inverse_dynamics(q, dq, ddq)
            err.append(self.regressor(q, dq, ddq) @ theta - tau)
            ref.append(tau)
        return float(np.linalg.norm(np.concatenate(err)) / np.linalg.norm(np.concatenate(ref)))

    def __repr__(self) -> str:
        return f"{type(self).__name__}(dim={self.dim})"


def _check_same_joints(own: Dynamics, model: Dynamics) -> None:
    if own.n != model.n:
        raise ValueError(
            f"the model has {model.n} joints but the parameter space's robot has {own.n}"
        )


def _same_kinematics(a: RigidBodyDynamics, b: Dynamics) -> bool:
    if not isinstance(b, RigidBodyDynamics) or a.model.njoints != b.model.njoints:
        return False
    for i in range(1, a.model.njoints):
        if a.model.joints[i].shortname() != b.model.joints[i].shortname():
            return False
        if not a.model.jointPlacements[i].isApprox(b.model.jointPlacements[i], 1e-12):
            return False
    return True


class FullSpace(ParameterSpace):
    """Pinocchio's 10 parameters per joint ``[m, m c, I]`` (inertia about the joint frame)."""

    def __init__(self, dynamics: RigidBodyDynamics):
        self.dynamics = dynamics
        self.names = dynamics.inertial_parameter_names()

    def column_map(self) -> ColumnMap:
        """The identity on the R-block."""
        p = len(self.names)
        return ColumnMap(np.eye(p), n=self.dynamics.n, r_width=p)

    def parameters_of(self, model: Dynamics) -> np.ndarray:
        """The model's own inertias when its kinematics and gravity match; otherwise the fit."""
        if _same_kinematics(self.dynamics, model) and np.allclose(
            model.gravity_vector, self.dynamics.gravity_vector, rtol=0, atol=1e-12
        ):
            return model.inertial_parameters()
        return super().parameters_of(model)


class SplitGravitySpace(ParameterSpace):
    """Inertial parameters plus a second copy for gravity (2 × 10 per joint).

    ``Z = [R(q, dq, ddq) - R(q, 0, 0),  R(q, 0, 0)]``, so the model's gravity
    can be wrong independently of its inertias (docs/method.md §4); the first
    block is the gravity-free model's ``R0(q, dq, ddq)``.
    """

    def __init__(self, dynamics: RigidBodyDynamics):
        self.dynamics = dynamics
        names = dynamics.inertial_parameter_names()
        self.names = names + [f"{name}@gravity" for name in names]

    def column_map(self) -> ColumnMap:
        """The identity on ``[R-block (gravity-free) | G-block]``."""
        p = len(self.names) // 2
        return ColumnMap(np.eye(2 * p), n=self.dynamics.n, r_width=p, g_width=p)

    def parameters_of(self, model: Dynamics) -> np.ndarray:
        """``[φ, (g_model / g) φ]`` when the kinematics match and gravity is parallel."""
        if _same_kinematics(self.dynamics, model):
            g_own, g_model = self.dynamics.gravity_vector, model.gravity_vector
            ratio = float(g_model @ g_own) / float(g_own @ g_own) if g_own.any() else 0.0
            if np.allclose(g_model, ratio * g_own, rtol=0, atol=1e-12):
                phi = model.inertial_parameters()
                return np.concatenate([phi, ratio * phi])
        return super().parameters_of(model)


class BaseSpace(ParameterSpace):
    """The identifiable combinations of a parent space (docs/method.md §4).

    QR with column pivoting of the parent regressor stacked over ``samples``
    seeded random states; columns whose pivot is below ``tolerance`` times the
    largest are dependent. ``Θ_base = K Θ_parent`` and
    ``Z_base = Z_parent[:, independent]``.
    """

    def __init__(
        self,
        parent: ParameterSpace,
        samples: int = BASE_SAMPLES,
        tolerance: float = BASE_TOLERANCE,
        seed: int = 0,
    ):
        self.parent = parent
        self.dynamics = parent.dynamics
        self.samples, self.tolerance, self.seed = samples, tolerance, seed
        W = np.vstack(
            [
                parent.regressor(q, dq, ddq)
                for q, dq, ddq in random_states(self.dynamics, samples, seed)
            ]
        )
        self.independent = pivoted_independent_columns(W, tolerance)
        dependent = np.setdiff1d(np.arange(parent.dim), self.independent)
        # Z_dep = Z_indep @ beta exactly (over every state), hence the map K.
        beta, *_ = np.linalg.lstsq(W[:, self.independent], W[:, dependent], rcond=None)
        beta[np.abs(beta) < 1e-10 * max(1.0, np.abs(beta).max(initial=0.0))] = 0.0
        K = np.zeros((len(self.independent), parent.dim))
        K[np.arange(len(self.independent)), self.independent] = 1.0
        K[:, dependent] = beta
        self.K = K
        self.names = [_combination_name(K[i], parent.names) for i in range(K.shape[0])]

    def column_map(self) -> ColumnMap | None:
        """The parent's map restricted to the independent columns."""
        parent = self.parent.column_map()
        return None if parent is None else parent.select(self.independent)

    def regressor(self, q, dq, ddq):
        if self._has_column_map:
            return super().regressor(q, dq, ddq)
        return self.parent.regressor(q, dq, ddq)[:, self.independent]

    def slotine_li_regressor(self, q, dq, v, dv):
        if self._has_column_map:
            return super().slotine_li_regressor(q, dq, v, dv)
        return self.parent.slotine_li_regressor(q, dq, v, dv)[:, self.independent]

    def from_parent(self, theta_parent: np.ndarray) -> np.ndarray:
        """``K Θ_parent``, shape (dim,)."""
        return self.K @ theta_parent


def _combination_name(row: np.ndarray, names: list[str], most: int = 3) -> str:
    terms = [(names[j], row[j]) for j in np.flatnonzero(row)]
    text = " + ".join(name if c == 1.0 else f"{c:.4g}*{name}" for name, c in terms[:most])
    return text + (" + ..." if len(terms) > most else "")


def pivoted_independent_columns(W: np.ndarray, tolerance: float) -> np.ndarray:
    """Indices (sorted) of the columns QR with column pivoting keeps.

    Householder QR choosing, at each step, the remaining column of largest
    norm; it stops when that norm is below ``tolerance`` times the first pivot.
    """
    A = np.array(W, dtype=float)
    m, d = A.shape
    order = np.arange(d)
    norms = np.sum(A * A, axis=0)
    first = None
    rank = 0
    for k in range(min(m, d)):
        j = k + int(np.argmax(norms[k:]))
        A[:, [k, j]] = A[:, [j, k]]
        order[[k, j]] = order[[j, k]]
        norms[[k, j]] = norms[[j, k]]
        x = A[k:, k]
        alpha = np.linalg.norm(x)
        if first is None:
            first = alpha
        if alpha <= tolerance * first or alpha == 0.0:
            break
        u = x.copy()
        u[0] += np.copysign(alpha, x[0])
        u /= np.linalg.norm(u)
        A[k:, k:] -= 2.0 * np.outer(u, u @ A[k:, k:])
        # Recompute the trailing norms exactly (cheap at these sizes, and
        # immune to the cancellation of the downdating formula).
        norms[k + 1 :] = np.sum(A[k + 1 :, k + 1 :] ** 2, axis=0)
        rank += 1
    return np.sort(order[:rank])


class LinearSpace(ParameterSpace):
    """A structured space ``Θ_parent = T p``: ``Z = Z_parent T`` (docs/method.md §4)."""

    def __init__(self, parent: ParameterSpace, T: np.ndarray, names: list[str] | tuple[str, ...]):
        T = np.asarray(T, dtype=float)
        if T.shape != (parent.dim, len(names)):
            raise ValueError(
                f"T must have shape (parent dim {parent.dim}, {len(names)} names), got {T.shape}"
            )
        self.parent, self.T, self.names = parent, T, list(names)
        self.dynamics = parent.dynamics

    def column_map(self) -> ColumnMap | None:
        """The parent's map times ``T``."""
        parent = self.parent.column_map()
        return None if parent is None else parent.compose(self.T)

    def regressor(self, q, dq, ddq):
        if self._has_column_map:
            return super().regressor(q, dq, ddq)
        return self.parent.regressor(q, dq, ddq) @ self.T

    def slotine_li_regressor(self, q, dq, v, dv):
        if self._has_column_map:
            return super().slotine_li_regressor(q, dq, v, dv)
        return self.parent.slotine_li_regressor(q, dq, v, dv) @ self.T


def paper_space(dynamics: RigidBodyDynamics) -> LinearSpace:
    """The paper's Θ = [m L, m L² + θ, θ, M + m, m g L] over split gravity.

    Structural assumptions (docs/method.md §4): the cart carries the total
    translating mass Θ4; the massless beam carries the first moment Θ1 along
    its axis and the rotational inertia Θ2 - Θ3 about its pivot; the hamper's
    mass centre is on its axle and its inertia is Θ3; the gravity copy of the
    beam's first moment is Θ5 / |g|.
    """
    if list(dynamics.joint_names) != list(CART_BEAM_HAMPER_JOINTS):
        raise ValueError(
            f"the paper space needs the cart_beam_hamper joints {CART_BEAM_HAMPER_JOINTS}, "
            f"got {dynamics.joint_names}"
        )
    split = SplitGravitySpace(dynamics)
    index = {name: i for i, name in enumerate(split.names)}
    g = float(np.linalg.norm(dynamics.gravity_vector))
    if g == 0.0:
        raise ValueError("the paper space needs gravity (Θ5 = m g L)")
    T = np.zeros((split.dim, 5))
    T[index["beam.mcz"], 0] = 1.0
    T[index["beam.Iyy"], 1] = 1.0
    T[index["beam.Iyy"], 2] = -1.0
    T[index["hamper.Iyy"], 2] = 1.0
    T[index["cart.m"], 3] = 1.0
    T[index["beam.mcz@gravity"], 4] = 1.0 / g
    return LinearSpace(split, T, PAPER_PARAMETER_NAMES)


class ClosedFormPaperSpace(ParameterSpace):
    """The paper's Θ with the closed-form Z of :class:`CartBeamHamperDynamics`."""

    def __init__(self, dynamics: CartBeamHamperDynamics):
        self.dynamics = dynamics
        self.names = list(PAPER_PARAMETER_NAMES)

    def regressor(self, q, dq, ddq):
        return self.dynamics.paper_regressor(q, dq, ddq)

    def slotine_li_regressor(self, q, dq, v, dv):
        return self.dynamics.paper_slotine_li_regressor(q, dq, v, dv)


#: Names accepted by :func:`make_parameter_space`.
SPACE_NAMES = ("full", "split-gravity", "base", "base-split-gravity", "paper", "log-cholesky")


def make_parameter_space(name: str, dynamics: Dynamics) -> ParameterSpace:
    """A parameter space by name (see :data:`SPACE_NAMES`) over ``dynamics``."""
    if name == "paper":
        if isinstance(dynamics, CartBeamHamperDynamics):
            return ClosedFormPaperSpace(dynamics)
        return paper_space(dynamics)
    if not isinstance(dynamics, RigidBodyDynamics):
        raise ValueError(
            f"parameter space {name!r} needs a URDF model, not {type(dynamics).__name__}"
        )
    if name == "full":
        return FullSpace(dynamics)
    if name == "split-gravity":
        return SplitGravitySpace(dynamics)
    if name == "base":
        return BaseSpace(FullSpace(dynamics))
    if name == "base-split-gravity":
        return BaseSpace(SplitGravitySpace(dynamics))
    if name == "log-cholesky":  # docs/method.md §16
        from .physical_space import LogCholeskySpace

        return LogCholeskySpace(dynamics)
    raise ValueError(f"unknown parameter space {name!r}: choose one of {', '.join(SPACE_NAMES)}")
