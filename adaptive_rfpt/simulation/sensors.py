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
   ``β = δt / (τ + δt)`` (``cutoff = inf``: no filter, ``β = 1``): the
   controllers' :class:`~adaptive_rfpt.controllers.AccelerationEstimator`,
   the one a real robot uses too.

The estimate lags the truth: the backward difference is centred half a cycle
back, the delay adds ``delay`` cycles and the filter about ``τ`` seconds
(a group delay of 0.8 ms at the default 200 Hz). The law of steps 1-3 and of
the faults below is :func:`sensor_measure` (docs/method.md §11); the noise is
drawn in blocks of :data:`NOISE_BLOCK` cycles from the seeded generator, the
same numbers in the same order as one draw per cycle.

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
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from ..controllers.acceleration_estimate import (
    DEFAULT_CUTOFF,
    AccelerationEstimator,
    estimate_acceleration,
)
from ..declarations import Component, Setting, StateField
from ..kernels import as_array, kernel, named_struct, record, struct_values
from ..value_words import describe_value

#: Fault types of :attr:`SensorModel.faults`.
FAULT_TYPES = ("drop", "freeze", "nan")
DROP, FREEZE, NAN = range(3)
#: Largest seed of the noise's random generator (numpy takes any integer >= 0; TOML's
#: are 64-bit).
MAX_SEED = 2**63 - 1
#: The longest sensor fault [cycles]: the longest run (adaptive_rfpt.budget).
MAX_FAULT_CYCLES = 10**9

#: The sensor's settings (docs/settings.md; the acceleration estimate's ``cutoff`` is
#: declared by :mod:`~adaptive_rfpt.controllers.acceleration_estimate`).
DECLARATION = Component(
    "sensor",
    settings=(
        Setting("q_resolution", np.float64, 0.0, "the encoder step of q (0: exact)",
                unit="rad or m", low=0.0),
        Setting("dq_resolution", np.float64, 0.0, "the quantisation step of dq (0: exact)",
                unit="rad/s or m/s", low=0.0),
        Setting("q_noise", np.float64, 0.0, "the standard deviation of the noise on q",
                unit="rad or m", low=0.0),
        Setting("dq_noise", np.float64, 0.0, "the standard deviation of the noise on dq",
                unit="rad/s or m/s", low=0.0),
        Setting("delay", np.int64, 0, "the measured state is that of this many cycles ago",
                unit="cycles", low=0),
        Setting("seed", np.int64, 0, "the seed of the noise's random generator", low=0,
                high=MAX_SEED),
    ),
    state=(
        StateField("ring_index", np.int64, "the delay line's next slot"),
        StateField("noise_row", np.int64, "the next row of the noise block"),
        StateField("cycle", np.int64, "measurements made"),
        StateField("started", np.bool_, "whether a first sample was delivered"),
        *(StateField(f"injected_{kind}", np.int64, f"joint-samples a {kind} fault hit")
          for kind in FAULT_TYPES),
        *(StateField(f"detected_{kind}", np.int64, f"joint-samples detected as {kind}")
          for kind in FAULT_TYPES),
        StateField("undetected", np.int64, "injected faulty joint-samples that passed"),
        StateField("first", np.int64, "the first cycle with a faulty sample (-1: none)",
                   reset=-1),
        StateField("last", np.int64, "the last cycle with a faulty sample (-1: none)",
                   reset=-1),
    ),
    doc="What the controller measures instead of the true state: quantisation, noise, "
        "a delay (and faults, below).",
    section="§11",
)
#: One sensor fault's settings; besides them a fault takes ``joints`` (model indices;
#: default all), see :func:`fault_problem`.
FAULT_DECLARATION = Component(
    "sensor fault",
    settings=(
        Setting("type", np.int64, None, "drop (missing), freeze (stuck) or nan",
                choices=FAULT_TYPES, required=True),
        Setting("start", np.float64, None, "when the fault begins (from the cycle "
                "round(start / dt))", unit="s", low=0.0, required=True),
        Setting("cycles", np.int64, 1, "how many cycles it lasts", unit="cycles", low=1,
                high=MAX_FAULT_CYCLES),
    ),
    doc="A measurement fault injected into the sensor's samples; optional `joints` "
        "(default: all).",
    section="§11",
)
#: Keys of one fault.
FAULT_KEYS = (*FAULT_DECLARATION.keys, "joints")


