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

Faults (``faults``, a list of ``{"type", "start", "cycles", "joints"}``):
from the cycle ``round(start / δt)`` on, for ``cycles`` cycles, the
measurement of the listed joints (model indices; default all) is

- ``drop``: missing (no sample arrived; the driver knows it),
- ``freeze``: stuck at the last value the sensor delivered before the fault,
- ``nan``: not a number (both ``q`` and ``dq``).

Detection does not read the fault schedule (except that a dropped sample is
known to be missing): a sample is faulty when it is missing, not finite, or
frozen, i.e. ``q`` and ``dq`` repeat bit for bit while the last valid ``dq``
says ``q`` should have moved by more than its resolution
(``cycles_held · δt · |dq| > max(q_resolution, 0)``; a joint at rest that
freezes is indistinguishable from one at rest, and harmless). The policy for
a faulty sample: **hold the last valid value** of that joint (``q`` and
``dq``; the initial state before the first valid one) and hold its
acceleration estimate; the first valid sample after a gap of ``g`` cycles
updates the estimate with ``(dq − dq_last_valid) / (g δt)``. So a NaN never
reaches the controller. :meth:`SensorModel.fault_statistics` counts the
injected, detected and held joint-cycles per type (a simulation's
``metadata["sensor_faults"]``). Without faults the model runs exactly as
described above.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

#: Default cut-off [Hz] of the acceleration estimate's low-pass.
DEFAULT_CUTOFF = 200.0
#: Fault types of :attr:`SensorModel.faults`.
FAULT_TYPES = ("drop", "freeze", "nan")
#: Keys of one fault.
FAULT_KEYS = ("type", "start", "cycles", "joints")
#: What a faulty sample is replaced with (documented in the module docstring).
FAULT_POLICY = "hold last valid value"


@dataclass
class SensorModel:
    """Encoder quantisation, noise, a sample delay and the ``ddq`` estimate.

    ``q_resolution`` [rad or m] and ``dq_resolution`` [rad/s or m/s]: the
    quantisation steps (0: exact); ``q_noise``, ``dq_noise``: standard
    deviations of the additive noise; ``delay``: whole cycles; ``cutoff``
    [Hz]: the low-pass of the acceleration estimate; ``seed``: the noise's
    random generator seed; ``faults``: injected measurement faults (see the
    module docstring), e.g. ``[{"type": "nan", "start": 0.5, "cycles": 10,
    "joints": [0]}]``.
    """

    q_resolution: float = 0.0
    dq_resolution: float = 0.0
    q_noise: float = 0.0
    dq_noise: float = 0.0
    delay: int = 0
    cutoff: float = DEFAULT_CUTOFF
    seed: int = 0
    faults: list = field(default_factory=list)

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
        self.faults = [_checked_fault(f, i) for i, f in enumerate(self.faults or [])]
        self._fault_state: _FaultState | None = None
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
        self._fault_state = _FaultState(self, q0, dq0) if self.faults else None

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
        if self._fault_state is not None:
            return self._fault_state.measure(self, q_m, dq_m)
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

    def fault_statistics(self) -> dict[str, Any] | None:
        """Counts of the run's faults (None without faults): joint-cycles
        ``injected`` and ``detected`` per type, ``held_cycles`` per joint (cycles
        whose sample was replaced by the last valid one), ``undetected`` (injected
        faulty samples that passed as valid: a frozen joint at rest), the times of
        the first and last detection [s] and the ``policy``."""
        state = self._fault_state
        if state is None:
            return None
        return state.statistics(self.dt)


def _checked_fault(fault, index: int) -> dict[str, Any]:
    """One fault as a plain dict with its defaults, or ``ValueError`` naming the problem."""
    where = f"sensor fault {index}"
    if not isinstance(fault, dict):
        raise ValueError(f"{where} must be a table with {', '.join(FAULT_KEYS)}, got {fault!r}")
    unknown = sorted(set(fault) - set(FAULT_KEYS))
    if unknown:
        raise ValueError(f"{where} has unknown keys {unknown}: use {', '.join(FAULT_KEYS)}")
    kind = fault.get("type")
    if kind not in FAULT_TYPES:
        raise ValueError(f"{where} type is {kind!r}: choose one of {', '.join(FAULT_TYPES)}")
    start = fault.get("start", 0.0)
    if isinstance(start, bool) or not isinstance(start, (int, float)) or not (
        math.isfinite(start) and start >= 0.0
    ):
        raise ValueError(f"{where} start must be a finite time >= 0 [s], got {start!r}")
    cycles = fault.get("cycles", 1)
    if isinstance(cycles, bool) or not isinstance(cycles, int) or cycles < 1:
        raise ValueError(f"{where} cycles must be a whole number >= 1, got {cycles!r}")
    joints = fault.get("joints")
    if joints is not None:
        if not isinstance(joints, (list, tuple)) or not joints or not all(
            isinstance(j, int) and not isinstance(j, bool) and j >= 0 for j in joints
        ):
            raise ValueError(
                f"{where} joints must be a non-empty list of joint indices (model order), "
                f"got {joints!r}"
            )
        joints = [int(j) for j in joints]
    return {"type": kind, "start": float(start), "cycles": int(cycles), "joints": joints}


