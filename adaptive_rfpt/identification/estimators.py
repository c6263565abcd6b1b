"""Least-squares estimators of identification (docs/method.md §17).

``A Θ = b`` stacks the regressor rows of every sample (row ``k n + j``: joint
``j`` of sample ``k``). Columns are scaled to unit norm before solving, so the
condition number and the collinearity measures do not depend on units.

- :func:`ordinary_least_squares`: ``min ‖A Θ − b‖²``.
- :func:`weighted_least_squares`: each joint's rows divided by that joint's
  residual standard deviation ``σ_j`` (of the ordinary fit, then of the
  weighted fit, iterated), then ``min ‖W^½ (A Θ
  − b)‖²``; the covariance ``s² (Aᵀ W A)⁻¹`` with ``s²`` the weighted residual
  variance, hence each parameter's standard deviation and relative standard
  deviation ``100 σ_Θk / |Θ_k|`` [%].
- :func:`collinearity`: the variance inflation factor of each column,
  ``[(A_sᵀ A_s)⁻¹]_kk`` of the unit-norm columns ``A_s`` (1: orthogonal to the
  others; ∞: not excited by the log), the measure of a poorly exciting log.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Variance inflation above which a parameter counts as not excited by the log
#: (its column is explained by the others up to 1e-8 of its norm squared).
POOR_EXCITATION = 1e8


#: Iterations of the weighted fit's noise estimate, and their relative tolerance.
REWEIGHT_STEPS = 5
REWEIGHT_TOLERANCE = 0.01


@dataclass(frozen=True)
class Estimate:
    """A least-squares estimate: ``theta`` (d,), its standard deviations ``std``
    (d,) (∞ where not identifiable), the residual standard deviation per joint
    ``sigma`` (n,), the condition number of the column-scaled (weighted)
    regressor ``condition`` and each column's variance inflation ``inflation``."""

    theta: np.ndarray
    std: np.ndarray
    sigma: np.ndarray
    condition: float
    inflation: np.ndarray

    @property
    def relative_std(self) -> np.ndarray:
        """``100 σ_Θk / |Θ_k|`` [%] (∞ for a zero estimate)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            out = 100.0 * self.std / np.abs(self.theta)
        return np.where(np.isnan(out), np.inf, out)

    def poorly_excited(self, limit: float = POOR_EXCITATION) -> np.ndarray:
        """Indices of the parameters the log does not excite (inflation > ``limit``)."""
        return np.flatnonzero(~(self.inflation <= limit))


def _scaled_solve(A: np.ndarray, b: np.ndarray):
    """Minimum-norm least squares on unit-norm columns: ``theta``, the scale, the
    singular values and right singular vectors of the scaled matrix, and which
    singular values count (the rest is the null space). QR of ``[A_s | b]``
    first, then the SVD of the small triangular factor."""
    scale = np.linalg.norm(A, axis=0)
    scale[scale == 0.0] = 1.0
    As = A / scale
    d = As.shape[1]
    R = np.linalg.qr(np.column_stack([As, b]), mode="r")
    U, s, Vt = np.linalg.svd(R[:d, :d])
    tol = max(As.shape) * np.finfo(float).eps * (s[0] if s.size else 0.0)
    keep = s > tol
    coef = (U[:, keep].T @ R[:d, d]) / s[keep]
    theta = (Vt[keep].T @ coef) / scale
    return theta, scale, s, Vt, keep


def _statistics(A: np.ndarray, b: np.ndarray, n: int, weights: np.ndarray | None):
    rows = np.arange(len(b)) % n
    w = np.ones(n) if weights is None else weights
    Aw, bw = A * w[rows][:, None], b * w[rows]
    theta, scale, s, Vt, keep = _scaled_solve(Aw, bw)
    residual = b - A @ theta
    sigma = np.array([np.sqrt(np.mean(residual[rows == j] ** 2)) for j in range(n)])
    dof = max(len(b) - int(keep.sum()), 1)
    s2 = float(np.sum((residual * w[rows]) ** 2) / dof)
    with np.errstate(divide="ignore"):
        inv_s2 = np.where(keep, 1.0 / np.where(keep, s, 1.0) ** 2, np.inf)
    # diag((A_sᵀA_s)⁻¹) over the kept directions; ∞ for columns in the null space.
    null = ~keep
    inflation = (Vt[keep] ** 2 * inv_s2[keep][:, None]).sum(axis=0)
    if null.any():
        touched = np.any(np.abs(Vt[null]) > 1e-6, axis=0)
        inflation = np.where(touched, np.inf, inflation)
    std = np.sqrt(s2 * inflation) / scale
    condition = float(s[0] / s[-1]) if s.size and s[-1] > 0 else np.inf
    return Estimate(theta, std, sigma, condition, inflation)


def ordinary_least_squares(A: np.ndarray, b: np.ndarray, n: int) -> Estimate:
    """``min ‖A Θ − b‖²`` with its statistics (rows of ``n`` joints per sample)."""
    return _statistics(A, b, n, None)


def weighted_least_squares(A: np.ndarray, b: np.ndarray, n: int,
                           sigma: np.ndarray | None = None) -> Estimate:
    """Each joint's rows weighted by ``1 / σ_j``. ``sigma`` (n,): the joints' noise
    levels; by default estimated: from the ordinary fit's residuals, then from
    the weighted fit's, until they change by less than :data:`REWEIGHT_TOLERANCE`
    (at most :data:`REWEIGHT_STEPS` fits: the ordinary fit's residuals overstate
    the quiet joints' noise, which the loud joints' errors leak into)."""
    if sigma is not None:
        return _statistics(A, b, n, joint_weights(sigma))
    estimate = ordinary_least_squares(A, b, n)
    for _ in range(REWEIGHT_STEPS):
        previous = estimate.sigma
        estimate = _statistics(A, b, n, joint_weights(previous))
        if np.all(np.abs(estimate.sigma - previous) <= REWEIGHT_TOLERANCE * previous):
            break
    return estimate


def joint_weights(sigma: np.ndarray) -> np.ndarray:
    """The weights ``1 / σ_j`` of :func:`weighted_least_squares` (floored)."""
    sigma = np.asarray(sigma, dtype=float)
    floor = 1e-12 * max(float(np.max(sigma)), 1e-300)
    return 1.0 / np.maximum(sigma, floor)


__all__ = ["POOR_EXCITATION", "Estimate", "joint_weights", "ordinary_least_squares",
           "weighted_least_squares"]
