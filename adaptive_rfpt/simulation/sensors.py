"""Measured instead of true states: encoders, noise, delay, an acceleration estimate.

Real robots measure ``q`` (encoders) and usually ``dq``, never ``ddq``. With a
:class:`SensorModel` in :func:`~adaptive_rfpt.simulation.simulate`, the
controller's ``step`` sees the measured ``q, dq`` and its ``update`` (the
tuning law and the RFPT's "realised acceleration" ``f_{n−1}``) sees the
estimate of ``ddq``, never the plant's true values. Per cycle ``n``:

1. delay: the state measured is the true state of cycle ``n − delay``
   (before the run the plant is taken to have rested in its initial state);
2. quantisation: ``round(x / resolution) · resolution`` (encoder counts;
   0 switches it off), separately for ``q`` and ``dq``;
3. noise: additive white Gaussian noise of standard deviation ``q_noise``,
   ``dq_noise``, drawn from ``np.random.default_rng(seed)`` (reproducible);
4. acceleration estimate: the backward difference of the measured velocity
   ``d_n = (dq^m_n − dq^m_{n−1}) / δt`` (0 at ``n = 0``) through a first-order
   low-pass of cut-off ``cutoff`` [Hz], ``τ = 1 / (2π cutoff)``, discretised
   by backward Euler: ``â_n = â_{n−1} + β (d_n − â_{n−1})``,
   ``β = δt / (τ + δt)`` (``cutoff = inf``: no filter, ``β = 1``).

The estimate lags the truth: the backward difference is centred half a cycle
back, the delay adds ``delay`` cycles and the filter about ``τ`` seconds
(a group delay of 0.8 ms at the default 200 Hz).

Units follow the joints: rad, rad/s for revolute and m, m/s for prismatic
joints.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import asdict, dataclass

import numpy as np

#: Default cut-off [Hz] of the acceleration estimate's low-pass.
DEFAULT_CUTOFF = 200.0


@dataclass
class SensorModel:
    """Encoder quantisation, noise, a sample delay and the ``ddq`` estimate.

    ``q_resolution`` [rad or m] and ``dq_resolution`` [rad/s or m/s]: the
    quantisation steps (0: exact); ``q_noise``, ``dq_noise``: standard
    deviations of the additive noise; ``delay``: whole cycles; ``cutoff``
    [Hz]: the low-pass of the acceleration estimate; ``seed``: the noise's
    random generator seed.
    """

    q_resolution: float = 0.0
    dq_resolution: float = 0.0
    q_noise: float = 0.0
    dq_noise: float = 0.0
    delay: int = 0
    cutoff: float = DEFAULT_CUTOFF
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("q_resolution", "dq_resolution", "q_noise", "dq_noise"):
            value = float(getattr(self, name))
            if not math.isfinite(value) or value < 0.0:
                raise ValueError(f"sensor {name} must be finite and >= 0, got {value!r}")
            setattr(self, name, value)
        if int(self.delay) != self.delay or self.delay < 0:
            raise ValueError(
                f"sensor delay must be a whole number of cycles >= 0, got {self.delay!r}"
            )
        self.delay = int(self.delay)
        self.cutoff = float(self.cutoff)
        if not self.cutoff > 0.0:
            raise ValueError(f"sensor cutoff must be > 0 Hz (inf: no filter), got {self.cutoff!r}")
        self.seed = int(self.seed)
        self._rng = np.random.default_rng(self.seed)
        self._buffer: deque = deque()
        self._dq_prev: np.ndarray | None = None
        self._estimate: np.ndarray | None = None
        self._beta = 1.0
        self.dt = math.nan

    def reset(self, dt: float, q0: np.ndarray, dq0: np.ndarray) -> None:
        """Start a run with period ``dt`` [s] from the state ``(q0, dq0)``:
        the delay line holds that state, the estimate is 0, the noise restarts."""
        self.dt = float(dt)
        self._rng = np.random.default_rng(self.seed)
        q0, dq0 = np.array(q0, dtype=float), np.array(dq0, dtype=float)
        self._buffer = deque([(q0, dq0)] * self.delay, maxlen=self.delay + 1)
        self._dq_prev = None
        self._estimate = np.zeros_like(dq0)
        tau = 0.0 if math.isinf(self.cutoff) else 1.0 / (2.0 * math.pi * self.cutoff)
        self._beta = self.dt / (tau + self.dt)

    def _quantise(self, x: np.ndarray, step: float) -> np.ndarray:
        return x if step == 0.0 else np.round(x / step) * step

    def measure(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The measured ``(q, dq)`` of this cycle from the true state; also
        advances the acceleration estimate (:meth:`acceleration`)."""
        if self._estimate is None:
            raise RuntimeError("SensorModel.measure() needs reset(dt, q0, dq0) first")
        self._buffer.append((np.array(q, dtype=float), np.array(dq, dtype=float)))
        q_d, dq_d = self._buffer.popleft()
        q_m = self._quantise(q_d, self.q_resolution)
        dq_m = self._quantise(dq_d, self.dq_resolution)
        if self.q_noise:
            q_m = q_m + self.q_noise * self._rng.standard_normal(q_m.shape)
        if self.dq_noise:
            dq_m = dq_m + self.dq_noise * self._rng.standard_normal(dq_m.shape)
        if self._dq_prev is not None:
            raw = (dq_m - self._dq_prev) / self.dt
            self._estimate = self._estimate + self._beta * (raw - self._estimate)
        self._dq_prev = dq_m
        return q_m, dq_m

    def acceleration(self) -> np.ndarray:
        """The current estimate of ``ddq`` (what the tuning and the RFPT use), shape (n,)."""
        if self._estimate is None:
            raise RuntimeError("SensorModel.acceleration() needs reset(dt, q0, dq0) first")
        return self._estimate.copy()

    def to_dict(self) -> dict:
        """The settings (a scenario's ``sensor`` table)."""
        return asdict(self)


__all__ = ["DEFAULT_CUTOFF", "SensorModel"]
