"""The least-squares gain ``P`` of the composite law (docs/method.md §18).

``Ṗ = β(t) P − P Wᵀ W P`` with bounded-gain forgetting
``β = β0 max(0, 1 − ‖P‖ / k0)``, ``‖P‖ = tr(P) / dim`` (the mean eigenvalue),
discretised in the information form ``P⁻¹_{k+1} = (1 − β δt) P⁻¹_k + δt WᵀW``
and applied with the matrix-inversion lemma (:func:`gain_update`); every
``gain_check`` cycles :func:`gain_floor` lifts the spectrum to the floor.
The small dense laws (:func:`cholesky`, :func:`cholesky_solve`,
:func:`smallest_eigenvalue`) are written out, so that the compiled and the
plain-Python cycle give the same numbers.
"""

from __future__ import annotations

import math

from ..kernels import kernel

#: Inverse-iteration steps of :func:`smallest_eigenvalue`.
INVERSE_ITERATIONS = 30


@kernel
def cholesky(A, L):
    """``A = L Lᵀ`` (lower ``L``, (m, m)); returns False (``L`` partial) unless ``A`` is
    positive definite. Only the lower triangle of ``A`` is read."""
    m = A.shape[0]
    for j in range(m):
        d = A[j, j]
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if not (d > 0.0) or not math.isfinite(d):
            return False
        d = math.sqrt(d)
        L[j, j] = d
        for i in range(j + 1, m):
            x = A[i, j]
            for k in range(j):
                x -= L[i, k] * L[j, k]
            L[i, j] = x / d
        for i in range(j):
            L[i, j] = 0.0
    return True


@kernel
def cholesky_solve(L, x):
    """``x ← (L Lᵀ)⁻¹ x`` in place (``x`` (m,))."""
    m = L.shape[0]
    for i in range(m):
        acc = x[i]
        for k in range(i):
            acc -= L[i, k] * x[k]
        x[i] = acc / L[i, i]
    for i in range(m - 1, -1, -1):
        acc = x[i]
        for k in range(i + 1, m):
            acc -= L[k, i] * x[k]
        x[i] = acc / L[i, i]


@kernel
def smallest_eigenvalue(A, L, x):
    """An estimate of ``λ_min(A)`` of a symmetric ``A`` (m, m): inverse iteration with
    its Cholesky factor into ``L`` (work), ``x`` (m,) work. 0 when ``A`` is not
    positive definite (a rank-deficient stack)."""
    m = A.shape[0]
    if m == 0:
        return 0.0
    if not cholesky(A, L):
        return 0.0
    for i in range(m):
        x[i] = 1.0 + 0.01 * i  # not orthogonal to any eigenvector in practice
    lam = 0.0
    for _ in range(INVERSE_ITERATIONS):
        norm = 0.0
        for i in range(m):
            norm += x[i] * x[i]
        norm = math.sqrt(norm)
        for i in range(m):
            x[i] = x[i] / norm
        cholesky_solve(L, x)
        # Rayleigh quotient of A⁻¹ at the normalised previous x: xᵀ A⁻¹ x.
        lam = 0.0
        for i in range(m):
            lam += x[i] * x[i]
        lam = math.sqrt(lam)
    return 1.0 / lam if lam > 0.0 else 0.0


@kernel
def gain_norm(P):
    """``‖P‖ = tr(P) / dim``: the mean eigenvalue, the norm of the bounded-gain forgetting."""
    m = P.shape[0]
    t = 0.0
    for i in range(m):
        t += P[i, i]
    return t / m if m else 0.0


@kernel
def gain_update(P, W, dt, forgetting, bound, K, M, L, X):
    """One step of the least-squares gain (docs/method.md §18): with
    ``β = forgetting · max(0, 1 − ‖P‖ / bound)`` and ``Q = P / (1 − β δt)``,

        P ← Q − Q Wᵀ (1/δt + W Q Wᵀ)⁻¹ W Q    (= ((1 − β δt) P⁻¹ + δt WᵀW)⁻¹),

    then symmetrised. ``W`` (n, dim); work ``K`` (dim, n), ``M``, ``L`` (n, n),
    ``X`` (n, dim). Returns False (``P`` unchanged) when ``1/δt + W Q Wᵀ`` is not
    positive definite (a non-finite ``W``)."""
    dim = P.shape[0]
    n = W.shape[0]
    beta = forgetting * max(0.0, 1.0 - gain_norm(P) / bound)
    scale = 1.0 / (1.0 - beta * dt)
    for a in range(dim):  # K = Q Wᵀ
        for i in range(n):
            acc = 0.0
            for b in range(dim):
                acc += P[a, b] * W[i, b]
            K[a, i] = scale * acc
    for i in range(n):  # M = 1/δt + W K
        for j in range(i + 1):
            acc = 0.0
            for b in range(dim):
                acc += W[i, b] * K[b, j]
            M[i, j] = acc
            M[j, i] = acc
        M[i, i] += 1.0 / dt
    if not cholesky(M, L):
        return False
    for b in range(dim):  # X = M⁻¹ Kᵀ, column by column
        for i in range(n):
            X[i, b] = K[b, i]
    for i in range(n):  # forward
        for b in range(dim):
            acc = X[i, b]
            for k in range(i):
                acc -= L[i, k] * X[k, b]
            X[i, b] = acc / L[i, i]
    for i in range(n - 1, -1, -1):  # backward
        for b in range(dim):
            acc = X[i, b]
            for k in range(i + 1, n):
                acc -= L[k, i] * X[k, b]
            X[i, b] = acc / L[i, i]
    for a in range(dim):
        for b in range(a, dim):
            acc = 0.0
            for i in range(n):
                acc += K[a, i] * X[i, b]
            x = 0.5 * scale * (P[a, b] + P[b, a]) - acc
            P[a, b] = x
            P[b, a] = x
    return True


@kernel
def gain_floor(P, floor, L, x):
    """Lift the spectrum of ``P`` to ``floor``: ``P += (floor − λ_min) I`` when
    ``λ_min(P) < floor`` (the eigenvectors stay). Returns ``λ_min`` before (0 when
    ``P`` is not positive definite); ``L`` (dim, dim), ``x`` (dim,) work."""
    lam = smallest_eigenvalue(P, L, x)
    if lam < floor:
        for i in range(P.shape[0]):
            P[i, i] += floor - lam
    return lam


__all__ = ["cholesky", "cholesky_solve", "gain_floor", "gain_norm", "gain_update",
           "smallest_eigenvalue"]
