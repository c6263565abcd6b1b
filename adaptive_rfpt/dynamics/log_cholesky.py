"""Log-Cholesky coordinates of a link's inertial parameters (Rucker and Wensing 2022).

Every ``η ∈ R^10`` is a physical rigid body: with
``η = [α, d₁, d₂, d₃, s₁₂, s₂₃, s₁₃, t₁, t₂, t₃]`` (Pinocchio 4.1's
``pin.LogCholeskyParameters`` order) the upper-triangular factor

    U(η) = e^α [[e^d₁, s₁₂, s₁₃, t₁],
                [0,    e^d₂, s₂₃, t₂],
                [0,    0,    e^d₃, t₃],
                [0,    0,    0,    1 ]]

gives the pseudo-inertia ``J = U Uᵀ ≻ 0`` (:mod:`.pseudo_inertia`), and
``θ = π(η)`` are its 10 Pinocchio parameters ``[m, m c, Ixx, Ixy, Iyy, Ixz,
Iyz, Izz]`` (inertia about the joint frame). ``π`` is a diffeomorphism onto
the physical parameters; its inverse factors ``J = U Uᵀ`` from the bottom
right corner up.

Kernels (:func:`~adaptive_rfpt.kernels.kernel`), batched over links: ``eta``
and ``phi`` (L, 10), the Jacobian ``∂π/∂η`` (L, 10, 10) with
``jacobian[k, i, j] = ∂φ_i/∂η_j`` of link ``k``.
"""

from __future__ import annotations

import math

import numpy as np

from ..kernels import kernel
from .pseudo_inertia import parameters_of_pseudo_inertia_of_link, pseudo_inertia_of_link

#: (row, column) of U moved by η₁..η₉ (η₀ = α scales all of U).
_ENTRY_ROWS = (0, 1, 2, 0, 1, 0, 0, 1, 2)
_ENTRY_COLS = (0, 1, 2, 1, 2, 2, 3, 3, 3)


@kernel
def _upper_factor(eta, U):
    """``U(η)`` of one link (4, 4)."""
    scale = math.exp(eta[0])
    for i in range(4):
        for j in range(4):
            U[i, j] = 0.0
    U[0, 0] = scale * math.exp(eta[1])
    U[1, 1] = scale * math.exp(eta[2])
    U[2, 2] = scale * math.exp(eta[3])
    U[0, 1] = scale * eta[4]
    U[1, 2] = scale * eta[5]
    U[0, 2] = scale * eta[6]
    U[0, 3] = scale * eta[7]
    U[1, 3] = scale * eta[8]
    U[2, 3] = scale * eta[9]
    U[3, 3] = scale


@kernel
def _gram(U, J):
    """``J = U Uᵀ`` for an upper-triangular ``U`` (4, 4)."""
    for i in range(4):
        for j in range(i, 4):
            total = 0.0
            for k in range(j, 4):
                total += U[i, k] * U[j, k]
            J[i, j] = total
            J[j, i] = total


@kernel
def log_cholesky_parameters_into(eta, phi, U, J):
    """``φ[k] = π(η[k])`` for every link: ``eta``, ``phi`` (L, 10); ``U``, ``J``
    (4, 4) work (the per-cycle form: no allocation)."""
    for k in range(eta.shape[0]):
        _upper_factor(eta[k], U)
        _gram(U, J)
        parameters_of_pseudo_inertia_of_link(J, phi[k])


@kernel
def log_cholesky_parameters(eta, phi):
    """``φ[k] = π(η[k])`` for every link: ``eta``, ``phi`` (L, 10)."""
    log_cholesky_parameters_into(eta, phi, np.empty((4, 4)), np.empty((4, 4)))


