"""The physically consistent parameter space ``log-cholesky`` (docs/method.md §16).

Its parameters are the full space's (:class:`~.parameter_spaces.FullSpace`):
Pinocchio's 10 inertial parameters ``φ`` per link, the regressors, the true
and the logged values are the same. What it adds is how a controller moves
the estimate: each link with a mass is written as ``φ = π(η)``
(:mod:`.log_cholesky`), so every value of the controller's coordinates ``η``
is a physical rigid body (its pseudo-inertia ``J ≻ 0``, :mod:`.pseudo_inertia`).
:meth:`LogCholeskySpace.physical_blocks` tells a controller which columns
form which link:

- links with a mass in the space's model: one block of 10 columns each, in
  ``η`` coordinates (or stepped as ``J`` by the natural law);
- links without mass in the URDF (the cart-beam-hamper's beam): their
  parameters stay fixed at the start value (a massless link has the
  singular ``J = 0``, outside the open cone that ``η`` covers);
- columns outside every link (the joint columns of docs/method.md §15:
  armature, friction, offsets; :class:`AugmentedPhysicalSpace`) are "free":
  the tuning law's own step, no parametrization, so their estimates are not
  constrained (an armature estimate may go negative; the diagnostics still
  check ``H^``).

Functions for the diagnostics: :func:`link_blocks_of` (the link blocks of any
space whose parameters are per-link inertial parameters, or None) and
:func:`link_min_eigenvalues` (``λ_min(J(φ_link))`` per link).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .parameter_spaces import (
    AugmentedSpace,
    FullSpace,
    ParameterSpace,
    SplitGravitySpace,
    has_physical_blocks,
)
from .pseudo_inertia import SINGULAR_TOLERANCE, is_singular, pseudo_inertias
from .rigid_body import RigidBodyDynamics
from .symmetric_matrices import smallest_eigenvalues

#: Parameters per link (Pinocchio's dynamic parameters).
LINK_PARAMETERS = 10


@dataclass(frozen=True)
class PhysicalBlocks:
    """Which columns of a space form which link.

    ``link_columns`` (L,) int64: the first of the 10 columns of each link with a
    mass (``link_names`` its joint); ``fixed_links``: the joints of links without
    mass, whose 10 columns stay fixed; ``free_columns`` (F,) int64: columns
    outside every link; ``dim``: the space's dimension.
    """

    link_columns: np.ndarray
    link_names: tuple[str, ...]
    fixed_links: tuple[str, ...]
    fixed_columns: np.ndarray
    free_columns: np.ndarray
    dim: int

    @property
    def links(self) -> int:
        """Number of links with a mass (L)."""
        return len(self.link_names)

    def describe(self) -> dict:
        """JSON-able description (result metadata)."""
        out: dict = {"links": list(self.link_names), "fixed_links": list(self.fixed_links)}
        if self.fixed_links:
            out["fixed_reason"] = ("no mass in the URDF: J = 0 is singular, outside the cone "
                                   "of physical bodies that the coordinates cover; kept at the "
                                   "start value")
        out["free_columns"] = [int(c) for c in self.free_columns]
        return out

    def every_link(self) -> PhysicalBlocks:
        """These blocks with the fixed (massless) links counted as links too, in
        column order: what the diagnostics check in a space whose tuning moves
        them (full, split-gravity)."""
        pairs = sorted([*zip(self.link_columns.tolist(), self.link_names, strict=True),
                        *zip(self.fixed_columns[::LINK_PARAMETERS].tolist(), self.fixed_links,
                             strict=True)])
        return replace(self, link_columns=np.array([c for c, _ in pairs], dtype=np.int64),
                       link_names=tuple(name for _, name in pairs), fixed_links=(),
                       fixed_columns=np.zeros(0, dtype=np.int64))


def _blocks(dynamics: RigidBodyDynamics, dim: int, offset: int = 0) -> PhysicalBlocks:
    """The blocks of the full parameters of ``dynamics`` starting at column ``offset``."""
    names = list(dynamics.joint_names)
    model = dynamics.model
    massive, fixed, fixed_columns = [], [], []
    for i, name in enumerate(names):
        column = offset + LINK_PARAMETERS * i
        if model.inertias[i + 1].mass > 0.0:
            massive.append((column, name))
        else:
            fixed.append(name)
            fixed_columns.extend(range(column, column + LINK_PARAMETERS))
    covered = set(fixed_columns) | {c + k for c, _ in massive for k in range(LINK_PARAMETERS)}
    free = [c for c in range(dim) if c not in covered]
    return PhysicalBlocks(
        link_columns=np.array([c for c, _ in massive], dtype=np.int64),
        link_names=tuple(name for _, name in massive),
        fixed_links=tuple(fixed),
        fixed_columns=np.array(fixed_columns, dtype=np.int64),
        free_columns=np.array(free, dtype=np.int64),
        dim=dim,
    )


def _with_joint_columns(blocks: PhysicalBlocks, space: AugmentedSpace) -> PhysicalBlocks:
    """The parent's ``blocks`` with the joint columns of ``space`` appended to the free
    columns."""
    joint = np.arange(space.parent.dim, space.dim, dtype=np.int64)
    return replace(blocks, free_columns=np.concatenate([blocks.free_columns, joint]),
                   dim=space.dim)


class LogCholeskySpace(FullSpace):
    """The full space whose links a controller moves in log-Cholesky coordinates.

    Same ``names``, regressors and :meth:`parameters_of` as ``full``;
    :meth:`physical_blocks` for the controller. ``H^(q) = Σ_i J_iᵀ M_i(η^) J_i``
    with every ``M_i ≻ 0`` of a link with mass, so ``H^(q) ≻ 0`` wherever the
    URDF's own ``H(q)`` is (the massless links are the same, zero, in both):
    no inertia safeguard is needed. With joint columns
    (:class:`AugmentedPhysicalSpace`) the guarantee covers the link parts
    only: the free armature and friction estimates are not kept physical.
    """

    def __init__(self, dynamics: RigidBodyDynamics):
        super().__init__(dynamics)
        self._blocks = _blocks(dynamics, len(self.names))

    def physical_blocks(self) -> PhysicalBlocks:
        """The link blocks the controller's coordinates cover (see :class:`PhysicalBlocks`)."""
        return self._blocks

    def __repr__(self) -> str:
        return (f"LogCholeskySpace(dim={self.dim}, links={self._blocks.links}, "
                f"fixed={list(self._blocks.fixed_links)})")


