"""The error metric of the Slotine-Li family (SPEC section 4, paper 2.1)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .gains import diagonal_or_none, gain_matrix


@dataclass
class ErrorSignals:
    """Signals of one cycle, each shape (n,).

    ``e = qN − q``; ``S = de + 2Λe + Λ²ξ``; ``v = dqN + 2Λe + Λ²ξ`` (so
    ``v − dq = S``); ``dv = ddqN + 2Λde + Λ²e``; ``ddq_des = dv + ΛS``.
    """

    e: np.ndarray
    de: np.ndarray
    S: np.ndarray
    v: np.ndarray
    dv: np.ndarray
    ddq_des: np.ndarray


class ErrorMetric:
    """``S = (d/dt + Λ)² ξ`` with the integrated error ξ as explicit state.

    ``Lambda`` [1/s]: scalar, per-joint vector or positive-definite matrix.
    [fix] ``v`` uses ``2Λe`` (the paper prints ``2Λξ``). [choice] the kinematic
    block ``ddq_des = dv + ΛS`` makes ``(d/dt + Λ)³ ξ = 0``.
    """

    def __init__(self, Lambda, n: int):
        self.Lambda = gain_matrix(Lambda, n, "Lambda")
        self.Lambda2 = self.Lambda @ self.Lambda
        # A diagonal Λ (the usual case) acts as vectors: the same numbers, fewer operations.
        self._lam = diagonal_or_none(self.Lambda)
        self._lam2 = None if self._lam is None else self._lam * self._lam
        # 2 (Λ x) == (2 Λ) x exactly: doubling is exact in binary floating point.
        self._two_lam = None if self._lam is None else 2.0 * self._lam
        self.n = n
        self.xi = np.zeros(n)

    def reset(self, xi0: np.ndarray | None = None) -> None:
        """Set the integrated error ξ (zero by default)."""
        self.xi = np.zeros(self.n) if xi0 is None else np.array(xi0, dtype=float)

    def signals(self, q, dq, qN, dqN, ddqN) -> ErrorSignals:
        """The cycle's signals from the state and the nominal motion."""
        e = qN - q
        de = dqN - dq
        lam, lam2 = self._lam, self._lam2
        if lam is None:
            L, L2 = self.Lambda, self.Lambda2
            integral = L2 @ self.xi
            two_le = 2.0 * (L @ e)
            S = de + two_le + integral
            v = dqN + two_le + integral
            dv = ddqN + 2.0 * (L @ de) + L2 @ e
            return ErrorSignals(e=e, de=de, S=S, v=v, dv=dv, ddq_des=dv + L @ S)
        two_lam = self._two_lam
        integral = lam2 * self.xi
        two_le = two_lam * e
        S = de + two_le
        S += integral
        v = dqN + two_le
        v += integral
        dv = ddqN + two_lam * de
        dv += lam2 * e
        return ErrorSignals(e=e, de=de, S=S, v=v, dv=dv, ddq_des=dv + lam * S)

    def integrate(self, e: np.ndarray, dt: float) -> None:
        """``ξ += δt e`` (explicit Euler, SPEC section 5)."""
        self.xi = self.xi + dt * e
