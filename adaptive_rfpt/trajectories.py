"""Nominal trajectories: pure functions of time returning ``(q, dq, ddq)``."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .robots.cart_beam_hamper import MODEL_FROM_PAPER

#: A trajectory maps time [s] to ``(qN, dqN, ddqN)``, each shape (n,).
Trajectory = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]


@dataclass
class SumOfSines:
    """``qN_i(t) = offset_i + Σ_k A_ik sin(ω_ik t + φ_ik)`` with exact derivatives.

    ``amplitudes``, ``frequencies`` [rad/s] and ``phases`` [rad] have shape
    (n, K) (pad with zero amplitudes); ``offsets`` shape (n,).
    """

    amplitudes: np.ndarray
    frequencies: np.ndarray
    phases: np.ndarray | None = None
    offsets: np.ndarray | None = None
    n: int = field(init=False)

    def __post_init__(self) -> None:
        self.amplitudes = np.atleast_2d(np.asarray(self.amplitudes, dtype=float))
        self.frequencies = np.atleast_2d(np.asarray(self.frequencies, dtype=float))
        shape = self.amplitudes.shape
        if self.frequencies.shape != shape:
            raise ValueError(
                f"amplitudes {shape} and frequencies {self.frequencies.shape} must have one shape"
            )
        self.phases = (
            np.zeros(shape)
            if self.phases is None
            else np.asarray(self.phases, dtype=float).reshape(shape)
        )
        self.n = shape[0]
        self.offsets = (
            np.zeros(self.n)
            if self.offsets is None
            else np.asarray(self.offsets, dtype=float).reshape(self.n)
        )
        for name in ("amplitudes", "frequencies", "phases", "offsets"):
            if not np.all(np.isfinite(getattr(self, name))):
                raise ValueError(f"trajectory {name} must be finite")

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        arg = self.frequencies * t + self.phases
        s, c = np.sin(arg), np.cos(arg)
        A, w = self.amplitudes, self.frequencies
        q = self.offsets + np.sum(A * s, axis=1)
        dq = np.sum(A * w * c, axis=1)
        ddq = -np.sum(A * w * w * s, axis=1)
        return q, dq, ddq

    def to_dict(self) -> dict:
        """JSON/TOML-able description (``type = "sines"``)."""
        return {
            "type": "sines",
            "amplitudes": self.amplitudes.tolist(),
            "frequencies": self.frequencies.tolist(),
            "phases": self.phases.tolist(),
            "offsets": self.offsets.tolist(),
        }


def paper_trajectory() -> SumOfSines:
    """The nominal motion of SPEC section 6, in the model's joint order.

    Paper order (rad, rad, m)::

        q1N = 0.3 sin(0.7 t) + 0.1 sin(2.3 t)
        q2N = 0.5 sin(1.1 t) + 0.3 sin(3.1 t)
        q3N = 0.5 sin(0.5 t) + 0.3 sin(1.7 t)
    """
    A = np.array([[0.3, 0.1], [0.5, 0.3], [0.5, 0.3]])
    w = np.array([[0.7, 2.3], [1.1, 3.1], [0.5, 1.7]])
    return SumOfSines(A[MODEL_FROM_PAPER], w[MODEL_FROM_PAPER])
