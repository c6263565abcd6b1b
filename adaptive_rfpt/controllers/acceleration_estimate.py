"""An acceleration estimate from measured velocities (docs/method.md §11).

Real robots measure ``q`` (encoders) and usually ``dq``, never ``ddq``; the
tuning law and the RFPT's realised acceleration ``f_{n−1}`` need it. The
estimate is the backward difference of the measured velocity through a
first-order low-pass of cut-off ``cutoff`` [Hz], ``τ = 1 / (2π cutoff)``,
discretised by backward Euler:

    d_n = (dq_n − dq_last) / (gap · δt),   â_n = â_{n−1} + β (d_n − â_{n−1}),
    β = δt / (τ + δt)      (cutoff = inf: no filter, β = 1)

with ``dq_last`` the last valid sample of the joint and ``gap`` the cycles
since it (1 when every sample is valid). The first sample only initialises
the difference (``â_0 = 0``), unless the velocity given at the reset counts as
one. A sample marked invalid (a sensor fault) holds that joint's estimate.
The estimate lags the truth: the backward difference is centred half a cycle
back and the filter adds about ``τ`` seconds (a group delay of 0.8 ms at the
default 200 Hz).
"""

from __future__ import annotations

import math

import numpy as np

from ..declarations import Component, Setting, StateField
from ..kernels import as_array, kernel, named_struct, record, struct_values

#: The estimate's setting (docs/settings.md).
DECLARATION = Component(
    "acceleration estimate",
    settings=(
        Setting("cutoff", np.float64, 200.0, "the cut-off of the low-pass of the backward "
                "difference of dq (inf: no filter)", unit="Hz", low=0.0, strict=True,
                infinite=True),
    ),
    state=(StateField("started", np.bool_, "whether a first velocity sample was seen"),),
    doc="The estimate of ddq from the measured dq: a backward difference through a "
        "first-order low-pass.",
    section="§11",
)
#: Default cut-off [Hz] of the estimate's low-pass.
DEFAULT_CUTOFF = DECLARATION.default("cutoff")

#: Settings of an estimator: the declared ``cutoff`` [Hz], and those of a run, the
#: control period ``dt`` [s] and the filter gain ``beta``.
ESTIMATOR = np.dtype(DECLARATION.settings_dtype.descr + [("dt", np.float64),
                                                         ("beta", np.float64)])
#: State of an estimator (the declaration's: ``started``).
ESTIMATOR_STATE = DECLARATION.state_dtype
#: Per joint: the ``last`` valid velocity sample and the cycles since it (``gap``).
ESTIMATOR_JOINT = np.dtype([("last", np.float64), ("gap", np.int64)])


@kernel
def estimate_acceleration(settings, state, joints, estimate, dq, valid):
    """One cycle of the estimate (module docstring) into ``estimate`` (n,).

    ``settings`` (:data:`ESTIMATOR`), ``state`` (:data:`ESTIMATOR_STATE`) and
    ``joints`` (n,) :data:`ESTIMATOR_JOINT` (updated); ``valid`` (n, bool) marks
    this cycle's usable samples of ``dq``.
    """
    p, s = settings[0], state[0]
    started = s["started"]
    last = joints["last"]
    gap = joints["gap"]
    for i in range(dq.shape[0]):
        g = gap[i] + 1
        if valid[i]:
            if started:
                raw = (dq[i] - last[i]) / (g * p["dt"])
                estimate[i] = estimate[i] + p["beta"] * (raw - estimate[i])
            last[i] = dq[i]
            gap[i] = 0
        else:
            gap[i] = g
    s["started"] = True


#: An estimator's state arrays by name (:attr:`AccelerationEstimator.kernel_data`).
EstimatorArrays = named_struct("EstimatorArrays", ("settings", "state", "joints", "estimate"),
                               __name__)


@kernel
def _new_arrays(*values):
    return EstimatorArrays(*values)


class AccelerationEstimator:
    """Backward difference of the measured velocity through a first-order low-pass.

    ``cutoff`` [Hz] (``inf``: no filter). Call :meth:`reset` with the control
    period and the velocity at the start, then :meth:`update` once per cycle
    with the measured velocity; its result (and :attr:`estimate`) is the
    acceleration of the cycle that just ended, what a controller's
    ``update`` takes. Settings: ``settings`` (:data:`ESTIMATOR`); state: ``state``
    (:data:`ESTIMATOR_STATE`), ``joints`` (n,) :data:`ESTIMATOR_JOINT` and
    ``estimate`` (n,).
    """

    def __init__(self, cutoff: float = DEFAULT_CUTOFF):
        self.settings = record(ESTIMATOR)
        self.settings[0]["cutoff"] = float(DECLARATION.check({"cutoff": cutoff})["cutoff"])
        self.state = DECLARATION.state_record()
        self._allocate(0)

    cutoff = property(lambda self: float(self.settings[0]["cutoff"]),
                      doc="The low-pass's cut-off [Hz] (inf: no filter).")

    def _allocate(self, n: int) -> None:
        self.joints = np.zeros(n, dtype=ESTIMATOR_JOINT)
        self.estimate = np.zeros(n)
        self.all_valid = np.ones(n, dtype=np.bool_)

    def reset(self, dt: float, dq0: np.ndarray, *, first_sample: bool = False) -> None:
        """Start with control period ``dt`` [s] at velocity ``dq0`` (n,); the estimate is 0.

        ``first_sample``: ``dq0`` is a measurement, the next :meth:`update`
        differences against it (a robot read before its first cycle); else
        ``dq0`` is only held for joints whose first samples are invalid and the
        first update initialises the difference.
        """
        dt = float(dt)
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
        dq0 = as_array(dq0)
        self._allocate(dq0.size)
        self.joints["last"] = dq0
        tau = 0.0 if math.isinf(self.cutoff) else 1.0 / (2.0 * math.pi * self.cutoff)
        p = self.settings[0]
        p["dt"], p["beta"] = dt, dt / (tau + dt)
        DECLARATION.reset(self.state)
        self.state[0]["started"] = bool(first_sample)

    @property
    def kernel_data(self) -> EstimatorArrays:
        """An :data:`EstimatorArrays` of ``settings``, ``state``, ``joints`` and
        ``estimate``: the arguments of :func:`estimate_acceleration` by name."""
        return _new_arrays(*struct_values(EstimatorArrays, {
            "settings": self.settings, "state": self.state, "joints": self.joints,
            "estimate": self.estimate}))

    def update(self, dq: np.ndarray, valid: np.ndarray | None = None) -> np.ndarray:
        """Take this cycle's measured velocity (``valid``: per joint, default all);
        returns the estimate (a copy), shape (n,)."""
        if self.settings[0]["dt"] == 0.0:
            raise RuntimeError("AccelerationEstimator.update() needs reset(dt, dq0) first")
        mask = self.all_valid if valid is None else np.asarray(valid, dtype=np.bool_)
        estimate_acceleration(self.settings, self.state, self.joints, self.estimate,
                              as_array(dq), mask)
        return self.estimate.copy()
