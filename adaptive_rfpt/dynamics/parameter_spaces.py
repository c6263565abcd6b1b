"""Parameter spaces: a parameter vector Θ and its regressors (docs/method.md §4).

A space gives ``names``, ``dim``, the regressor ``Z(q, dq, ddq)`` with
``Z Θ = H ddq + C dq + g`` and the Slotine-Li regressor
``Y(q, dq, v, dv)`` with ``Y Θ = H dv + C(q, dq) v + g``, both (n, dim), the
inertia basis ``B(q)`` (n, n, dim) with ``H(q) = B(q) @ Θ``, each also as a
preallocating ``*_into`` method, and :meth:`ParameterSpace.parameters_of`,
the Θ of a physical model. Any space can carry per-joint columns for rotor
armature, viscous and Coulomb friction and a torque offset
(:class:`AugmentedSpace`, :mod:`.joint_columns`, docs/method.md §15).

The spaces over a Pinocchio model describe their columns by a
:class:`~.column_maps.ColumnMap` (:meth:`ParameterSpace.column_map`) of raw
Pinocchio regressor columns; their regressors are assembled from
:class:`~.regressor_terms.RegressorTerms` blocks. A space without a map (the
closed-form paper space) implements ``regressor`` and
``slotine_li_regressor`` itself and its terms wrap them.
"""

from __future__ import annotations

from abc import ABC
from collections.abc import Mapping, Sequence

import numpy as np

from ..kernels import as_array
from ..robots.cart_beam_hamper import JOINT_NAMES as CART_BEAM_HAMPER_JOINTS
from .closed_form import PAPER_PARAMETER_NAMES, CartBeamHamperDynamics
from .column_maps import (
    ColumnMap,
    assemble_regressor,
    assemble_slotine_li,
    polarization_velocities,
)
from .inertia_basis import InertiaBasis
from .interface import Dynamics
from .joint_columns import SUFFIXES as JOINT_SUFFIX_OF_KIND
from .joint_columns import (
    JointColumnTerms,
    check_joint_values,
    joint_column_name,
)
from .joint_columns import joint_values as joint_values_of
from .regressor_terms import DirectTerms, PinocchioTerms, RegressorTerms
from .rigid_body import RigidBodyDynamics

