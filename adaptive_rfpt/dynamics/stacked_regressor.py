"""The regressor of a space stacked over many samples (docs/method.md §17).

Identification solves ``A Θ = b`` with ``A`` the rows ``Z(q_k, dq_k, ddq_k)``
of every sample ``k`` on top of each other. Row ``k n + j`` is joint ``j``
of sample ``k``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .parameter_spaces import ParameterSpace


def stacked_regressor(space: ParameterSpace, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray,
                      progress: Callable[[float], None] | None = None) -> np.ndarray:
    """``Z`` of ``space`` at every sample stacked: ``q``, ``dq``, ``ddq`` (K, n) ->
    (K n, dim). ``progress(fraction)`` is called now and then."""
    q, dq, ddq = (np.ascontiguousarray(x, dtype=float) for x in (q, dq, ddq))
    rows, n = q.shape
    if n != space.dynamics.n:
        raise ValueError(f"samples have {n} joints, the space's robot {space.dynamics.n}")
    out = np.empty((rows * n, space.dim))
    block = np.empty((n, space.dim))
    every = max(1, rows // 50)
    for k in range(rows):
        space.regressor_into(q[k], dq[k], ddq[k], block)
        out[k * n:(k + 1) * n] = block
        if progress is not None and k % every == 0:
            progress(k / rows)
    if progress is not None:
        progress(1.0)
    return out


def stacked_inverse_dynamics(dynamics, q: np.ndarray, dq: np.ndarray,
                             ddq: np.ndarray) -> np.ndarray:
    """The model's inverse dynamics at every sample, (K, n)."""
    return np.array([dynamics.inverse_dynamics(a, b, c) for a, b, c in zip(q, dq, ddq,
                                                                               strict=True)])


__all__ = ["stacked_inverse_dynamics", "stacked_regressor"]
