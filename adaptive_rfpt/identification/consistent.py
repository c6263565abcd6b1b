"""The physically consistent fit (docs/method.md §17).

Over the parent space of the estimated one (the full inertial parameters of
every link plus the joint columns), minimise

    ‖W^½ (A_P Θ_P − b)‖² + λ ‖Nᵀ (φ − φ⁰) / s‖²

with each link with a mass written as ``φ_l = π(η_l)`` in log-Cholesky
coordinates (:mod:`~adaptive_rfpt.dynamics.log_cholesky`: every ``η`` is a
physical body), each link's factor diagonal ``e^{d_i}`` at least
:data:`MIN_THICKNESS` (``d_i = log(MIN_THICKNESS + e^{s_i})`` with ``s_i``
free: no degenerate rod or disc), the armature and
friction columns bounded below by 0, the offsets free and the massless
links at the URDF's values. ``N`` spans the directions of the link
parameters that the identified (base) space does not see: ``λ``
(:data:`REGULARISATION` relative to the data term) pulls only them towards
the URDF's ``φ⁰`` (scaled per link by ``s``), which leaves the identifiable
combinations to the data and makes the problem well posed.
The data term is reduced to its triangular factor first (QR of ``W^½ [A_P | b]``),
so the optimiser (SciPy's dogleg least squares with rectangular trust
regions, which handles the bounds; the analytic Jacobian ``∂π/∂η``) works
on (dim + 1) rows whatever the log's length.

Start: the least-squares estimate in the estimated space lifted to the parent
by the smallest scaled change of ``Θ_P⁰``; a link that lift leaves unphysical
is moved back towards the URDF's until it is physical.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import null_space
from scipy.optimize import least_squares

from ..dynamics.log_cholesky import (
    log_cholesky_coordinates,
    log_cholesky_jacobian,
    log_cholesky_parameters,
)
from ..dynamics.physical_space import LINK_PARAMETERS, PhysicalBlocks, link_min_eigenvalues

#: ``λ`` relative to the mean squared diagonal of the data's triangular factor.
REGULARISATION = 1e-8
#: The optimiser's relative tolerances and its budget of evaluations.
TOLERANCE = 1e-14
MAX_EVALUATIONS = 500
#: Smallest log-Cholesky diagonal ``e^{d_i}`` [m] of a link (a length: the square
#: root of a second moment per mass along one axis of the factor).
MIN_THICKNESS = 1e-3
#: Joint-column kinds bounded below by zero.
NONNEGATIVE = ("armature", "viscous", "coulomb")


@dataclass(frozen=True)
class PhysicalFit:
    """The consistent fit: ``theta_parent`` (P,), its cost relative to the start's,
    the optimiser's message, and ``min_eigenvalues`` (L,) of every link's ``J``."""

    theta_parent: np.ndarray
    start: np.ndarray
    message: str
    min_eigenvalues: np.ndarray
    iterations: int


def _link_scale(phi0: np.ndarray) -> np.ndarray:
    """Per-parameter scale of one link's ``φ⁰`` (10,): mass, mass × size, inertia."""
    m = max(abs(phi0[0]), 1e-6)
    inertia = max(abs(phi0[4]) + abs(phi0[6]) + abs(phi0[9]), 1e-9 * m)
    size = np.sqrt(inertia / m)
    return np.array([m, m * size, m * size, m * size, *([inertia] * 6)])


def lift(theta: np.ndarray, to_space: np.ndarray, theta0_parent: np.ndarray,
         scale: np.ndarray) -> np.ndarray:
    """The parent Θ_P nearest to ``theta0_parent`` (in ``scale`` units) with
    ``to_space @ Θ_P = theta``."""
    M = to_space * scale
    correction, *_ = np.linalg.lstsq(M, theta - to_space @ theta0_parent, rcond=None)
    return theta0_parent + scale * correction