def fault_problem(key: str, value: Any) -> str | None:
    """What is wrong with the sensor fault's ``key`` = ``value`` (None: nothing; the
    ``joints`` as model indices, None: all)."""
    if key in FAULT_DECLARATION.keys:
        return FAULT_DECLARATION[key].problem(value)
    if key == "joints":
        if value is None or (isinstance(value, (list, tuple)) and value and all(
                isinstance(j, int) and not isinstance(j, bool) and j >= 0 for j in value)):
            return None
        return ("must be a non-empty list of joint indices (model order), got "
                f"{describe_value(value)}")
    return f"is not a key of a sensor fault: use {', '.join(FAULT_KEYS)}"


def fault_cycle(start: float, dt: float) -> int:
    """The first cycle of a fault that starts at ``start`` [s]: ``round(start / dt)``."""
    return int(round(start / dt))
#: What a faulty sample is replaced with (documented in the module docstring).
FAULT_POLICY = "hold last valid value"
#: Cycles of noise drawn at a time.
NOISE_BLOCK = 1024
#: :func:`sensor_measure` status: the noise block is used up (draw the next).
NEEDS_NOISE = 1

#: Settings of a sensor: the declared ones (the resolutions, noise deviations,
#: delay, seed) and those of a run, ``dt`` [s] and whether there are faults.
SENSOR = np.dtype(DECLARATION.settings_dtype.descr + [("dt", np.float64),
                                                      ("has_faults", np.bool_)])
#: State of a sensor (the declaration's): the delay line's ``ring_index``, the
#: noise block's ``noise_row``, the fault counters (``injected_*``,
#: ``detected_*``, ``undetected``) and the ``first``/``last`` faulty cycle.
SENSOR_STATE = DECLARATION.state_dtype
#: One scheduled fault: ``kind`` (index into :data:`FAULT_TYPES`), its cycles
#: ``[first, stop)`` and whether a freeze has ``captured`` its value.
FAULT = np.dtype([("kind", np.int64), ("first", np.int64), ("stop", np.int64),
                  ("captured", np.bool_)])
#: Per fault and joint: whether the fault hits the joint (``mask``) and the frozen
#: values ``q, dq`` of a freeze.
FAULT_JOINT = np.dtype([("mask", np.bool_), ("q", np.float64), ("dq", np.float64)])
#: The delay line, per delayed cycle and joint.
DELAYED = np.dtype([("q", np.float64), ("dq", np.float64)])
#: Per joint: the delivered (held) ``valid_q, valid_dq``; what the sensor delivered
#: last, ``out_q, out_dq``; the fault detector's ``repeats`` and ``held``
#: counts; this cycle's sample ``q, dq`` and its flags ``missing``, ``injected``,
#: ``valid``.
SENSOR_JOINT = np.dtype([
    ("valid_q", np.float64), ("valid_dq", np.float64), ("out_q", np.float64),
    ("out_dq", np.float64), ("repeats", np.int64), ("held", np.int64), ("q", np.float64),
    ("dq", np.float64), ("missing", np.bool_), ("injected", np.bool_), ("valid", np.bool_),
])


@kernel
def _inject_faults(s, schedule, faults, joints, c):
    """The faults scheduled for cycle ``c`` into this cycle's samples."""
    qs, dqs, out_q, out_dq = joints["q"], joints["dq"], joints["out_q"], joints["out_dq"]
    missing, injected = joints["missing"], joints["injected"]
    mask, frozen_q, frozen_dq = faults["mask"], faults["q"], faults["dq"]
    n = qs.shape[0]
    for i in range(n):
        missing[i] = False
        injected[i] = False
    for f in range(schedule.shape[0]):
        fs = schedule[f]
        if not (fs["first"] <= c < fs["stop"]):
            continue
        kind = fs["kind"]
        if kind == FREEZE and not fs["captured"]:
            for i in range(n):  # the last value the sensor delivered before the fault
                frozen_q[f, i] = out_q[i]
                frozen_dq[f, i] = out_dq[i]
            fs["captured"] = True
        for i in range(n):
            if not mask[f, i]:
                continue
            injected[i] = True
            if kind == DROP:
                s["injected_drop"] += 1
                missing[i] = True
            elif kind == NAN:
                s["injected_nan"] += 1
                qs[i] = math.nan
                dqs[i] = math.nan
            else:
                s["injected_freeze"] += 1
                qs[i] = frozen_q[f, i]
                dqs[i] = frozen_dq[f, i]


