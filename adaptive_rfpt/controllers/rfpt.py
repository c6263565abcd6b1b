"""Robust Fixed Point Transformation of an acceleration command (SPEC section 4, paper eq. 9)."""

from __future__ import annotations

import math

import numpy as np

from .gains import finite_scalar, positive_scalar

#: Below this ‖h‖ the command is kept (SPEC section 4 [choice]).
H_MIN = 1e-10


def sigmoid(x: float) -> float:
    """``σ(x) = x / (1 + |x|)``."""
    return x / (1.0 + abs(x))


class RFPTDeformation:
    """Adaptive deformation ``r_n`` of a desired acceleration ``ddq_des_n``.

    ``h = f_{n−1} − ddq_des_n`` with ``f_{n−1}`` the acceleration realised in
    the previous cycle; if ``‖h‖ > h_min``: ``B = B_c σ(A_c ‖h‖)``,
    ``r_n = (1 + B) r_{n−1} + B K_c h / ‖h‖``; ``r_0 = ddq_des_0``.
    Any controller that commands an acceleration can wrap its command in it.
    """

    def __init__(
        self, K_c: float = -1e7, B_c: float = 1.0, A_c: float = 1e-8, h_min: float = H_MIN
    ):
        self.K_c = finite_scalar(K_c, "K_c", nonzero=True)
        self.B_c = finite_scalar(B_c, "B_c", nonzero=True)
        self.A_c = positive_scalar(A_c, "A_c")
        self.h_min = positive_scalar(h_min, "h_min", allow_zero=True)
        self.reset()

    def reset(self) -> None:
        """Forget the previous command and response."""
        self.r: np.ndarray | None = None
        self.realized: np.ndarray | None = None
        self.h_norm = 0.0

    def command(self, ddq_des: np.ndarray) -> np.ndarray:
        """The deformed command ``r_n`` for this cycle, shape (n,)."""
        if self.r is None or self.realized is None:
            self.r = np.array(ddq_des, dtype=float)
            self.h_norm = 0.0
            return self.r
        h = self.realized - ddq_des
        norm = math.sqrt(h.dot(h))  # what np.linalg.norm computes, without its overhead
        self.h_norm = norm
        if norm > self.h_min:
            B = self.B_c * sigmoid(self.A_c * norm)
            self.r = (1.0 + B) * self.r + (B * self.K_c / norm) * h
        return self.r

    def observe(self, realized: np.ndarray) -> None:
        """Store the acceleration the plant realised in this cycle (``f_n``)."""
        self.realized = np.array(realized, dtype=float)