@kernel
def log_cholesky_jacobian(eta, jacobian):
    """``jacobian[k] = ∂π/∂η`` at ``η[k]`` (10 × 10, row ``i`` = ``φ_i``): ``eta``
    (L, 10), ``jacobian`` (L, 10, 10).

    ``∂J/∂α = 2 J``; every other ``η_j`` moves one entry ``U_rc`` (by ``v =
    ∂U_rc/∂η_j``), so ``∂J/∂η_j = v (e_r U_cᵀ + U_c e_rᵀ)`` with ``U_c`` the
    column ``c`` of ``U``; ``φ`` is linear in ``J``.
    """
    U = np.empty((4, 4))
    J = np.empty((4, 4))
    dJ = np.empty((4, 4))
    column = np.empty(10)
    for k in range(eta.shape[0]):
        _upper_factor(eta[k], U)
        _gram(U, J)
        parameters_of_pseudo_inertia_of_link(J, column)
        for i in range(10):
            jacobian[k, i, 0] = 2.0 * column[i]
        for j in range(1, 10):
            r = _ENTRY_ROWS[j - 1]
            c = _ENTRY_COLS[j - 1]
            v = U[r, c] if j <= 3 else U[3, 3]  # d_j: ∂(e^α e^d)/∂d; s, t: e^α
            for a in range(4):
                for b in range(4):
                    dJ[a, b] = 0.0
            for a in range(4):
                dJ[r, a] += v * U[a, c]
                dJ[a, r] += v * U[a, c]
            parameters_of_pseudo_inertia_of_link(dJ, column)
            for i in range(10):
                jacobian[k, i, j] = column[i]


@kernel
def log_cholesky_factor(eta, U):
    """``U(η)`` of one link: ``eta`` (10,), ``U`` (4, 4) upper triangular."""
    _upper_factor(eta, U)


@kernel
def log_cholesky_pullback(U, W, g_phi, out):
    """``out = (∂π/∂η)ᵀ g`` (10,) of one link: a gradient ``g`` over ``φ`` pulled
    back to ``η``, without the Jacobian.

    ``U = U(η)`` (:func:`log_cholesky_factor`), ``W`` (4, 4) the adjoint of ``g``
    (:func:`~.pseudo_inertia.pseudo_inertia_adjoint`), ``g_phi = g · φ`` at
    ``φ = π(η)``. With ``∂J/∂α = 2J`` and ``∂J/∂η_j = v (e_r U_cᵀ + U_c e_rᵀ)``
    (:func:`log_cholesky_jacobian`): ``out_0 = 2 g·φ``, ``out_j = 2 v (W U)_rc``.
    """
    out[0] = 2.0 * g_phi
    for j in range(1, 10):
        r = _ENTRY_ROWS[j - 1]
        c = _ENTRY_COLS[j - 1]
        v = U[r, c] if j <= 3 else U[3, 3]
        total = 0.0
        for k in range(c + 1):  # U is upper triangular: U[k, c] = 0 for k > c
            total += W[r, k] * U[k, c]
        out[j] = 2.0 * v * total


@kernel
def log_cholesky_coordinates(phi, eta):
    """``η[k] = π⁻¹(φ[k])`` for every link: ``phi``, ``eta`` (L, 10).

    Returns the index of the first link whose ``J(φ)`` is not positive
    definite (not a physical body; its ``η`` row is NaN), or -1.
    """
    J = np.empty((4, 4))
    U = np.empty((4, 4))
    failed = -1
    for k in range(phi.shape[0]):
        pseudo_inertia_of_link(phi[k], J)
        ok = True
        for i in range(4):
            for j in range(4):
                U[i, j] = 0.0
        for j in range(3, -1, -1):  # J = U Uᵀ, columns of U from the last one
            d = J[j, j]
            for m in range(j + 1, 4):
                d -= U[j, m] * U[j, m]
            if not d > 0.0:
                ok = False
                break
            U[j, j] = math.sqrt(d)
            for i in range(j):
                s = J[i, j]
                for m in range(j + 1, 4):
                    s -= U[i, m] * U[j, m]
                U[i, j] = s / U[j, j]
        if not ok:
            for i in range(10):
                eta[k, i] = math.nan
            if failed < 0:
                failed = k
            continue
        scale = U[3, 3]
        eta[k, 0] = math.log(scale)
        eta[k, 1] = math.log(U[0, 0] / scale)
        eta[k, 2] = math.log(U[1, 1] / scale)
        eta[k, 3] = math.log(U[2, 2] / scale)
        eta[k, 4] = U[0, 1] / scale
        eta[k, 5] = U[1, 2] / scale
        eta[k, 6] = U[0, 2] / scale
        eta[k, 7] = U[0, 3] / scale
        eta[k, 8] = U[1, 3] / scale
        eta[k, 9] = U[2, 3] / scale
    return failed


__all__ = [
    "log_cholesky_coordinates",
    "log_cholesky_factor",
    "log_cholesky_jacobian",
    "log_cholesky_parameters",
    "log_cholesky_parameters_into",
    "log_cholesky_pullback",
]