class AugmentedPhysicalSpace(AugmentedSpace):
    """A ``log-cholesky`` space plus joint columns (docs/method.md §15): the
    parent's link blocks, the joint columns free."""

    def physical_blocks(self) -> PhysicalBlocks:
        """The parent's blocks with the joint columns appended to the free columns."""
        return _with_joint_columns(self.parent.physical_blocks(), self)


def link_blocks_of(space: ParameterSpace) -> PhysicalBlocks | None:
    """The link blocks of a space whose parameters include per-link inertial
    parameters (log-cholesky, full; split-gravity: its inertial copy; any of
    them with joint columns, whose columns are free), else None (base, linear
    and paper spaces: their parameters are not per link)."""
    if has_physical_blocks(space):
        return space.physical_blocks()
    if isinstance(space, AugmentedSpace):
        parent = link_blocks_of(space.parent)
        return None if parent is None else _with_joint_columns(parent, space)
    if isinstance(space, (FullSpace, SplitGravitySpace)) and isinstance(
            space.dynamics, RigidBodyDynamics):
        return _blocks(space.dynamics, space.dim)
    return None


def _link_pseudo_inertias(theta: np.ndarray, link_columns: np.ndarray):
    """``J`` (rows · L, 4, 4) of every link at every row of ``theta`` (rows, dim) or
    (dim,), and the output shape ((rows, L) or (L,))."""
    theta = np.asarray(theta, dtype=float)
    rows = np.atleast_2d(theta)
    index = np.asarray(link_columns, dtype=np.int64)[:, None] + np.arange(LINK_PARAMETERS)
    phi = np.ascontiguousarray(rows[:, index].reshape(-1, LINK_PARAMETERS))
    J = np.empty((phi.shape[0], 4, 4))
    pseudo_inertias(phi, J)
    shape = (rows.shape[0], len(index)) if theta.ndim == 2 else (len(index),)
    return J, shape


def link_min_eigenvalues(theta: np.ndarray, link_columns: np.ndarray) -> np.ndarray:
    """``λ_min(J(φ_l))`` of each link for estimates ``theta`` (rows, dim) or (dim,):
    shape (rows, L) or (L,) [kg, kg m²: the entries of J]."""
    J, shape = _link_pseudo_inertias(theta, link_columns)
    out = np.empty(J.shape[0])
    if J.shape[0]:
        smallest_eigenvalues(J, out)
    return out.reshape(shape)


def link_largest_eigenvalues(theta: np.ndarray, link_columns: np.ndarray) -> np.ndarray:
    """``λ_max(J(φ_l))`` of each link, shapes as :func:`link_min_eigenvalues` (the
    scale of a link's ``J``: the diagnostics' tolerance is relative to it)."""
    J, shape = _link_pseudo_inertias(theta, link_columns)
    out = np.linalg.eigvalsh(J)[:, -1] if J.shape[0] else np.empty(0)
    return out.reshape(shape)


def singular_links(theta: np.ndarray, blocks: PhysicalBlocks,
                   tolerance: float = SINGULAR_TOLERANCE) -> list[str]:
    """The links of ``theta`` (dim,) whose ``J`` is singular (``λ_min ≤ tolerance
    λ_max``): on the boundary of the physical cone, reachable by ``η`` only in
    the limit (the cart-beam-hamper's hamper, a flat disc)."""
    theta = np.asarray(theta, dtype=float)
    out = []
    for column, name in zip(blocks.link_columns, blocks.link_names, strict=True):
        J = np.empty((1, 4, 4))
        pseudo_inertias(np.ascontiguousarray(theta[None, column:column + LINK_PARAMETERS]), J)
        if is_singular(np.linalg.eigvalsh(J[0]), tolerance):
            out.append(name)
    return out


__all__ = [
    "LINK_PARAMETERS",
    "SINGULAR_TOLERANCE",
    "LogCholeskySpace",
    "PhysicalBlocks",
    "has_physical_blocks",
    "link_blocks_of",
    "link_largest_eigenvalues",
    "link_min_eigenvalues",
    "singular_links",
]
