"""The error metric of the Slotine-Li family (docs/method.md §5, paper 2.1)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..declarations import Component, Setting
from ..kernels import as_array, kernel, record
from .gains import GainError, diagonal_or_none, gain_matrix

#: The metric's declaration: its gain Λ (a scenario's ``gains.Lambda``).
DECLARATION = Component(
    "error metric",
    doc="The error metric S = (d/dt + Λ)² ξ of the Slotine-Li family.",
    section="§5",
    error=GainError,
    settings=(Setting("Lambda", np.float64, 10.0, "the metric's gain Λ (positive definite)",
                      unit="1/s", low=0.0, strict=True, array=True),),
)

#: Settings record of :class:`ErrorMetric`: whether Λ is diagonal (then it acts
#: as a vector: the same numbers as the matrix products, fewer operations).
METRIC = np.dtype([("diagonal", np.bool_)])
#: The gain matrices, entry by entry: ``Lambda`` (Λ) and ``Lambda2`` (Λ²).
GAINS = np.dtype([("Lambda", np.float64), ("Lambda2", np.float64)])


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


@kernel
def error_signals(settings, Lambda, Lambda2, xi, q, dq, qN, dqN, ddqN, e, de, S, v, dv, ddq_des):
    """The signals of :class:`ErrorSignals` into their arrays (docs/method.md §5).

    [fix] ``v`` uses ``2Λe`` (the paper prints ``2Λξ``); [choice] the kinematic
    block ``ddq_des = dv + ΛS`` makes ``(d/dt + Λ)³ ξ = 0``. ``Lambda2 = Λ²``.
    """
    n = q.shape[0]
    for i in range(n):
        e[i] = qN[i] - q[i]
        de[i] = dqN[i] - dq[i]
    if settings[0]["diagonal"]:
        for i in range(n):
            lam = Lambda[i, i]
            lam2 = lam * lam
            two_lam = 2.0 * lam  # 2 (Λ x) == (2 Λ) x: doubling is exact
            integral = lam2 * xi[i]
            two_le = two_lam * e[i]
            S[i] = (de[i] + two_le) + integral
            v[i] = (dqN[i] + two_le) + integral
            dv[i] = (ddqN[i] + two_lam * de[i]) + lam2 * e[i]
            ddq_des[i] = dv[i] + lam * S[i]
        return
    for i in range(n):
        integral = 0.0
        le = 0.0
        lde = 0.0
        l2e = 0.0
        for j in range(n):
            integral += Lambda2[i, j] * xi[j]
            le += Lambda[i, j] * e[j]
            lde += Lambda[i, j] * de[j]
            l2e += Lambda2[i, j] * e[j]
        two_le = 2.0 * le
        S[i] = (de[i] + two_le) + integral
        v[i] = (dqN[i] + two_le) + integral
        dv[i] = (ddqN[i] + 2.0 * lde) + l2e
    for i in range(n):
        ls = 0.0
        for j in range(n):
            ls += Lambda[i, j] * S[j]
        ddq_des[i] = dv[i] + ls


@kernel
def integrate_error(xi, e, dt):
    """``ξ += δt e`` (explicit Euler, docs/method.md §12)."""
    for i in range(xi.shape[0]):
        xi[i] = xi[i] + dt * e[i]


class ErrorMetric:
    """``S = (d/dt + Λ)² ξ`` with the integrated error ξ as explicit state.

    ``Lambda`` [1/s]: scalar, per-joint vector or positive-definite matrix,
    kept in ``gains`` (n, n) of :data:`GAINS` with ``Lambda2 = Λ²``
    (``Lambda`` and ``Lambda2`` are views of it); ``settings`` (:data:`METRIC`)
    says whether it is diagonal; ``xi`` (n,) is the state (one array for the
    whole life of the metric: assignments copy into it).
    """

    def __init__(self, Lambda, n: int):
        L = gain_matrix(Lambda, n, "Lambda")
        self.gains = np.zeros((n, n), dtype=GAINS)
        self.gains["Lambda"] = L
        self.gains["Lambda2"] = L @ L
        self.Lambda = self.gains["Lambda"]
        self.Lambda2 = self.gains["Lambda2"]
        self.settings = record(METRIC)
        self.settings[0]["diagonal"] = diagonal_or_none(L) is not None
        self.n = n
        self._xi = np.zeros(n)

    @property
    def xi(self) -> np.ndarray:
        """The integrated error ξ (n,)."""
        return self._xi

    @xi.setter
    def xi(self, value) -> None:
        self._xi[:] = value

    def reset(self, xi0: np.ndarray | None = None) -> None:
        """Set the integrated error ξ (zero by default)."""
        self._xi[:] = 0.0 if xi0 is None else np.asarray(xi0, dtype=float)

    def signals(self, q, dq, qN, dqN, ddqN) -> ErrorSignals:
        """The cycle's signals from the state and the nominal motion."""
        out = ErrorSignals(*(np.empty(self.n) for _ in range(6)))
        error_signals(self.settings, self.Lambda, self.Lambda2, self._xi,
                      *(as_array(x) for x in (q, dq, qN, dqN, ddqN)),
                      out.e, out.de, out.S, out.v, out.dv, out.ddq_des)
        return out

    def integrate(self, e: np.ndarray, dt: float) -> None:
        """``ξ += δt e`` (explicit Euler)."""
        integrate_error(self._xi, as_array(e), float(dt))
