"""Parameter tuning laws of the adaptive controllers (SPEC section 4)."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from .gains import gain_matrix, positive_scalar

#: Regulariser of the Gram-Schmidt tuning (SPEC section 4 [choice]).
EPSILON = 1e-6


class TuningLaw(ABC):
    """A rule ``Θ^_{n+1} = Θ^_n + δt · step`` applied after the plant's response."""

    #: True when the law needs ``Z(q, dq, ddq_n)`` (the realised acceleration).
    needs_response_regressor: bool = False

    def reset(self, theta0: np.ndarray) -> None:  # noqa: B027 (an optional hook)
        """Called with the initial estimate at the start of a run."""

    @abstractmethod
    def step(
        self,
        theta: np.ndarray,
        *,
        Y: np.ndarray,
        S: np.ndarray,
        Z: np.ndarray | None,
        tau: np.ndarray,
    ) -> np.ndarray:
        """``dΘ^/dt`` for this cycle, shape (dim,)."""


class LyapunovTuning(TuningLaw):
    """Classic ASLRC (paper 2.1): ``dΘ^/dt = Γ⁻¹ Yᵀ(q, dq, v, dv) S``.

    ``Gamma``: scalar, per-parameter vector or positive-definite matrix.
    """

    def __init__(self, Gamma=1.0):
        if np.ndim(Gamma) == 0:
            positive_scalar(Gamma, "Gamma")
        self.Gamma = Gamma
        self._Gamma_inv: np.ndarray | None = None

    def reset(self, theta0: np.ndarray) -> None:
        G = gain_matrix(self.Gamma, theta0.size, "Gamma")
        self._Gamma_inv = np.linalg.inv(G)

    def step(self, theta, *, Y, S, Z, tau):
        if self._Gamma_inv is None:
            self.reset(theta)
        return self._Gamma_inv @ (Y.T @ S)


def gram_schmidt_step(Z: np.ndarray, b: np.ndarray, epsilon: float = EPSILON) -> np.ndarray:
    """``Σ_i z~_i b~_i / (‖z~_i‖² + ε)`` over the Gram-Schmidt rows of ``Z``.

    ``b`` is carried along the orthogonalisation so that ``b~_i = z~_i · (Θ − Θ^)``
    when ``b = Z (Θ − Θ^)`` (paper 2.2, SPEC section 4). ``Z`` (n, p), ``b`` (n,).
    """
    n = Z.shape[0]
    zt = np.array(Z, dtype=float)
    # Row views and Python floats: the same arithmetic, bit for bit, as indexing
    # ``zt[i]`` and a NumPy ``bt`` every time, without that indexing overhead.
    rows = list(zt)
    bt = [float(x) for x in b]
    norms2 = [0.0] * n
    for i in range(n):
        zi = rows[i]
        for j in range(i):
            nj = norms2[j]
            if nj > epsilon:
                zj = rows[j]
                c = zi.dot(zj) / nj
                zi -= c * zj
                bt[i] -= c * bt[j]
        norms2[i] = zi.dot(zi)
    weights = [bi / (ni + epsilon) for bi, ni in zip(bt, norms2, strict=True)]
    return zt.T @ np.array(weights)


class GeometricTuning(TuningLaw):
    """Modified Slotine-Li tuning (paper 2.2): Gram-Schmidt projections of
    ``b = Q − Z(q, dq, ddq_n) Θ^_n`` with rate ``alpha`` [1/s].

    With ``scaling`` (SPEC section 4 [choice]) the rule runs in coordinates
    ``Θ = diag(s) p``: ``Z diag(s)`` in the Gram-Schmidt and the step times
    ``diag(s)``; ``s = |Θ^_0|`` (entries that are zero count as 1) unless
    ``scale`` gives ``s``.
    """

    needs_response_regressor = True

    def __init__(
        self,
        alpha: float = 1.0,
        epsilon: float = EPSILON,
        scaling: bool = False,
        scale: np.ndarray | None = None,
    ):
        self.alpha = positive_scalar(alpha, "alpha")
        self.epsilon = positive_scalar(epsilon, "epsilon")
        self.scaling = bool(scaling) or scale is not None
        self._given_scale = None if scale is None else np.asarray(scale, dtype=float)
        self.scale: np.ndarray | None = None

    def reset(self, theta0: np.ndarray) -> None:
        if not self.scaling:
            self.scale = None
            return
        s = np.abs(theta0) if self._given_scale is None else np.abs(self._given_scale)
        if s.shape != theta0.shape:
            raise ValueError(f"scale needs {theta0.size} entries, got {s.size}")
        self.scale = np.where(s > 0.0, s, 1.0)

    def step(self, theta, *, Y, S, Z, tau):
        b = tau - Z @ theta
        if self.scale is None:
            step = gram_schmidt_step(Z, b, self.epsilon)
            return step if self.alpha == 1.0 else self.alpha * step  # 1 * x == x
        return self.alpha * self.scale * gram_schmidt_step(Z * self.scale, b, self.epsilon)