@kernel
def _detect_faults(p, s, joints, c):
    """Which samples are faulty (missing, not finite or frozen); the counters (``p``:
    the sensor's settings, ``s`` its state)."""
    qs, dqs, out_q, out_dq = joints["q"], joints["dq"], joints["out_q"], joints["out_dq"]
    missing, injected, valid = joints["missing"], joints["injected"], joints["valid"]
    valid_dq, repeats, held = joints["valid_dq"], joints["repeats"], joints["held"]
    any_faulty = False
    for i in range(qs.shape[0]):
        nonfinite = not (math.isfinite(qs[i]) and math.isfinite(dqs[i])) and not missing[i]
        same = (s["started"] and qs[i] == out_q[i] and dqs[i] == out_dq[i]
                and not missing[i] and not nonfinite)
        repeats[i] = repeats[i] + 1 if same else 0
        frozen = same and repeats[i] * p["dt"] * abs(valid_dq[i]) > p["q_resolution"]
        faulty = missing[i] or nonfinite or frozen
        if missing[i]:
            s["detected_drop"] += 1
        if nonfinite:
            s["detected_nan"] += 1
        if frozen:
            s["detected_freeze"] += 1
        if injected[i] and not faulty:
            s["undetected"] += 1
        if not missing[i]:
            out_q[i] = qs[i]
            out_dq[i] = dqs[i]
        if faulty:
            held[i] += 1
            any_faulty = True
        valid[i] = not faulty
    if any_faulty:
        if s["first"] < 0:
            s["first"] = c
        s["last"] = c


#: A sensor model's arrays by name (:attr:`SensorModel.kernel_data`): ``settings``
#: (:data:`SENSOR`), ``state`` (:data:`SENSOR_STATE`), ``delayed`` (delay, n)
#: :data:`DELAYED`, the ``noise`` block, ``schedule`` (F,) :data:`FAULT`, ``faults``
#: (F, n) :data:`FAULT_JOINT`, ``joints`` (n,) :data:`SENSOR_JOINT`.
SensorArrays = named_struct("SensorArrays", ("settings", "state", "delayed", "noise",
                                             "schedule", "faults", "joints"), __name__)


@kernel
def _new_arrays(*values):
    return SensorArrays(*values)


