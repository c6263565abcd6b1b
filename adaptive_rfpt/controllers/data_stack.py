"""The memory of data of the composite law: concurrent learning (docs/method.md §18).

A stack of ``history`` filtered samples ``(W_j, τ_f,j)`` (each (n, dim), (n,))
with their sums ``A = Σ W_jᵀ W_j`` and ``b = Σ W_jᵀ τ_f,j``. Every
``select_every`` cycles the current sample is offered (:func:`stack_offer`):
it fills an empty place, else it replaces the sample whose replacement gives
the largest ``λ_min(A)`` if that is larger than the stack's own (the
singular-value-maximising selection of Chowdhary and Johnson 2011). The
stack's step (:func:`stack_step`) is the implicit Euler step over the
selection period ``h`` of ``dΘ^/dt = P (b − A Θ^)``: with ``P = L Lᵀ``,
``Δ = L (1 + h Lᵀ A L)⁻¹ h Lᵀ (b − A Θ^)``, stable for every ``h``: the residual
:func:`stack_residual`, the step :func:`stack_implicit_step` given ``(A, r)``. In
the log-Cholesky coordinates the memory keeps base-parameter samples and steps the
composite law's own estimate over the base parameters, as in the base space
(docs/method.md §18).
"""

from __future__ import annotations

from ..dynamics.symmetric_matrices import cholesky, smallest_eigenvalue
from ..kernels import kernel
from .least_squares_gain import cholesky_solve


@kernel
def _add_outer(A, b, W, tau, sign):
    """``A += sign WᵀW``, ``b += sign Wᵀ τ``."""
    n, dim = W.shape
    for a in range(dim):
        acc = 0.0
        for i in range(n):
            acc += W[i, a] * tau[i]
        b[a] += sign * acc
        for c in range(a, dim):
            acc = 0.0
            for i in range(n):
                acc += W[i, a] * W[i, c]
            A[a, c] += sign * acc
            if c != a:
                A[c, a] = A[a, c]


@kernel
def stack_offer(SW, Stau, count, A, b, W, tau, trial, L, x, lam):
    """Offer the sample ``W`` (n, dim), ``tau`` (n,) to the stack ``SW`` (h, n, dim),
    ``Stau`` (h, n) holding ``count`` samples, sums ``A`` (dim, dim), ``b`` (dim,)
    and the current ``λ_min(A)`` ``lam``. Returns ``(count, λ_min, kept)``;
    ``trial`` (dim, dim), ``L`` (dim, dim), ``x`` (dim,) work."""
    h = SW.shape[0]
    n, dim = W.shape
    if h == 0:
        return count, lam, False
    if count < h:
        for i in range(n):
            Stau[count, i] = tau[i]
            for a in range(dim):
                SW[count, i, a] = W[i, a]
        _add_outer(A, b, W, tau, 1.0)
        return count + 1, smallest_eigenvalue(A, L), True
    best, best_lam = -1, lam
    for j in range(h):
        for a in range(dim):
            for c in range(dim):
                trial[a, c] = A[a, c]
        for a in range(dim):
            x[a] = 0.0
        _add_outer(trial, x, SW[j], Stau[j], -1.0)
        _add_outer(trial, x, W, tau, 1.0)
        value = smallest_eigenvalue(trial, L)
        if value > best_lam:
            best, best_lam = j, value
    if best < 0:
        return count, lam, False
    _add_outer(A, b, SW[best], Stau[best], -1.0)
    for i in range(n):
        Stau[best, i] = tau[i]
        for a in range(dim):
            SW[best, i, a] = W[i, a]
    _add_outer(A, b, W, tau, 1.0)
    return count, best_lam, True


@kernel
def stack_residual(A, b, theta, r):
    """``r = b − A Θ^`` (dim,): the stack's gradient at ``theta`` (its sums ``A``, ``b``)."""
    dim = A.shape[0]
    for a in range(dim):
        acc = b[a]
        for c in range(dim):
            acc -= A[a, c] * theta[c]
        r[a] = acc


@kernel
def stack_implicit_step(P, A, r, h, L, T, M, out):
    """``out += Δ = L (1 + h Lᵀ A L)⁻¹ h Lᵀ r`` (see the module) for a gain ``P``
    (m, m) and the stack's ``A`` (m, m), ``r`` (m,) in the same coordinates; ``h`` [s] the
    period; ``r`` is overwritten; work ``L``, ``T``, ``M`` (m, m). Returns False
    (nothing added) when ``P`` is not positive definite."""
    dim = P.shape[0]
    if not cholesky(P, 0.0, L):
        return False
    for a in range(dim):  # T = A L
        for c in range(dim):
            acc = 0.0
            for k in range(c, dim):
                acc += A[a, k] * L[k, c]
            T[a, c] = acc
    for a in range(dim):  # M = 1 + h Lᵀ A L (lower triangle suffices)
        for c in range(a + 1):
            acc = 0.0
            for k in range(a, dim):
                acc += L[k, a] * T[k, c]
            M[a, c] = h * acc
            M[c, a] = M[a, c]
        M[a, a] += 1.0
    for a in range(dim):  # x = h Lᵀ r, kept in T's first column, then back into r
        acc = 0.0
        for k in range(a, dim):
            acc += L[k, a] * r[k]
        T[a, 0] = h * acc
    for a in range(dim):
        r[a] = T[a, 0]
    if not cholesky(M, 0.0, T):
        return False
    cholesky_solve(T, r)
    for a in range(dim):  # out += L y
        acc = 0.0
        for k in range(a + 1):
            acc += L[a, k] * r[k]
        out[a] += acc
    return True


@kernel
def stack_step(P, A, b, theta, h, L, T, M, r, out):
    """``out += Δ`` of the implicit step in the stack's own coordinates:
    :func:`stack_residual` then :func:`stack_implicit_step`. ``P`` (dim, dim) the
    gain, ``A``, ``b`` the stack's sums, ``h`` [s] the period; work ``L``, ``T``,
    ``M`` (dim, dim), ``r`` (dim,). Returns False (nothing added) when ``P`` is
    not positive definite."""
    stack_residual(A, b, theta, r)
    return stack_implicit_step(P, A, r, h, L, T, M, out)


__all__ = ["stack_implicit_step", "stack_offer", "stack_residual", "stack_step"]
