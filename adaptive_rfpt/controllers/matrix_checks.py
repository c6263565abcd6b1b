"""Small symmetric-matrix laws for the inertia safeguard, written out (docs/method.md §9).

Written as loops rather than NumPy's ``linalg``: numba's ``np.linalg`` needs
SciPy, and LAPACK's blocked sums would differ from the plain-Python run. They
run at the safeguard's checks only; the long ones are called, not compiled
into their callers.
"""

from __future__ import annotations

import math

from ..kernels import kernel


@kernel(inline=False)
def model_inertia(B, theta, H):
    """``H = sym(B @ Θ)``: the model's inertia matrix from the inertia basis ``B``
    (n, n, dim), symmetrised ``½(A + Aᵀ)``; ``H`` (n, n)."""
    n, _, p = B.shape
    for i in range(n):
        for j in range(n):
            acc = 0.0
            for k in range(p):
                acc += B[i, j, k] * theta[k]
            H[i, j] = acc
    for i in range(n):
        for j in range(i):
            s = 0.5 * (H[i, j] + H[j, i])
            H[i, j] = s
            H[j, i] = s


@kernel
def cholesky_succeeds(A, shift, L):
    """Whether ``A − shift·I`` (n, n, symmetric) is positive definite: its Cholesky
    factor exists (written into the lower triangle of ``L``). Not a number
    anywhere counts as not positive definite."""
    n = A.shape[0]
    for j in range(n):
        s = A[j, j] - shift
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            return False
        d = math.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / d
    return True


@kernel(inline=False)
def smallest_eigenvalue(A, L):
    """The smallest eigenvalue of the symmetric ``A`` (n, n): the largest shift ``x``
    for which ``A − x I`` is positive definite, found by bisection between the
    Gershgorin bounds to a relative width of 1e-14 (or 1e-16 ‖A‖); ``L``: work."""
    n = A.shape[0]
    lo = math.inf  # Gershgorin: A − lo I is positive semi-definite
    hi = math.inf  # the smallest diagonal entry: λ_min <= hi
    norm = 0.0  # a bound on ‖A‖
    for i in range(n):
        r = 0.0
        for j in range(n):
            if j != i:
                r += abs(A[i, j])
        lo = min(lo, A[i, i] - r)
        hi = min(hi, A[i, i])
        norm = max(norm, abs(A[i, i]) + r)
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return math.nan
    for _ in range(200):
        width = hi - lo
        if width <= 1e-14 * max(abs(lo), abs(hi)) or width <= 1e-16 * norm:
            break
        mid = 0.5 * (lo + hi)
        if cholesky_succeeds(A, mid, L):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


__all__ = ["cholesky_succeeds", "model_inertia", "smallest_eigenvalue"]
