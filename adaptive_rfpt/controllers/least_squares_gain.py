"""The least-squares gain ``P`` of the composite law (docs/method.md §18).

``Ṗ = β(t) P − P Wᵀ W P`` with bounded-gain forgetting
``β = β0 max(0, 1 − ‖P‖ / k0)``, ``‖P‖ = tr(P) / dim`` (the mean eigenvalue),
discretised in the information form ``P⁻¹_{k+1} = (1 − β δt) P⁻¹_k + δt WᵀW``
and applied with the matrix-inversion lemma (:func:`gain_update`); every
``gain_check`` cycles :func:`gain_floor` lifts the spectrum to the floor.
The Cholesky factor and the smallest eigenvalue are the package's one
implementation (:mod:`adaptive_rfpt.dynamics.symmetric_matrices`, plain numpy
kernels); :func:`cholesky_solve` solves with that factor.
"""

from __future__ import annotations

import numpy as np

from ..dynamics.symmetric_matrices import cholesky, smallest_eigenvalue
from ..kernels import kernel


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
def gain_norm(P):
    """``‖P‖ = tr(P) / dim``: the mean eigenvalue, the norm of the bounded-gain forgetting."""
    m = P.shape[0]
    t = 0.0
    for i in range(m):
        t += P[i, i]
    return t / m if m else 0.0


@kernel
def _solve_row(X, L, i, forward):
    """Row ``i`` of a triangular solve with the factor ``L`` (n, n), in place on ``X``
    (n, dim): ``X_i ← (X_i − Σ_k l_k X_k) / L_ii`` over the rows already solved, ``k
    < i`` with ``l_k = L[i, k]`` (forward, ``L``) or ``k > i`` with ``L[k, i]`` (backward,
    ``Lᵀ``), the ``k`` in increasing order."""
    Xi = X[i]
    dim = X.shape[1]
    start, stop = (0, i) if forward else (i + 1, X.shape[0])
    for k in range(start, stop):
        l = L[i, k] if forward else L[k, i]  # noqa: E741
        Xk = X[k]
        for b in range(dim):
            Xi[b] -= l * Xk[b]
    d = L[i, i]
    for b in range(dim):
        Xi[b] = Xi[b] / d


@kernel
def gain_update(P, W, dt, forgetting, bound, K, M, L, X, work):
    """One step of the least-squares gain (docs/method.md §18): with
    ``β = forgetting · max(0, 1 − ‖P‖ / bound)`` and ``Q = P / (1 − β δt)``,

        P ← Q − Q Wᵀ (1/δt + W Q Wᵀ)⁻¹ W Q    (= ((1 − β δt) P⁻¹ + δt WᵀW)⁻¹),

    then symmetrised. ``P`` (dim, dim) symmetric, ``W`` (n, dim); work ``K`` (n, dim)
    (``W Q``), ``M``, ``L`` (n, n), ``X`` (n, dim), ``work`` (dim,). Returns False
    (``P`` unchanged) when ``1/δt + W Q Wᵀ`` is not positive definite (a non-finite
    ``W``).

    Each product runs with its innermost loop over independent entries of one
    contiguous row (``y += a x``), so that the compiler vectorises it; every entry
    is still the sum of its terms in the order of the plain formula, so the numbers
    are those of the entry-by-entry dot products. The zero entries of ``W`` (a row of
    a tree's regressor is zero for the links off its joint's subtree: 80-90 % of the
    entries on the big robots) are skipped, which changes no sum but the sign of a
    zero."""
    dim = P.shape[0]
    n = W.shape[0]
    beta = forgetting * max(0.0, 1.0 - gain_norm(P) / bound)
    scale = 1.0 / (1.0 - beta * dt)
    for i in range(n):  # K = W P (= (P Wᵀ)ᵀ, P symmetric), each entry summed over b
        Ki = K[i]
        for a in range(dim):
            Ki[a] = 0.0
        for b in range(dim):
            w = W[i, b]
            if w == 0.0:  # a regressor row is zero off its joint's subtree: skip
                continue
            Pb = P[b]
            for a in range(dim):
                Ki[a] += w * Pb[a]
        for a in range(dim):
            Ki[a] = scale * Ki[a]
    for i in range(n):  # M = 1/δt + W Kᵀ
        for j in range(i + 1):
            acc = 0.0
            for b in range(dim):
                w = W[i, b]
                if w != 0.0:
                    acc += w * K[j, b]
            M[i, j] = acc
            M[j, i] = acc
        M[i, i] += 1.0 / dt
    if not cholesky(M, 0.0, L):
        return False
    for i in range(n):  # X = M⁻¹ K: forward, then backward, row by row
        for b in range(dim):
            X[i, b] = K[i, b]
        _solve_row(X, L, i, True)
    for i in range(n - 1, -1, -1):
        _solve_row(X, L, i, False)
    for a in range(dim):  # P ← sym(Q) − Kᵀ X, the upper triangle row by row, mirrored
        # Views that start at column a: their indices count from 0, so the compiler
        # needs no negative-index wraparound and vectorises (3× at 48 × 310).
        m = dim - a
        wa = work[a:]
        for c in range(m):
            wa[c] = 0.0
        for i in range(n):
            k = K[i, a]
            Xa = X[i, a:]
            for c in range(m):
                wa[c] += k * Xa[c]
        Pa = P[a, a:]
        for c in range(m):
            x = 0.5 * scale * (Pa[c] + P[a + c, a]) - wa[c]
            Pa[c] = x
            P[a + c, a] = x
    return True


@kernel
def gain_floor(P, floor, L, x):
    """Lift the spectrum of ``P`` to ``floor``: ``P += (floor − λ_min) I`` when
    ``λ_min(P) < floor`` (the eigenvectors stay). Returns ``λ_min`` before (below 0
    when ``P`` is not positive definite); ``L`` (dim, dim) work, ``x`` unused."""
    lam = smallest_eigenvalue(P, L)
    if lam < floor:
        for i in range(P.shape[0]):
            P[i, i] += floor - lam
    return lam


def gain_shape(scales: np.ndarray | None, dim: int, floor: float = 1e-6) -> np.ndarray:
    """The diagonal of the composite law's ``P(0) / gain_start`` (dim,): ``s_i²``
    normalised to a mean of 1 over the parameters with a scale, each at least
    ``floor²`` times the largest; 1 for the others (and all of them when ``scales``
    is None). So ``tr P(0) / dim = gain_start`` where every parameter has a scale."""
    shape = np.ones(dim)
    if scales is None:
        return shape
    s = np.asarray(scales, dtype=float)
    known = np.isfinite(s)
    if not known.any() or not np.any(s[known] > 0.0):
        return shape
    s2 = np.maximum(s[known], floor * s[known].max()) ** 2
    shape[known] = s2 / s2.mean()
    return shape


__all__ = ["cholesky_solve", "gain_floor", "gain_norm", "gain_shape", "gain_update"]