class _FaultState:
    """Fault injection, detection and the hold policy of one run."""

    def __init__(self, sensor: SensorModel, q0: np.ndarray, dq0: np.ndarray):
        n = q0.size
        self.n = n
        self.cycle = 0
        self.schedule = []
        for i, f in enumerate(sensor.faults):
            joints = list(range(n)) if f["joints"] is None else f["joints"]
            if max(joints) >= n:
                raise ValueError(f"sensor fault {i} names joint {max(joints)}, but the robot "
                                 f"has {n} joints (indices 0..{n - 1})")
            mask = np.zeros(n, dtype=bool)
            mask[joints] = True
            first = int(round(f["start"] / sensor.dt))
            self.schedule.append((f["type"], first, first + f["cycles"], mask))
        self.valid_q = np.array(q0, dtype=float)
        self.valid_dq = np.array(dq0, dtype=float)
        self.out_q = self.valid_q.copy()  # what the sensor delivered last (raw)
        self.out_dq = self.valid_dq.copy()
        self.frozen_q: dict[int, np.ndarray] = {}
        self.frozen_dq: dict[int, np.ndarray] = {}
        self.gap = np.zeros(n, dtype=int)  # cycles since the last valid sample
        self.repeats = np.zeros(n, dtype=int)
        self.started = False
        self.injected = dict.fromkeys(FAULT_TYPES, 0)
        self.detected = dict.fromkeys(FAULT_TYPES, 0)
        self.undetected = 0
        self.held = np.zeros(n, dtype=int)
        self.first: int | None = None
        self.last: int | None = None

    def measure(self, sensor: SensorModel, q_m: np.ndarray, dq_m: np.ndarray):
        c = self.cycle
        self.cycle += 1
        q_m, dq_m = q_m.copy(), dq_m.copy()
        missing = np.zeros(self.n, dtype=bool)
        injected = np.zeros(self.n, dtype=bool)
        for index, (kind, first, stop, mask) in enumerate(self.schedule):
            if not first <= c < stop:
                continue
            injected |= mask
            self.injected[kind] += int(mask.sum())
            if kind == "drop":
                missing |= mask
            elif kind == "nan":
                q_m[mask] = np.nan
                dq_m[mask] = np.nan
            else:  # freeze: the last delivered value, kept for the fault's duration
                if index not in self.frozen_q:
                    self.frozen_q[index] = self.out_q.copy()
                    self.frozen_dq[index] = self.out_dq.copy()
                q_m[mask] = self.frozen_q[index][mask]
                dq_m[mask] = self.frozen_dq[index][mask]
        # -- detection (the schedule is not consulted, except for missing samples) --
        nonfinite = ~(np.isfinite(q_m) & np.isfinite(dq_m)) & ~missing
        same = (q_m == self.out_q) & (dq_m == self.out_dq) & ~missing & ~nonfinite
        same &= self.started  # nothing was delivered before the first cycle
        self.repeats = np.where(same, self.repeats + 1, 0)
        resolution = sensor.q_resolution
        frozen = same & (self.repeats * sensor.dt * np.abs(self.valid_dq) > resolution)
        faulty = missing | nonfinite | frozen
        self.detected["drop"] += int(missing.sum())
        self.detected["nan"] += int(nonfinite.sum())
        self.detected["freeze"] += int(frozen.sum())
        self.undetected += int((injected & ~faulty).sum())
        self.out_q = np.where(missing, self.out_q, q_m)
        self.out_dq = np.where(missing, self.out_dq, dq_m)
        if faulty.any():
            self.held += faulty
            self.first = c if self.first is None else self.first
            self.last = c
        valid = ~faulty
        # -- the acceleration estimate, per joint, over the gap since the last valid sample --
        gap = self.gap + 1
        if self.started:
            raw = (dq_m - self.valid_dq) / (gap * sensor.dt)
            est = sensor._estimate
            sensor._estimate = np.where(valid, est + sensor._beta * (raw - est), est)
        self.gap = np.where(valid, 0, gap)
        self.valid_q = np.where(valid, q_m, self.valid_q)
        self.valid_dq = np.where(valid, dq_m, self.valid_dq)
        self.started = True
        return self.valid_q.copy(), self.valid_dq.copy()

    def statistics(self, dt: float) -> dict[str, Any]:
        return {
            "policy": FAULT_POLICY,
            "injected": dict(self.injected),
            "detected": dict(self.detected),
            "undetected": int(self.undetected),
            "held_cycles": self.held.tolist(),
            "first_time": None if self.first is None else self.first * dt,
            "last_time": None if self.last is None else self.last * dt,
        }


__all__ = ["DEFAULT_CUTOFF", "FAULT_KEYS", "FAULT_POLICY", "FAULT_TYPES", "SensorModel"]