#: Number of random states and relative pivot tolerance of the base space
#: (docs/method.md §4: cart-beam-hamper base dimension 7 / 11 with these values).
BASE_SAMPLES = 300
BASE_TOLERANCE = 1e-9
#: Robots with more joints than this get about :data:`BASE_ROWS` stacked rows
#: (``⌈BASE_ROWS / n⌉`` states, what 300 states give a 19-joint robot) and the
#: pivoting on the triangular factor of ``W`` (:func:`base_samples`); robots
#: up to this size keep 300 states and the pivoting on ``W`` itself.
LARGE_ROBOT_JOINTS = 19
BASE_ROWS = BASE_SAMPLES * LARGE_ROBOT_JOINTS
#: Random states of the least-squares fit in :meth:`ParameterSpace.parameters_of`.
FIT_SAMPLES = 60
#: Name suffixes of the joint columns (``elbow_joint.I_a``).
JOINT_SUFFIXES = frozenset(JOINT_SUFFIX_OF_KIND.values())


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
    #: ``(joint index, kind, scale)`` of the joint columns (docs/method.md §15) whose
    #: parameters are part of Θ or, in a base or linear space, of its parent.
    joint_columns: tuple[tuple[int, str, float], ...] = ()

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
            if type(self).regressor is ParameterSpace.regressor or (
                type(self).slotine_li_regressor is ParameterSpace.slotine_li_regressor
            ):
                raise TypeError(f"{type(self).__name__} has no column map, so it must "
                                "implement regressor() and slotine_li_regressor() itself")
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
        matrix is linear in Θ: ``B[:, j] = Z(q, 0, e_j) − Z(q, 0, 0)``), dense."""
        return self.inertia_basis_at(q).dense()

    def inertia_basis_at(self, q: np.ndarray) -> InertiaBasis:
        """The inertia basis at ``q`` in an :class:`~.inertia_basis.InertiaBasis` this
        space owns (valid until the next call)."""
        basis = self.__dict__.get("_inertia_basis")
        if basis is None:
            basis = self.__dict__["_inertia_basis"] = self.new_inertia_basis()
        self.inertia_basis_into(q, basis)
        return basis

    def new_inertia_basis(self) -> InertiaBasis:
        """An :class:`~.inertia_basis.InertiaBasis` for this space: ``B`` by its non-zero
        blocks (fill it with :meth:`inertia_basis_into`)."""
        return self._own_terms().new_inertia_basis()

    def inertia_basis_into(self, q, basis: InertiaBasis) -> None:
        """The inertia basis at ``q`` into ``basis`` (from :meth:`new_inertia_basis`)."""
        self._own_terms().inertia_basis_into(q, basis)

    def true_parameters(self) -> np.ndarray:
        """Θ of the space's own dynamics, shape (dim,)."""
        return self.parameters_of(self.dynamics)

    def exact_parameters(self, model: Dynamics) -> np.ndarray | None:
        """Θ of ``model`` read off its inertias without a fit, or None where this
        space cannot (the spaces of the rigid bodies themselves can)."""
        return None

    def parameters_of(self, model: Dynamics,
                      joint_values: Mapping[str, float] | None = None) -> np.ndarray:
        """Θ of ``model`` in this space, shape (dim,).

        The least-squares fit of ``Z Θ`` to the model's inverse dynamics over
        :data:`FIT_SAMPLES` seeded random states (minimum-norm where Θ is not
        identifiable); exact when the model fits the space. ``joint_values``:
        the friction and offset parameters of the joint columns by name
        (``cart.F_v``, ``cart.F_c``, ``elbow_joint.tau_0``; what no model
        carries), added to the model's torque; names the space has no column
        for are ignored. The armature is the model's own.
        """
        return self._fit(model, joint_values)

    def _fit(self, model: Dynamics, joint_values, fixed: Mapping[int, float] | None = None
             ) -> np.ndarray:
        """The fit of :meth:`parameters_of`; the parameters ``fixed`` (index -> value)
        are not fitted but take their value."""
        _check_same_joints(self.dynamics, model)
        fixed = dict(fixed or {})
        free = [k for k in range(self.dim) if k not in fixed]
        states = random_states(self.dynamics, FIT_SAMPLES, seed=12345)
        A = np.vstack([self.regressor(q, dq, ddq) for q, dq, ddq in states])
        b = np.concatenate(self._model_torques(model, states, joint_values))
        theta = np.zeros(self.dim)
        if fixed:
            theta[list(fixed)] = list(fixed.values())
            b = b - A[:, list(fixed)] @ theta[list(fixed)]
            A = A[:, free]
        scale = np.linalg.norm(A, axis=0)
        scale[scale == 0.0] = 1.0
        solution, *_ = np.linalg.lstsq(A / scale, b, rcond=None)
        theta[free] = solution / scale
        return theta

    def fit_residual(self, model: Dynamics, theta: np.ndarray,
                     joint_values: Mapping[str, float] | None = None) -> float:
        """Relative RMS residual of ``Z Θ`` against the model's torques (plus the
        friction of ``joint_values``, as in :meth:`parameters_of`) on fresh states."""
        states = random_states(self.dynamics, FIT_SAMPLES, seed=54321)
        ref = np.concatenate(self._model_torques(model, states, joint_values))
        err = np.concatenate([self.regressor(q, dq, ddq) @ theta for q, dq, ddq in states]) - ref
        return float(np.linalg.norm(err) / np.linalg.norm(ref))

    def _model_torques(self, model: Dynamics, states, joint_values) -> list[np.ndarray]:
        """The model's inverse dynamics at ``states`` plus the friction and offset
        torques of ``joint_values`` at the space's non-armature joint columns."""
        check_joint_values(joint_values, self.dynamics.joint_names)
        columns = [c for c in self.joint_columns if c[1] != "armature"]
        torques = [model.inverse_dynamics(q, dq, ddq) for q, dq, ddq in states]
        if columns:
            friction = JointColumnTerms(self.dynamics.n, columns)
            values = joint_values_of(columns, self.dynamics, joint_values)
            torques = [tau + friction.regressor(dq, ddq) @ values
                       for tau, (_, dq, ddq) in zip(torques, states, strict=True)]
        return torques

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

    def exact_parameters(self, model: Dynamics) -> np.ndarray | None:
        """The model's own inertias when its kinematics and gravity match."""
        if _same_kinematics(self.dynamics, model) and np.allclose(
            model.gravity_vector, self.dynamics.gravity_vector, rtol=0, atol=1e-12
        ):
            return model.inertial_parameters()
        return None

    def parameters_of(self, model: Dynamics,
                      joint_values: Mapping[str, float] | None = None) -> np.ndarray:
        """The model's own inertias when its kinematics and gravity match; otherwise the fit."""
        exact = self.exact_parameters(model)
        return super().parameters_of(model, joint_values) if exact is None else exact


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

    def exact_parameters(self, model: Dynamics) -> np.ndarray | None:
        """``[φ, (g_model / g) φ]`` when the kinematics match and gravity is parallel."""
        if _same_kinematics(self.dynamics, model):
            g_own, g_model = self.dynamics.gravity_vector, model.gravity_vector
            ratio = float(g_model @ g_own) / float(g_own @ g_own) if g_own.any() else 0.0
            if np.allclose(g_model, ratio * g_own, rtol=0, atol=1e-12):
                phi = model.inertial_parameters()
                return np.concatenate([phi, ratio * phi])
        return None

    def parameters_of(self, model: Dynamics,
                      joint_values: Mapping[str, float] | None = None) -> np.ndarray:
        """:meth:`exact_parameters` where they exist; otherwise the fit."""
        exact = self.exact_parameters(model)
        return super().parameters_of(model, joint_values) if exact is None else exact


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
        samples: int | None = None,
        tolerance: float = BASE_TOLERANCE,
        seed: int = 0,
    ):
        self.parent = parent
        self.dynamics = parent.dynamics
        self.joint_columns = parent.joint_columns
        n = self.dynamics.n
        samples = base_samples(n) if samples is None else int(samples)
        self.samples, self.tolerance, self.seed = samples, tolerance, seed
        W = np.vstack(
            [
                parent.regressor(q, dq, ddq)
                for q, dq, ddq in random_states(self.dynamics, samples, seed)
            ]
        )
        self.independent = pivoted_independent_columns(
            W, tolerance, triangular_first=n > LARGE_ROBOT_JOINTS)
        dependent = np.setdiff1d(np.arange(parent.dim), self.independent)
        # Z_dep = Z_indep @ beta exactly (over every state), hence the map K.
        beta, *_ = np.linalg.lstsq(W[:, self.independent], W[:, dependent], rcond=None)
        beta[np.abs(beta) < 1e-10 * max(1.0, np.abs(beta).max(initial=0.0))] = 0.0
        K = np.zeros((len(self.independent), parent.dim))
        K[np.arange(len(self.independent)), self.independent] = 1.0
        K[:, dependent] = beta
        self.K = K
        self.names = [_combination_name(K[i], parent.names, int(self.independent[i]))
                      for i in range(K.shape[0])]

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

    def parameters_of(self, model: Dynamics,
                      joint_values: Mapping[str, float] | None = None) -> np.ndarray:
        """``K Θ_parent`` of the parent's Θ of ``model`` (read off or fitted there;
        exact when the model fits the parent)."""
        return self.K @ self.parent.parameters_of(model, joint_values)


