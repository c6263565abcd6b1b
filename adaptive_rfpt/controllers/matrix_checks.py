"""Small symmetric-matrix laws for the inertia safeguard, written out (docs/method.md §9).

Written as loops rather than NumPy's ``linalg``: numba's ``np.linalg`` needs
SciPy, and LAPACK's blocked sums would differ from the plain-Python run. They
run at the safeguard's checks only; the long ones are called, not compiled
into their callers.
"""

from __future__ import annotations

import math

import numpy as np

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
def smallest_eigenvalue(A, W):
    """The smallest eigenvalue of the symmetric ``A`` (n, n), ``W`` (n, n) work.

    Householder reduction to a tridiagonal matrix (the same eigenvalues), then
    bisection on the count of eigenvalues below a shift (the Sturm sequence of
    the LDLᵀ pivots) between the tridiagonal's Gershgorin bounds, to a width of
    1e-14 of the bounds' magnitude.
    """
    n = A.shape[0]
    for i in range(n):
        for j in range(n):
            W[i, j] = A[i, j]
    p = np.empty(n)
    for k in range(n - 2):
        sigma = 0.0
        for i in range(k + 1, n):
            sigma += W[i, k] * W[i, k]
        sigma = math.sqrt(sigma)
        if sigma == 0.0:
            continue
        x0 = W[k + 1, k]
        alpha = -sigma if x0 > 0.0 else sigma
        # v = x − alpha e_1, kept in the column below the diagonal; h = vᵀv / 2
        W[k + 1, k] = x0 - alpha
        h = sigma * (sigma + abs(x0))
        for i in range(k + 1, n):  # p = A' v / h
            acc = 0.0
            for j in range(k + 1, n):
                acc += W[i, j] * W[j, k]
            p[i] = acc / h
        c = 0.0
        for i in range(k + 1, n):
            c += W[i, k] * p[i]
        c = c / (2.0 * h)
        for i in range(k + 1, n):  # q = p − c v
            p[i] = p[i] - c * W[i, k]
        for i in range(k + 1, n):  # A' −= v qᵀ + q vᵀ
            for j in range(k + 1, n):
                W[i, j] -= W[i, k] * p[j] + p[i] * W[j, k]
        W[k + 1, k] = alpha
    # the tridiagonal: diagonal W[i, i], off-diagonal W[i + 1, i]
    lo = math.inf
    hi = -math.inf
    for i in range(n):
        r = 0.0
        if i > 0:
            r += abs(W[i, i - 1])
        if i < n - 1:
            r += abs(W[i + 1, i])
        lo = min(lo, W[i, i] - r)
        hi = max(hi, W[i, i] + r)
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return math.nan
    scale = max(abs(lo), abs(hi))
    pivmin = 1e-300
    for _ in range(200):
        if hi - lo <= 1e-14 * scale:
            break
        mid = 0.5 * (lo + hi)
        below = False  # any eigenvalue below mid (a negative LDLᵀ pivot)
        q = W[0, 0] - mid
        for i in range(n):
            if i > 0:
                if abs(q) < pivmin:
                    q = -pivmin
                e = W[i, i - 1]
                q = W[i, i] - mid - e * e / q
            if q < 0.0:
                below = True
                break
        if below:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


__all__ = ["cholesky_succeeds", "model_inertia", "smallest_eigenvalue"]