@kernel
def sensor_measure(sensor, estimator, q, dq):
    """One measurement (module docstring) of the true state ``q, dq`` (n,): the held
    values ``valid_q, valid_dq`` of ``sensor`` are what the controller sees,
    the ``estimator`` (:class:`AccelerationEstimator` data) gets the valid
    velocity samples. Returns :data:`NEEDS_NOISE` when the noise block is used
    up (the caller draws the next before the next measurement), else 0.

    ``sensor``: the model's :data:`SensorArrays` (:attr:`SensorModel.kernel_data`),
    ``estimator`` the estimator's
    :data:`~adaptive_rfpt.controllers.acceleration_estimate.EstimatorArrays`.
    """
    delayed, noise, joints = sensor.delayed, sensor.noise, sensor.joints
    ring_q, ring_dq = delayed["q"], delayed["dq"]
    qs, dqs, valid = joints["q"], joints["dq"], joints["valid"]
    p, s = sensor.settings[0], sensor.state[0]
    n = q.shape[0]
    delay = p["delay"]
    if delay > 0:  # the state of cycle n − delay
        k = s["ring_index"]
        for i in range(n):
            qs[i] = ring_q[k, i]
            dqs[i] = ring_dq[k, i]
            ring_q[k, i] = q[i]
            ring_dq[k, i] = dq[i]
        s["ring_index"] = (k + 1) % delay
    else:
        for i in range(n):
            qs[i] = q[i]
            dqs[i] = dq[i]
    step = p["q_resolution"]
    if step != 0.0:
        for i in range(n):
            qs[i] = np.rint(qs[i] / step) * step
    step = p["dq_resolution"]
    if step != 0.0:
        for i in range(n):
            dqs[i] = np.rint(dqs[i] / step) * step
    status = 0
    if p["q_noise"] != 0.0 or p["dq_noise"] != 0.0:
        row = s["noise_row"]
        col = 0
        if p["q_noise"] != 0.0:
            for i in range(n):
                qs[i] = qs[i] + p["q_noise"] * noise[row, i]
            col = n
        if p["dq_noise"] != 0.0:
            for i in range(n):
                dqs[i] = dqs[i] + p["dq_noise"] * noise[row, col + i]
        s["noise_row"] = row + 1
        if row + 1 == noise.shape[0]:
            status = NEEDS_NOISE
    if p["has_faults"]:
        c = s["cycle"]
        _inject_faults(s, sensor.schedule, sensor.faults, joints, c)
        _detect_faults(p, s, joints, c)
    else:
        for i in range(n):
            valid[i] = True
    s["cycle"] += 1
    estimate_acceleration(estimator.settings, estimator.state, estimator.joints,
                          estimator.estimate, dqs, valid)
    valid_q, valid_dq = joints["valid_q"], joints["valid_dq"]
    for i in range(n):
        if valid[i]:
            valid_q[i] = qs[i]
            valid_dq[i] = dqs[i]
    s["started"] = True
    return status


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

    After :meth:`reset`: the settings record ``settings`` (:data:`SENSOR`), the
    state ``state`` (:data:`SENSOR_STATE`), the estimator and the arrays of
    :attr:`kernel_data` (the delivered values are ``joints['valid_q'],
    joints['valid_dq']``).
    """

    q_resolution: float = DECLARATION.default("q_resolution")
    dq_resolution: float = DECLARATION.default("dq_resolution")
    q_noise: float = DECLARATION.default("q_noise")
    dq_noise: float = DECLARATION.default("dq_noise")
    delay: int = DECLARATION.default("delay")
    cutoff: float = DEFAULT_CUTOFF
    seed: int = DECLARATION.default("seed")
    faults: list = field(default_factory=list)

    def __post_init__(self) -> None:
        checked = DECLARATION.check({key: getattr(self, key) for key in DECLARATION.keys})
        for key, value in checked.items():
            setattr(self, key, DECLARATION[key].dtype(value).item())
        self.faults = [_checked_fault(f, i) for i, f in enumerate(self.faults or [])]
        self.estimator = AccelerationEstimator(self.cutoff)
        self.cutoff = self.estimator.cutoff
        self.settings = record(SENSOR)  # filled by reset() from the fields above
        self.state = DECLARATION.state_record()
        #: The arrays of the compiled measurement (a SensorArrays), built by reset().
        self.kernel_data = None
        self.dt = math.nan

    def reset(self, dt: float, q0: np.ndarray, dq0: np.ndarray) -> None:
        """Start a run with period ``dt`` [s] from the state ``(q0, dq0)``:
        the delay line holds that state, the estimate is 0, the noise restarts."""
        self.dt = float(dt)
        q0, dq0 = np.array(as_array(q0)), np.array(as_array(dq0))
        n = q0.size
        schedule, fault_joints = self._schedule(n)
        p = self.settings[0]
        for key in DECLARATION.keys:
            p[key] = getattr(self, key)
        p["dt"], p["has_faults"] = self.dt, bool(self.faults)
        DECLARATION.reset(self.state)
        self._rng = np.random.default_rng(self.seed)
        width = n * ((self.q_noise != 0.0) + (self.dq_noise != 0.0))
        noise = np.zeros((NOISE_BLOCK if width else 0, width))
        if width:
            self._rng.standard_normal(out=noise)
        self.estimator.reset(dt, dq0)
        delayed = np.zeros((self.delay, n), dtype=DELAYED)
        delayed["q"], delayed["dq"] = q0, dq0
        joints = np.zeros(n, dtype=SENSOR_JOINT)
        for key, value in (("valid_q", q0), ("valid_dq", dq0), ("out_q", q0), ("out_dq", dq0)):
            joints[key] = value
        self.joints = joints
        self._noise = noise  # the block the compiled measurement reads (draw_noise refills it)
        self.kernel_data = _new_arrays(*struct_values(SensorArrays, {
            "settings": self.settings, "state": self.state, "delayed": delayed, "noise": noise,
            "schedule": schedule, "faults": fault_joints, "joints": joints}))

    def _schedule(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        schedule = np.zeros(len(self.faults), dtype=FAULT)
        fault_joints = np.zeros((len(self.faults), n), dtype=FAULT_JOINT)
        mask = fault_joints["mask"]
        for i, f in enumerate(self.faults):
            joints = list(range(n)) if f["joints"] is None else f["joints"]
            if max(joints) >= n:
                raise ValueError(f"sensor fault {i} names joint {max(joints)}, but the robot "
                                 f"has {n} joints (indices 0..{n - 1})")
            mask[i, joints] = True
            first = fault_cycle(f["start"], self.dt)
            schedule[i] = (FAULT_TYPES.index(f["type"]), first, first + f["cycles"], False)
        return schedule, fault_joints

    def draw_noise(self) -> None:
        """The next block of noise (after :func:`sensor_measure` said :data:`NEEDS_NOISE`)."""
        self._rng.standard_normal(out=self._noise)
        self.state[0]["noise_row"] = 0

    def measure(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The measured ``(q, dq)`` of this cycle from the true state (copies); also
        advances the acceleration estimate (:meth:`acceleration`)."""
        if self.kernel_data is None:
            raise RuntimeError("SensorModel.measure() needs reset(dt, q0, dq0) first")
        status = sensor_measure(self.kernel_data, self.estimator.kernel_data, as_array(q),
                                as_array(dq))
        if status == NEEDS_NOISE:
            self.draw_noise()
        return self.joints["valid_q"].copy(), self.joints["valid_dq"].copy()

    def acceleration(self) -> np.ndarray:
        """The current estimate of ``ddq`` (what the tuning and the RFPT use), shape (n,)."""
        if self.kernel_data is None:
            raise RuntimeError("SensorModel.acceleration() needs reset(dt, q0, dq0) first")
        return self.estimator.estimate.copy()

    def to_dict(self) -> dict:
        """The settings (a scenario's ``sensor`` table)."""
        return asdict(self)

    def fault_statistics(self) -> dict[str, Any] | None:
        """Counts of the run's faults (None without faults): joint-cycles
        ``injected`` and ``detected`` per type, ``held_cycles`` per joint (cycles
        whose sample was replaced by the last valid one), ``undetected`` (injected
        faulty samples that passed as valid: a frozen joint at rest), the times of
        the first and last detection [s] and the ``policy``."""
        if not self.faults or self.kernel_data is None:
            return None
        s = self.state[0]
        first, last = int(s["first"]), int(s["last"])
        return {
            "policy": FAULT_POLICY,
            "injected": {k: int(s[f"injected_{k}"]) for k in FAULT_TYPES},
            "detected": {k: int(s[f"detected_{k}"]) for k in FAULT_TYPES},
            "undetected": int(s["undetected"]),
            "held_cycles": self.joints["held"].tolist(),
            "first_time": None if first < 0 else first * self.dt,
            "last_time": None if last < 0 else last * self.dt,
        }


