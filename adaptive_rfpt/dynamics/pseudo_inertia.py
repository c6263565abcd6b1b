"""The 4 × 4 pseudo-inertia of a link and its inverse map, as compiled kernels.

A link's 10 Pinocchio parameters ``φ = [m, m c_x, m c_y, m c_z, Ixx, Ixy, Iyy,
Ixz, Iyz, Izz]`` (the rotational inertia ``Ī`` about the joint frame, docs/method.md
§4) are the moments of its mass distribution; Wensing, Kim and Slotine
(RA-L 2017) collect them into ``J(φ) = [[Σ, h], [hᵀ, m]]`` with
``Σ = ½ tr(Ī) 1 − Ī`` (the second moment ``∫ r rᵀ dm``) and ``h = m c``.
``φ`` is a physical rigid body exactly when ``J ≻ 0`` (Pinocchio:
``pin.PseudoInertia``). The inverse map is ``m = J₃₃``, ``h = J[:3, 3]``,
``Ī = tr(Σ) 1 − Σ``. Units: kg, kg m, kg m².

Kernels (:func:`~adaptive_rfpt.kernels.kernel`), batched over links: ``phi``
(L, 10), ``J`` (L, 4, 4); ``*_of_link`` for one link (``(10,)`` / ``(4, 4)``).
"""

from __future__ import annotations

import numpy as np

from ..kernels import kernel

#: A link whose ``J`` has ``λ_min ≤ SINGULAR_TOLERANCE · λ_max`` is singular: on
#: the boundary of the cone of physical bodies (a flat disc, a rod, a point mass;
#: rounding may leave its ``λ_min`` a tiny positive or negative number).
SINGULAR_TOLERANCE = 1e-12


@kernel
def pseudo_inertia_of_link(phi, J):
    """``J = J(φ)`` of one link: ``phi`` (10,), ``J`` (4, 4)."""
    m, hx, hy, hz = phi[0], phi[1], phi[2], phi[3]
    ixx, ixy, iyy, ixz, iyz, izz = phi[4], phi[5], phi[6], phi[7], phi[8], phi[9]
    half_trace = 0.5 * (ixx + iyy + izz)
    J[0, 0] = half_trace - ixx
    J[1, 1] = half_trace - iyy
    J[2, 2] = half_trace - izz
    J[0, 1] = -ixy
    J[1, 0] = -ixy
    J[0, 2] = -ixz
    J[2, 0] = -ixz
    J[1, 2] = -iyz
    J[2, 1] = -iyz
    J[0, 3] = hx
    J[3, 0] = hx
    J[1, 3] = hy
    J[3, 1] = hy
    J[2, 3] = hz
    J[3, 2] = hz
    J[3, 3] = m


@kernel
def parameters_of_pseudo_inertia_of_link(J, phi):
    """``φ`` of one link's pseudo-inertia (its lower triangle is read):
    ``J`` (4, 4), ``phi`` (10,)."""
    trace = J[0, 0] + J[1, 1] + J[2, 2]
    phi[0] = J[3, 3]
    phi[1] = J[3, 0]
    phi[2] = J[3, 1]
    phi[3] = J[3, 2]
    phi[4] = trace - J[0, 0]
    phi[5] = -J[1, 0]
    phi[6] = trace - J[1, 1]
    phi[7] = -J[2, 0]
    phi[8] = -J[2, 1]
    phi[9] = trace - J[2, 2]


@kernel
def pseudo_inertia_adjoint(g, W):
    """The symmetric ``W`` (4, 4) with ``tr(W J(φ)) = g · φ`` for every ``φ``: the
    adjoint of the linear map ``φ ↦ J(φ)`` applied to a gradient ``g`` (10,)
    over one link's parameters (units: ``g`` per unit of ``φ``)."""
    W[3, 3] = g[0]
    W[0, 3] = 0.5 * g[1]
    W[3, 0] = 0.5 * g[1]
    W[1, 3] = 0.5 * g[2]
    W[3, 1] = 0.5 * g[2]
    W[2, 3] = 0.5 * g[3]
    W[3, 2] = 0.5 * g[3]
    # Ī = tr(Σ) 1 − Σ: Ixx multiplies Σyy + Σzz, Iyy Σxx + Σzz, Izz Σxx + Σyy.
    W[0, 0] = g[6] + g[9]
    W[1, 1] = g[4] + g[9]
    W[2, 2] = g[4] + g[6]
    W[0, 1] = -0.5 * g[5]
    W[1, 0] = -0.5 * g[5]
    W[0, 2] = -0.5 * g[7]
    W[2, 0] = -0.5 * g[7]
    W[1, 2] = -0.5 * g[8]
    W[2, 1] = -0.5 * g[8]


@kernel
def pseudo_inertias(phi, J):
    """``J[k] = J(φ[k])`` for every link: ``phi`` (L, 10), ``J`` (L, 4, 4)."""
    for k in range(phi.shape[0]):
        pseudo_inertia_of_link(phi[k], J[k])


@kernel
def parameters_of_pseudo_inertias(J, phi):
    """``φ[k]`` of ``J[k]`` for every link: ``J`` (L, 4, 4), ``phi`` (L, 10)."""
    for k in range(J.shape[0]):
        parameters_of_pseudo_inertia_of_link(J[k], phi[k])


def is_singular(eigenvalues: np.ndarray, tolerance: float = SINGULAR_TOLERANCE) -> bool:
    """Whether a pseudo-inertia with ascending ``eigenvalues`` (4,) is singular (or
    indefinite): ``λ_min ≤ tolerance · max(|λ_max|, tiny)``."""
    return bool(eigenvalues[0] <= tolerance * max(abs(eigenvalues[-1]), np.finfo(float).tiny))


__all__ = [
    "SINGULAR_TOLERANCE",
    "is_singular",
    "parameters_of_pseudo_inertia_of_link",
    "pseudo_inertia_adjoint",
    "parameters_of_pseudo_inertias",
    "pseudo_inertia_of_link",
    "pseudo_inertias",
]
