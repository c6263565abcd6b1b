"""The controller's model inertia ``H^(q) = sym(B(q) Θ^)`` and its smallest
eigenvalue (docs/method.md §9): the inertia safeguard's matrix, and the
``min_eig_H_hat`` of the run diagnostics and of a sweep's table.

Written as loops rather than NumPy's ``linalg``: numba's ``np.linalg`` needs
SciPy, and LAPACK's blocked sums would differ from the plain-Python run. The
eigenvalue and Cholesky routines are those of
:mod:`adaptive_rfpt.dynamics.symmetric_matrices`.
"""

from __future__ import annotations

import math

import numpy as np

from ..dynamics.inertia_basis import sparse_model_inertia
from ..dynamics.symmetric_matrices import smallest_eigenvalue
from ..kernels import as_array, kernel


@kernel
def model_inertia(B, theta, H):
    """``H = sym(B Θ)``: the model's inertia matrix from the inertia basis ``B`` (the
    :data:`~adaptive_rfpt.dynamics.inertia_basis.InertiaBasisArrays` of a space's
    :class:`~adaptive_rfpt.dynamics.inertia_basis.InertiaBasis`), symmetrised
    ``½(A + Aᵀ)``; ``H`` (n, n)."""
    sparse_model_inertia(B, theta, H)


def min_eig_model_inertia(space, q: np.ndarray, theta: np.ndarray) -> float:
    """``λ_min(sym H^(q))`` of the controller's model inertia ``H^(q) = B(q) Θ^`` for
    the estimate ``theta`` (dim,) at ``q`` (n,), with ``B`` the parameter space's
    inertia basis (docs/method.md §9) [kg m², kg]; NaN if ``q``, ``theta`` or
    ``H^`` is not finite."""
    q, theta = as_array(q), as_array(theta)
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(theta))):
        return math.nan
    basis = space.inertia_basis_at(q)
    n = basis.n
    H = np.empty((n, n))
    model_inertia(basis.kernel_data, theta, H)
    if not np.all(np.isfinite(H)):
        return math.nan
    return float(smallest_eigenvalue(H, np.empty((n, n))))


__all__ = ["min_eig_model_inertia", "model_inertia"]
