"""Small symmetric matrices (the links' 4 × 4 pseudo-inertias) as compiled kernels.

Cyclic Jacobi eigen-decomposition, the square root and exponential of a
symmetric matrix through it, the exponential-map step
``J ← J^½ exp(δ J^½ G J^½) J^½`` that keeps ``J`` positive definite; the
smallest eigenvalue alone (Householder tridiagonalisation and bisection: the
inertia safeguard's, docs/method.md §9; the links' ``J`` take theirs from the
Jacobi decomposition, relatively accurate on their scale-separated spectra);
a Cholesky factorisation of ``A − shift·I`` (the safeguard's test of
definiteness) with the inverse of a positive-definite matrix.

Every function is an :func:`~adaptive_rfpt.kernels.kernel` (plain loops,
``math.sqrt`` / ``math.exp``, no ``np.linalg``, no BLAS), so it gives the same
numbers compiled and as plain Python. Arguments are arrays and scalars;
results go into output arrays given by the caller. Shapes: ``(n, n)`` for one
matrix (any small ``n``; 4 for a pseudo-inertia), ``(L, 4, 4)`` for one per link.
"""

from __future__ import annotations

import math

import numpy as np

from ..kernels import kernel

#: Most Jacobi sweeps (a 4 × 4 matrix converges in 5-8; the bound only
#: guards against a non-finite input).
JACOBI_MAX_SWEEPS = 60


@kernel
def symmetric_eigen(A, w, V):
    """Eigen-decomposition ``A = V diag(w) Vᵀ`` of the symmetric part of ``A``
    (n × n) by cyclic Jacobi rotations: ``w`` (n,) ascending, ``V`` (n, n)
    orthogonal, eigenvectors in its columns. Returns the number of sweeps."""
    n = A.shape[0]
    a = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            a[i, j] = 0.5 * (A[i, j] + A[j, i])
            V[i, j] = 1.0 if i == j else 0.0
    sweeps = 0
    while sweeps < JACOBI_MAX_SWEEPS:
        rotated = False
        for p in range(n - 1):
            for q in range(p + 1, n):
                apq = a[p, q]
                if apq == 0.0:
                    continue
                g = 100.0 * abs(apq)
                if abs(a[p, p]) + g == abs(a[p, p]) and abs(a[q, q]) + g == abs(a[q, q]):
                    a[p, q] = 0.0  # below the rounding of both diagonal entries
                    a[q, p] = 0.0
                    continue
                rotated = True
                theta = (a[q, q] - a[p, p]) / (2.0 * apq)
                if abs(theta) > 1e150:
                    t = 0.5 / theta
                else:
                    t = 1.0 / (abs(theta) + math.sqrt(theta * theta + 1.0))
                    if theta < 0.0:
                        t = -t
                c = 1.0 / math.sqrt(t * t + 1.0)
                s = t * c
                for k in range(n):  # A P
                    akp = a[k, p]
                    akq = a[k, q]
                    a[k, p] = c * akp - s * akq
                    a[k, q] = s * akp + c * akq
                for k in range(n):  # Pᵀ (A P)
                    apk = a[p, k]
                    aqk = a[q, k]
                    a[p, k] = c * apk - s * aqk
                    a[q, k] = s * apk + c * aqk
                a[p, q] = 0.0
                a[q, p] = 0.0
                for k in range(n):  # V P
                    vkp = V[k, p]
                    vkq = V[k, q]
                    V[k, p] = c * vkp - s * vkq
                    V[k, q] = s * vkp + c * vkq
        if not rotated:
            break
        sweeps += 1
    for i in range(n):
        w[i] = a[i, i]
    for i in range(1, n):  # insertion sort, ascending, columns of V along
        j = i
        while j > 0 and w[j - 1] > w[j]:
            w[j - 1], w[j] = w[j], w[j - 1]
            for k in range(n):
                V[k, j - 1], V[k, j] = V[k, j], V[k, j - 1]
            j -= 1
    return sweeps


@kernel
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


@kernel
def smallest_eigenvalues(J, out):
    """``out[k]``: the smallest eigenvalue of the symmetric part of ``J[k]``, ``J``
    (L, n, n), ``out`` (L,); from the Jacobi decomposition, whose small
    eigenvalues keep their relative accuracy on the scale-separated pseudo-inertias
    (cond(J) up to ~1e17): the bisection of :func:`smallest_eigenvalue` resolves
    ``λ_min`` to ~1e-14 λ_max only."""
    n = J.shape[1]
    w = np.empty(n)
    V = np.empty((n, n))
    for k in range(J.shape[0]):
        symmetric_eigen(J[k], w, V)
        out[k] = w[0]