def _checked_fault(fault, index: int) -> dict[str, Any]:
    """One fault as a plain dict with its defaults, or ``ValueError`` naming the problem."""
    where = f"sensor fault {index}"
    if not isinstance(fault, dict):
        raise ValueError(f"{where} must be a table with {', '.join(FAULT_KEYS)}, got {fault!r}")
    unknown = sorted(set(fault) - set(FAULT_KEYS))
    if unknown:
        raise ValueError(f"{where} has unknown keys {unknown}: use {', '.join(FAULT_KEYS)}")
    missing = [key for key in FAULT_DECLARATION.required if key not in fault]
    if missing:
        raise ValueError(f"{where} needs {' and '.join(missing)} "
                         f"({'; '.join(FAULT_DECLARATION[k].doc for k in missing)})")
    out = {**FAULT_DECLARATION.defaults, "joints": None, **fault}
    for key in FAULT_KEYS:
        problem = fault_problem(key, out.get(key))
        if problem is not None:
            raise ValueError(f"{where} {key} {problem}")
    joints = None if out["joints"] is None else [int(j) for j in out["joints"]]
    return {"type": out["type"], "start": float(out["start"]), "cycles": int(out["cycles"]),
            "joints": joints}


__all__ = ["DECLARATION", "DEFAULT_CUTOFF", "FAULT_DECLARATION", "FAULT_KEYS", "FAULT_POLICY",
           "FAULT_TYPES", "MAX_FAULT_CYCLES", "MAX_SEED", "SensorModel", "fault_cycle",
           "fault_problem"]