def _combination_name(row: np.ndarray, names: list[str], lead: int, most: int = 3) -> str:
    """``a + 0.5*b + ...``: the base parameter's own column ``lead`` first (so names
    differ), the next terms up to ``most``, then every joint column's term (a
    rotor armature merged into a link's inertia stays visible)."""
    others = [j for j in np.flatnonzero(row) if j != lead]
    terms = [(names[j], row[j]) for j in [lead, *others]]
    joint = [t for t in terms[most:] if t[0].rsplit(".", 1)[-1] in JOINT_SUFFIXES]
    shown = [name if f"{c:.4g}" == "1" else f"{c:.4g}*{name}" for name, c in terms[:most]]
    if len(terms) > most + len(joint):
        shown.append("...")
    shown += [name if f"{c:.4g}" == "1" else f"{c:.4g}*{name}" for name, c in joint]
    return " + ".join(shown)


def base_samples(n: int) -> int:
    """Random states of the base space of an ``n``-joint robot: 300 up to
    :data:`LARGE_ROBOT_JOINTS` joints, ``⌈BASE_ROWS / n⌉`` beyond (about 5700
    rows: 65 states for tiago_dual's 89 joints, 6.5 rows per full-space column)."""
    return BASE_SAMPLES if n <= LARGE_ROBOT_JOINTS else -(-BASE_ROWS // n)


def pivoted_independent_columns(W: np.ndarray, tolerance: float, *,
                                triangular_first: bool = False) -> np.ndarray:
    """Indices (sorted) of the columns QR with column pivoting keeps.

    Householder QR choosing, at each step, the remaining column of largest
    norm; it stops when that norm is below ``tolerance`` times the first pivot.
    ``triangular_first``: pivot on the triangular factor ``R`` of an unpivoted
    QR of ``W`` (LAPACK) instead of ``W``: the same Gram matrix ``WᵀW = RᵀR``,
    so the same pivots up to rounding (near ties may resolve differently), on
    (columns × columns) instead of (rows × columns).
    """
    A = np.array(W, dtype=float)
    if triangular_first and A.shape[0] > A.shape[1]:
        A = np.linalg.qr(A, mode="r")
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
        self.joint_columns = parent.joint_columns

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


class AugmentedSpace(ParameterSpace):
    """A parent space plus per-joint columns (docs/method.md §15):
    ``Θ = [Θ_parent, Θ_joint]``, ``Z = [Z_parent | Z_joint]``, ``Y = [Y_parent | Y_joint]``.

    ``columns``: ``(joint index, kind, scale)`` with kind ``armature``
    (``I_a``: ``a_j`` in ``Y``, ``ddq_j`` in ``Z``), ``viscous`` (``F_v``:
    ``v_j`` in ``Y``, ``dq_j`` in ``Z``), ``coulomb`` (``F_c``:
    ``tanh(dq_j / scale)`` in both) or ``offset`` (``tau_0``: 1), named
    ``<joint>.<I_a | F_v | F_c | tau_0>`` (:mod:`.joint_columns` says why these
    velocities). On a space with a column map they are its X-block.
    """

    def __init__(self, parent: ParameterSpace, columns: Sequence[tuple[int, str, float]]):
        self.parent = parent
        self.dynamics = parent.dynamics
        self.own_columns = tuple((int(j), str(kind), float(scale))
                                 for j, kind, scale in columns)
        names = list(self.dynamics.joint_names)
        self.names = [*parent.names,
                      *(joint_column_name(names[j], kind) for j, kind, _ in self.own_columns)]
        if len(set(self.names)) != len(self.names):
            raise ValueError("a joint column is given twice (or has the name of a parameter "
                             "of the parent space)")
        self.joint_columns = (*parent.joint_columns, *self.own_columns)
        self._joint_terms = JointColumnTerms(self.dynamics.n, self.own_columns)

    def column_map(self) -> ColumnMap | None:
        """The parent's map with the joint columns appended on its X-block."""
        parent = self.parent.column_map()
        return None if parent is None else parent.augment(self.own_columns)

    def regressor(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """``[Z_parent | Z_joint]``, shape (n, dim)."""
        if self._has_column_map:
            return super().regressor(q, dq, ddq)
        return np.hstack([self.parent.regressor(q, dq, ddq),
                          self._joint_terms.regressor(dq, ddq)])

    def slotine_li_regressor(self, q: np.ndarray, dq: np.ndarray, v: np.ndarray,
                             dv: np.ndarray) -> np.ndarray:
        """``[Y_parent | Y_joint]``, shape (n, dim)."""
        if self._has_column_map:
            return super().slotine_li_regressor(q, dq, v, dv)
        return np.hstack([self.parent.slotine_li_regressor(q, dq, v, dv),
                          self._joint_terms.slotine_li_regressor(dq, v, dv)])

    def parameters_of(self, model: Dynamics,
                      joint_values: Mapping[str, float] | None = None) -> np.ndarray:
        """The joint parameters: the model's armature and ``joint_values`` for friction
        and offsets (0 where not given), after the parent's Θ read off the model.
        Where the parent cannot read it off, the parent's Θ and the armature are
        fitted (:meth:`ParameterSpace.parameters_of`; friction and offsets keep
        their given values)."""
        check_joint_values(joint_values, self.dynamics.joint_names)
        joint = joint_values_of(self.own_columns, model, joint_values)
        rigid = self.parent.exact_parameters(model)
        if rigid is not None:
            return np.concatenate([rigid, joint])
        fixed = {self.parent.dim + m: float(joint[m])
                 for m, (_, kind, _) in enumerate(self.own_columns) if kind != "armature"}
        return self._fit(model, joint_values, fixed)


def has_physical_blocks(space: object) -> bool:
    """Whether ``space`` is a physically consistent space (``log-cholesky``, with or
    without joint columns): it has ``physical_blocks()``, the link blocks a
    controller moves in physical coordinates (docs/method.md §16). The one test
    the package dispatches on."""
    return callable(getattr(space, "physical_blocks", None))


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