@kernel
def _compose(V, f, out):
    """``out = V diag(f) Vᵀ`` (exactly symmetric)."""
    n = V.shape[0]
    for i in range(n):
        for j in range(i, n):
            total = 0.0
            for k in range(n):
                total += V[i, k] * f[k] * V[j, k]
            out[i, j] = total
            out[j, i] = total


@kernel
def symmetric_exp(A, out):
    """``out = exp(A)`` of the symmetric part of ``A`` (n × n): positive definite."""
    n = A.shape[0]
    w = np.empty(n)
    V = np.empty((n, n))
    symmetric_eigen(A, w, V)
    for i in range(n):
        w[i] = math.exp(w[i])
    _compose(V, w, out)


@kernel
def symmetric_sqrt(A, out):
    """``out = A^½`` of a positive-definite ``A`` (n × n); returns False (and
    leaves ``out`` undefined) if an eigenvalue of ``A`` is not positive."""
    n = A.shape[0]
    w = np.empty(n)
    V = np.empty((n, n))
    symmetric_eigen(A, w, V)
    if not w[0] > 0.0:
        return False
    for i in range(n):
        w[i] = math.sqrt(w[i])
    _compose(V, w, out)
    return True


@kernel
def matrix_product(A, B, out):
    """``out = A B`` of square ``A, B`` (n × n), each entry summed over ``k`` in order."""
    n = A.shape[0]
    for i in range(n):
        for j in range(n):
            total = 0.0
            for k in range(n):
                total += A[i, k] * B[k, j]
            out[i, j] = total


@kernel
def _sandwich(S, M, out):
    """``out = S M S`` for symmetric ``S`` and ``M``, symmetrised."""
    n = S.shape[0]
    SM = np.empty((n, n))
    matrix_product(S, M, SM)
    matrix_product(SM, S, out)
    for i in range(n):
        for j in range(i + 1, n):
            mean = 0.5 * (out[i, j] + out[j, i])
            out[i, j] = mean
            out[j, i] = mean


@kernel
def exponential_map_step(J, G, delta, out):
    """``out[k] = J^½ exp(δ J^½ G J^½) J^½`` for each link ``k``.

    ``J`` (L, n, n) positive definite, ``G`` (L, n, n) symmetric (a gradient
    in the pseudo-inertia's coordinates), ``delta`` the step (scalar).
    To first order ``out = J + δ J G J``: the natural-gradient step of the
    log-det divergence, which stays positive definite for any ``δ G`` (a
    congruence of the positive-definite ``exp``). Returns the index of the
    first ``J[k]`` that is not positive definite (its ``out[k]`` is a copy of
    ``J[k]``), or -1.
    """
    n = J.shape[1]
    S = np.empty((n, n))
    M = np.empty((n, n))
    E = np.empty((n, n))
    failed = -1
    for k in range(J.shape[0]):
        if not symmetric_sqrt(J[k], S):
            for i in range(n):
                for j in range(n):
                    out[k, i, j] = J[k, i, j]
            if failed < 0:
                failed = k
            continue
        _sandwich(S, G[k], M)
        for i in range(n):
            for j in range(n):
                M[i, j] *= delta
        symmetric_exp(M, E)
        _sandwich(S, E, out[k])
    return failed


@kernel
def cholesky(A, shift, L):
    """Whether ``A − shift·I`` (n, n, symmetric, its lower triangle read) is positive
    definite: its Cholesky factor exists, written into the lower triangle of ``L``
    (the strict upper triangle is left as it was). Not a number anywhere counts
    as not positive definite."""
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


@kernel
def spd_inverse(A, out):
    """``out = A⁻¹`` of a positive-definite ``A`` (n × n) through its Cholesky
    factor (exactly symmetric); returns False if ``A`` is not positive definite."""
    n = A.shape[0]
    L = np.empty((n, n))
    if not cholesky(A, 0.0, L):
        return False
    inv = np.zeros((n, n))  # L⁻¹, lower triangular, by forward substitution
    for j in range(n):
        inv[j, j] = 1.0 / L[j, j]
        for i in range(j + 1, n):
            s = 0.0
            for k in range(j, i):
                s -= L[i, k] * inv[k, j]
            inv[i, j] = s / L[i, i]
    for i in range(n):  # A⁻¹ = L⁻ᵀ L⁻¹
        for j in range(i, n):
            total = 0.0
            for k in range(j, n):
                total += inv[k, i] * inv[k, j]
            out[i, j] = total
            out[j, i] = total
    return True


__all__ = [
    "JACOBI_MAX_SWEEPS",
    "cholesky",
    "exponential_map_step",
    "matrix_product",
    "smallest_eigenvalue",
    "smallest_eigenvalues",
    "spd_inverse",
    "symmetric_eigen",
    "symmetric_exp",
    "symmetric_sqrt",
]
