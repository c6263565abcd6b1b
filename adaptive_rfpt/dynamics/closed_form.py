"""Closed-form dynamics of the paper's cart + beam + hamper (paper eq. 10).

An independent reference for the URDF model: the same interface, in the
model's joint order ``(cart, beam, hamper) = (q3, q1, q2)``; internally the
paper's formulas are written in paper order (docs/method.md §2).
"""

from __future__ import annotations

import numpy as np

from ..robots.cart_beam_hamper import (
    JOINT_NAMES,
    MODEL_FROM_PAPER,
    PAPER_FROM_MODEL,
    PAPER_TRUE,
    CartBeamHamperParameters,
)
from .interface import Dynamics

#: Names of the paper's parameters Θ = [m L, m L² + θ, θ, M + m, m g L].
PAPER_PARAMETER_NAMES = ("Θ1", "Θ2", "Θ3", "Θ4", "Θ5")


def _to_model(paper_vector: np.ndarray) -> np.ndarray:
    return paper_vector[MODEL_FROM_PAPER]


def _to_model_matrix(paper_matrix: np.ndarray) -> np.ndarray:
    return paper_matrix[np.ix_(MODEL_FROM_PAPER, MODEL_FROM_PAPER)]


class CartBeamHamperDynamics(Dynamics):
    """Paper eq. (10) with ``params`` (docs/method.md §2 [fix]: ``H11 = m L² + θ``)."""

    def __init__(self, params: CartBeamHamperParameters = PAPER_TRUE):
        self.params = params
        self.joint_names = list(JOINT_NAMES)
        self.theta = params.paper_theta()

    def position_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) of the bundled URDF, model order."""
        return np.array([-5.0, -np.pi, -np.pi]), np.array([5.0, np.pi, np.pi])

    def inertia(self, q: np.ndarray) -> np.ndarray:
        t1, t2, t3, t4, _ = self.theta
        c1 = np.cos(q[PAPER_FROM_MODEL[0]])
        H = np.array([[t2, t3, t1 * c1], [t3, t3, 0.0], [t1 * c1, 0.0, t4]])
        return _to_model_matrix(H)

    def coriolis(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        q1, dq1 = q[PAPER_FROM_MODEL[0]], dq[PAPER_FROM_MODEL[0]]
        C = np.zeros((3, 3))
        C[2, 0] = -self.theta[0] * np.sin(q1) * dq1  # the only non-zero entry, C31
        return _to_model_matrix(C)

    def gravity(self, q: np.ndarray) -> np.ndarray:
        q1 = q[PAPER_FROM_MODEL[0]]
        return _to_model(np.array([-self.theta[4] * np.sin(q1), 0.0, 0.0]))

    def paper_regressor(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """The closed-form ``Z(q, dq, ddq)`` (docs/method.md §2): rows in model order, (3, 5)."""
        return self.paper_slotine_li_regressor(q, dq, dq, ddq)

    def paper_slotine_li_regressor(
        self, q: np.ndarray, dq: np.ndarray, v: np.ndarray, dv: np.ndarray
    ) -> np.ndarray:
        """``Y`` with ``Y Θ = H dv + C(q, dq) v + g``: rows in model order, (3, 5)."""
        p = PAPER_FROM_MODEL
        q1, dq1 = q[p[0]], dq[p[0]]
        v1 = v[p[0]]
        a1, a2, a3 = dv[p[0]], dv[p[1]], dv[p[2]]
        c1, s1 = np.cos(q1), np.sin(q1)
        Z = np.array(
            [
                [c1 * a3, a1, a2, 0.0, -s1],
                [0.0, 0.0, a1 + a2, 0.0, 0.0],
                [c1 * a1 - s1 * dq1 * v1, 0.0, 0.0, a3, 0.0],
            ]
        )
        return Z[MODEL_FROM_PAPER]


__all__ = ["PAPER_PARAMETER_NAMES", "CartBeamHamperDynamics"]