def physical_fit(R: np.ndarray, rhs: np.ndarray, start: np.ndarray, theta0: np.ndarray,
                 blocks: PhysicalBlocks, joint_kinds: list[str],
                 to_space: np.ndarray) -> PhysicalFit:
    """Minimise ``‖R Θ_P − rhs‖² + λ‖Nᵀ(φ − φ⁰)/s‖²`` over physical links.

    ``R`` (r, P), ``rhs`` (r,): the reduced weighted data term; ``start``,
    ``theta0`` (P,): the lifted least-squares start and the URDF's Θ_P;
    ``blocks``: the links of the parent space; ``joint_kinds``: the kind of each
    free column (the joint columns, in order); ``to_space`` (d, P): the map to
    the identified space, whose null space ``N`` (in scaled link coordinates)
    the regularisation acts in."""
    P = R.shape[1]
    links = [int(c) for c in blocks.link_columns]
    free = [int(c) for c in blocks.free_columns]
    if len(free) != len(joint_kinds):
        raise ValueError("one kind per free column is needed")
    phi_start = np.array([_physical_start(start[c:c + LINK_PARAMETERS],
                                          theta0[c:c + LINK_PARAMETERS]) for c in links])
    eta0 = np.empty((len(links), LINK_PARAMETERS))
    if len(links) and log_cholesky_coordinates(np.ascontiguousarray(phi_start), eta0) >= 0:
        raise ValueError("the start is not physical")  # _physical_start guarantees it
    lower = np.array([0.0 if k in NONNEGATIVE else -np.inf for k in joint_kinds])
    x_free = np.maximum(start[free], np.where(np.isfinite(lower), lower, -np.inf))
    scale = np.concatenate([_link_scale(theta0[c:c + LINK_PARAMETERS]) for c in links]) \
        if links else np.zeros(0)
    diag = np.abs(np.diag(R)) if R.shape[0] >= P else np.linalg.norm(R, axis=0)
    lam = REGULARISATION * float(np.mean(diag ** 2)) if diag.size else 0.0
    inv_scale = 1.0 / np.where(scale > 0, scale, 1.0)
    links_index = np.concatenate([np.arange(c, c + LINK_PARAMETERS) for c in links]) if links \
        else np.zeros(0, dtype=int)
    # Directions of the link parameters the identified space does not see.
    N = null_space(to_space[:, links_index] * scale[None, :]) if links else np.zeros((0, 0))
    reg = np.sqrt(lam) * N.T * inv_scale[None, :]  # (null, 10 L)
    phi0 = np.concatenate([theta0[c:c + LINK_PARAMETERS] for c in links]) if links \
        else np.zeros(0)
    L = len(links)
    index = links_index

    def coordinates(x):
        """η of the optimiser's variables: ``d_i = log(MIN_THICKNESS + e^{s_i})``."""
        eta = np.array(x[:L * LINK_PARAMETERS].reshape(L, LINK_PARAMETERS))
        eta[:, 1:4] = np.log(MIN_THICKNESS + np.exp(eta[:, 1:4]))
        return eta

    def unpack(x):
        eta = np.ascontiguousarray(coordinates(x))
        phi = np.empty_like(eta)
        if L:
            log_cholesky_parameters(eta, phi)
        theta = theta0.copy()
        theta[index] = phi.ravel()
        theta[free] = x[L * LINK_PARAMETERS:]
        return eta, phi, theta

    def residual(x):
        _, phi, theta = unpack(x)
        return np.concatenate([R @ theta - rhs, reg @ (phi.ravel() - phi0)])

    def jacobian(x):
        eta, _, _ = unpack(x)
        dphi = np.empty((L, LINK_PARAMETERS, LINK_PARAMETERS))
        if L:
            log_cholesky_jacobian(eta, dphi)
            grow = np.exp(x[:L * LINK_PARAMETERS].reshape(L, LINK_PARAMETERS)[:, 1:4])
            dphi[:, :, 1:4] *= (grow / (MIN_THICKNESS + grow))[:, None, :]
        J = np.zeros((R.shape[0] + reg.shape[0], L * LINK_PARAMETERS + len(free)))
        for k, c in enumerate(links):
            cols = slice(k * LINK_PARAMETERS, (k + 1) * LINK_PARAMETERS)
            J[:R.shape[0], cols] = R[:, c:c + LINK_PARAMETERS] @ dphi[k]
            J[R.shape[0]:, cols] = reg[:, cols] @ dphi[k]
        J[:R.shape[0], L * LINK_PARAMETERS:] = R[:, free]
        return J

    # The log-Cholesky diagonal e^{d_i} [m] above MIN_THICKNESS: no link degenerates to
    # a rod or a disc on the cone's boundary (which MuJoCo's parser refuses). The
    # optimiser moves s_i with d_i = log(MIN_THICKNESS + e^{s_i}).
    x_eta = eta0.copy()
    x_eta[:, 1:4] = np.log(np.maximum(np.exp(eta0[:, 1:4]) - MIN_THICKNESS,
                                      1e-3 * MIN_THICKNESS))
    x0 = np.concatenate([x_eta.ravel(), x_free])
    bounds = (np.concatenate([np.full(L * LINK_PARAMETERS, -np.inf), lower]),
              np.full(x0.size, np.inf))
    with np.errstate(over="ignore", invalid="ignore"):  # trial steps may overflow exp(η)
        solution = least_squares(residual, x0, jac=jacobian, bounds=bounds, method="dogbox",
                                 x_scale=1.0, xtol=TOLERANCE, ftol=TOLERANCE,
                                 gtol=TOLERANCE, max_nfev=MAX_EVALUATIONS)
    _, _, theta = unpack(solution.x)
    _, _, theta_start = unpack(x0)
    eig = link_min_eigenvalues(theta, blocks.link_columns) if L else np.zeros(0)
    return PhysicalFit(theta, theta_start, str(solution.message), eig, int(solution.nfev))


def _physical_start(phi: np.ndarray, phi0: np.ndarray) -> np.ndarray:
    """``phi`` moved towards the URDF's ``phi0`` until the link is physical
    (``phi0`` itself if needed, which the loader checked; never singular)."""
    eta = np.empty((1, LINK_PARAMETERS))
    for alpha in (1.0, 0.9, 0.75, 0.5, 0.25, 0.1, 0.0):
        candidate = phi0 + alpha * (phi - phi0)
        if log_cholesky_coordinates(np.ascontiguousarray(candidate[None]), eta) < 0:
            return candidate
    raise ValueError("the URDF's own link is not a physical body")


__all__ = ["REGULARISATION", "PhysicalFit", "lift", "physical_fit"]
