"""Nominal trajectories: pure functions of time returning ``(q, dq, ddq)``."""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from .kernels import as_array, kernel
from .robots.cart_beam_hamper import MODEL_FROM_PAPER

#: A trajectory maps time [s] to ``(qN, dqN, ddqN)``, each shape (n,).
Trajectory = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]
#: One sine of a :class:`SumOfSines` (per joint and term).
SINE = np.dtype([("amplitude", np.float64), ("frequency", np.float64), ("phase", np.float64)])


@kernel
def sum_of_sines(sines, offsets, t, q, dq, ddq):
    """``qN, dqN, ddqN`` of :class:`SumOfSines` at time ``t`` [s] into ``q, dq, ddq`` (n,);
    ``sines`` (n, K) of :data:`SINE`.

    The sines of a joint add up in order (as NumPy's ``add.reduce`` over up to 7
    terms does).
    """
    n, K = sines.shape
    for i in range(n):
        sq = 0.0
        sd = 0.0
        sa = 0.0
        for k in range(K):
            sine = sines[i, k]
            A = sine["amplitude"]
            w = sine["frequency"]
            arg = w * t + sine["phase"]
            s = math.sin(arg)
            c = math.cos(arg)
            Aw = A * w
            if k == 0:
                sq = A * s
                sd = Aw * c
                sa = (Aw * w) * s
            else:
                sq += A * s
                sd += Aw * c
                sa += (Aw * w) * s
        q[i] = offsets[i] + sq
        dq[i] = sd
        ddq[i] = -sa


#: Length [s] of the blend that brings a held motion to rest (:class:`SumOfSines`'s
#: ``hold_after``): the excitation runs unchanged until ``hold_after``, slows down
#: over this window and is still from ``hold_after + HOLD_BLEND`` on.
HOLD_BLEND = 0.5


@kernel
def sines_motion(sines, offsets, hold, t, q, dq, ddq):
    """The reference of :class:`SumOfSines` at time ``t`` [s] into ``q, dq, ddq`` (n,):
    :func:`sum_of_sines`, held still after ``hold[0]`` [s] (``inf``: never) over a
    blend of ``hold[1]`` [s] (docs/method.md §13).

    The hold is a time warp ``qN(t) = x(σ(t))`` of the sum of sines ``x``:
    ``σ' = 1 − h(u)``, ``h(u) = 3u² − 2u³``, ``u = (t − T) / w`` on the blend,
    so ``σ'`` goes from 1 to 0 with ``σ'' = −6u(1 − u) / w`` zero at both
    ends; ``dqN = x'(σ) σ'`` and ``ddqN = x''(σ) σ'² + x'(σ) σ''`` are
    continuous (C2) and zero from ``T + w`` on, where ``σ = T + w / 2``.
    Before ``T`` the values are those of :func:`sum_of_sines`, bit for bit.
    """
    T = hold[0]
    if not t > T:
        sum_of_sines(sines, offsets, t, q, dq, ddq)
        return
    w = hold[1]
    u = (t - T) / w
    if u >= 1.0:
        sum_of_sines(sines, offsets, T + 0.5 * w, q, dq, ddq)
        for i in range(q.shape[0]):
            dq[i] = 0.0
            ddq[i] = 0.0
        return
    u2 = u * u
    sigma = T + w * (u - u2 * u + 0.5 * u2 * u2)
    rate = 1.0 - (3.0 - 2.0 * u) * u2
    slowing = -6.0 * u * (1.0 - u) / w
    sum_of_sines(sines, offsets, sigma, q, dq, ddq)
    for i in range(q.shape[0]):
        ddq[i] = ddq[i] * (rate * rate) + dq[i] * slowing
        dq[i] = dq[i] * rate


@dataclass
class SumOfSines:
    """``qN_i(t) = offset_i + Σ_k A_ik sin(ω_ik t + φ_ik)`` with exact derivatives.

    ``amplitudes``, ``frequencies`` [rad/s] and ``phases`` [rad] have shape
    (n, K) (pad with zero amplitudes); ``offsets`` shape (n,). They are kept in
    ``sines`` (n, K) of :data:`SINE` (the three attributes are its fields).
    ``hold_after`` [s] (>= 0; None: never) stops the motion smoothly at the pose
    it reached, over a blend of ``hold_blend`` [s] (> 0; :func:`sines_motion`).
    """

    amplitudes: np.ndarray
    frequencies: np.ndarray
    phases: np.ndarray | None = None
    offsets: np.ndarray | None = None
    hold_after: float | None = None
    hold_blend: float = HOLD_BLEND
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
        self.sines = np.zeros(shape, dtype=SINE)
        for name, key in (("amplitudes", "amplitude"), ("frequencies", "frequency"),
                          ("phases", "phase")):
            self.sines[key] = getattr(self, name)
            setattr(self, name, self.sines[key])
        self.offsets = as_array(self.offsets)
        for name, value, least in (("hold_after", self.hold_after, ">= 0"),
                                   ("hold_blend", self.hold_blend, "> 0")):
            if value is None and name == "hold_after":
                continue
            number = isinstance(value, numbers.Real) and not isinstance(value, bool)
            if not (number and math.isfinite(value)
                    and (value >= 0.0 if least == ">= 0" else value > 0.0)):
                raise ValueError(f"trajectory {name} must be a number of seconds {least}, "
                                 f"got {value!r}")
        self.hold = as_array(np.array([math.inf if self.hold_after is None
                                       else float(self.hold_after), float(self.hold_blend)]))

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        q, dq, ddq = np.empty(self.n), np.empty(self.n), np.empty(self.n)
        sines_motion(*self.kernel_data, float(t), q, dq, ddq)
        return q, dq, ddq

    @property
    def kernel_data(self) -> tuple:
        """``(sines, offsets, hold)``: the settings of :func:`sines_motion` (``hold``
        (2,): ``hold_after`` [s] or ``inf``, ``hold_blend`` [s])."""
        return (self.sines, self.offsets, self.hold)

    def to_dict(self) -> dict:
        """JSON/TOML-able description (``type = "sines"``)."""
        data = {
            "type": "sines",
            "amplitudes": self.amplitudes.tolist(),
            "frequencies": self.frequencies.tolist(),
            "phases": self.phases.tolist(),
            "offsets": self.offsets.tolist(),
        }
        if self.hold_after is not None:
            data["hold_after"] = float(self.hold_after)
        if self.hold_blend != HOLD_BLEND:
            data["hold_blend"] = float(self.hold_blend)
        return data


def fourier_trajectory(a, b, base_frequency: float, offsets) -> SumOfSines:
    """The Fourier series of Swevers et al. (1997) as a :class:`SumOfSines`:

        q_i(t) = q0_i + Σ_l [a_il / (l ω) sin(l ω t) − b_il / (l ω) cos(l ω t)]

    with ``ω = 2π base_frequency`` [Hz], ``a``, ``b`` (n, L) [rad/s] and the
    offsets ``q0`` (n,); every term has period ``1 / base_frequency``, so the
    motion repeats (its mean is ``q0``). Term ``l`` is ``A sin(l ω t + φ)``
    with ``A = √(a² + b²) / (l ω)``, ``φ = atan2(−b, a)``.
    """
    a, b = np.atleast_2d(np.asarray(a, dtype=float)), np.atleast_2d(np.asarray(b, dtype=float))
    if a.shape != b.shape:
        raise ValueError(f"a {a.shape} and b {b.shape} must have one shape (joints, harmonics)")
    if not (math.isfinite(base_frequency) and base_frequency > 0.0):
        raise ValueError(f"base_frequency must be a positive number [Hz], got {base_frequency!r}")
    omega = 2.0 * math.pi * base_frequency * np.arange(1, a.shape[1] + 1)
    amplitudes = np.hypot(a, b) / omega
    phases = np.arctan2(-b, a)
    return SumOfSines(amplitudes, np.broadcast_to(omega, a.shape).copy(), phases, offsets)


def paper_trajectory() -> SumOfSines:
    """The nominal motion of docs/method.md §13, in the model's joint order.

    Paper order (rad, rad, m)::

        q1N = 0.3 sin(0.7 t) + 0.1 sin(2.3 t)
        q2N = 0.5 sin(1.1 t) + 0.3 sin(3.1 t)
        q3N = 0.5 sin(0.5 t) + 0.3 sin(1.7 t)
    """
    A = np.array([[0.3, 0.1], [0.5, 0.3], [0.5, 0.3]])
    w = np.array([[0.7, 2.3], [1.1, 3.1], [0.5, 1.7]])
    return SumOfSines(A[MODEL_FROM_PAPER], w[MODEL_FROM_PAPER])


# -- a default excitation motion for any robot ----------------------------------------

#: Joint ranges at most this wide [rad or m] count as "narrow": the home
#: position is their middle (wider or unlimited joints use the neutral).
NARROW_RANGE = 2.0 * np.pi
#: Default total amplitude per joint [rad or m] and margin to the limits.
EXCITATION_AMPLITUDE = 0.5
EXCITATION_MARGIN = 0.1
#: The margin of a joint is at most this fraction of its range, so that a
#: narrow joint (a gripper finger's 0.02-0.04 m) still moves: centred, it
#: sweeps the middle half of its range.
MARGIN_FRACTION = 0.25
#: Default frequency band [rad/s] and number of sines per joint.
EXCITATION_BAND = (0.3, 2.0)
EXCITATION_SINES = 3
#: Relative weights of the sines of one joint (largest at the lowest index).
_WEIGHTS = (0.5, 0.3, 0.2, 0.12, 0.08)
#: The golden ratio's fractional part: its multiples are spread evenly and
#: never repeat, which gives incommensurate frequencies.
_GOLDEN = (np.sqrt(5.0) - 1.0) / 2.0


def _finite_limits(lower, upper):
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    # Pinocchio reports a missing limit as 0/0 or as ±inf/±max-float.
    return np.isfinite(lower) & np.isfinite(upper) & (upper > lower) & (upper - lower < 1e6)


def home_position(lower, upper, neutral, narrow: float = NARROW_RANGE) -> np.ndarray:
    """Home configuration of an excitation motion, shape (n,).

    Per joint: the middle of the range where the limits are finite and at
    most ``narrow`` wide (e.g. the panda's fourth joint, whose neutral 0 lies
    outside its limits, or the z1's second joint, whose neutral is at its
    limit); the neutral otherwise (unlimited or wide joints such as the
    ur5's ±2π); the neutral also where it is the middle anyway.
    """
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    neutral = np.asarray(neutral, dtype=float)
    finite = _finite_limits(lower, upper)
    narrow_joint = finite & (upper - lower <= narrow)
    middle = 0.5 * (np.where(finite, lower, 0.0) + np.where(finite, upper, 0.0))
    home = np.where(narrow_joint, middle, neutral)
    # A neutral outside wide limits is moved inside them.
    return np.where(finite, np.clip(home, lower, upper), home)


def joint_margins(lower, upper, margin: float = EXCITATION_MARGIN) -> np.ndarray:
    """Per-joint margin of the excitation to the limits [rad or m], shape (n,):
    ``min(margin, MARGIN_FRACTION · (upper − lower))`` where the limits are
    finite, ``margin`` elsewhere."""
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    finite = _finite_limits(lower, upper)
    width = np.where(finite, upper - lower, np.inf)
    return np.minimum(float(margin), MARGIN_FRACTION * width)


def excitation_trajectory(
    lower,
    upper,
    neutral,
    *,
    amplitude: float = EXCITATION_AMPLITUDE,
    margin: float = EXCITATION_MARGIN,
    band: tuple[float, float] = EXCITATION_BAND,
    sines: int = EXCITATION_SINES,
    home=None,
    phase_seed: int | None = None,
    hold_after: float | None = None,
) -> SumOfSines:
    """A sum-of-sines excitation around a home configuration, inside the limits.

    Each joint ``i`` gets ``sines`` incommensurate frequencies in ``band``
    [rad/s] (``ω = lo + (hi − lo) frac((sines·i + k + 1) φ)``, φ the golden
    ratio's fractional part, so no two joints share a frequency) with weights
    0.5, 0.3, 0.2, ... of a total amplitude ``min(amplitude, reach − m_i)``
    where ``reach`` is the distance from home to the nearer finite limit and
    ``m_i = min(margin, MARGIN_FRACTION · (upper − lower))`` the joint's
    margin: ``margin`` itself for joints wider than ``4 margin``, a quarter of
    the range for narrower ones (a narrow joint centred at home then moves
    over the middle half of its range). The peak of the motion therefore
    stays ``m_i`` inside the limits.
    ``home`` overrides :func:`home_position`; ``phase_seed`` draws random
    phases (default: zero phases, the motion starts at home); ``hold_after``
    [s] excites until then and holds still at the pose reached
    (:func:`sines_motion`: a C2 blend of :data:`HOLD_BLEND` s; None: never).
    Units follow the joints (rad for revolute, m for prismatic joints).
    """
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    neutral = np.asarray(neutral, dtype=float)
    n = neutral.size
    if lower.shape != (n,) or upper.shape != (n,):
        raise ValueError(f"limits must have {n} entries like the neutral configuration")
    if not 1 <= int(sines) <= len(_WEIGHTS):
        raise ValueError(f"sines must be between 1 and {len(_WEIGHTS)}, got {sines!r}")
    sines = int(sines)
    lo, hi = (float(b) for b in band)
    if not (0.0 < lo <= hi and np.isfinite(hi)):
        raise ValueError(f"band must be 0 < low <= high (rad/s), got {band!r}")
    if not (amplitude > 0.0 and margin >= 0.0):
        raise ValueError("amplitude must be > 0 and margin >= 0")
    center = (
        home_position(lower, upper, neutral)
        if home is None
        else np.asarray(home, dtype=float).reshape(n)
    )
    finite = _finite_limits(lower, upper)
    reach = np.where(finite, np.minimum(center - lower, upper - center), np.inf)
    margins = joint_margins(lower, upper, margin)
    total = np.minimum(amplitude, reach - margins)
    if np.any(total <= 0.0):
        bad = [i for i in range(n) if total[i] <= 0.0]
        raise ValueError(
            f"joints {bad} have no room for an excitation with margins {margins[bad]} "
            f"(home {center[bad]}, limits {lower[bad]} .. {upper[bad]}): move the home "
            "inside the limits"
        )
    weights = np.array(_WEIGHTS[:sines])
    weights = weights / weights.sum()
    k = np.arange(n)[:, None] * sines + np.arange(sines)[None, :] + 1
    frequencies = lo + (hi - lo) * np.mod(k * _GOLDEN, 1.0)
    amplitudes = total[:, None] * weights[None, :]
    phases = (
        np.zeros((n, sines))
        if phase_seed is None
        else np.random.default_rng(phase_seed).uniform(0.0, 2.0 * np.pi, (n, sines))
    )
    return SumOfSines(amplitudes, frequencies, phases, center, hold_after=hold_after)


#: With a robot's dynamics and effort limits, the default excitation keeps the
#: gravity torque at its home below this fraction of every joint's effort limit
#: where it can (the rest is for the motion and for a wrong model) ...
HOME_LOAD = 0.5
#: ... and the inverse-dynamics torque along the motion below this fraction,
#: shrinking the amplitude by :data:`AMPLITUDE_SHRINK` at most :data:`SHRINK_STEPS` times.
MOTION_LOAD = 0.8
AMPLITUDE_SHRINK = 0.75
SHRINK_STEPS = 8
#: Time span [s] and step over which the motion's torque is checked (the slowest
#: default sine, 0.3 rad/s, has a period of 21 s).
LOAD_CHECK_SPAN = 30.0
LOAD_CHECK_STEP = 0.05


def effort_load(torque: np.ndarray, effort: np.ndarray) -> float:
    """The largest ``|τ_i| / effort_i`` over the joints with a finite effort limit."""
    limited = np.isfinite(effort) & (effort > 0.0)
    if not limited.any():
        return 0.0
    return float(np.max(np.abs(np.asarray(torque)[limited]) / effort[limited]))


#: :func:`low_gravity_home` keeps a home this fraction of the range away from each limit
#: (room for the motion around it).
HOME_ROOM = 0.2


def low_gravity_home(home, lower, upper, effort, gravity, *, margin: float = EXCITATION_MARGIN,
                     points: int = 9, passes: int = 3) -> np.ndarray:
    """A home near ``home`` whose gravity torque ``gravity(q)`` (n,) loads the
    effort limits least: a coordinate search, joint by joint from the root, over
    ``points`` positions of each limited joint's range (at least :data:`HOME_ROOM`
    of the range, and twice the joint's excitation margin (:func:`joint_margins`),
    from either limit), ``passes`` times; a joint moves only when that
    lowers ``Σ_i (|g_i| / effort_i)^8``, a smooth stand-in for :func:`effort_load`
    (the maximum alone stalls when two arms carry the same load)."""
    home = np.array(home, dtype=float)
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    finite = _finite_limits(lower, upper)
    limited = np.isfinite(effort) & (effort > 0.0)
    margins = joint_margins(lower, upper, margin)

    def cost(q):
        return float(np.sum((np.abs(np.asarray(gravity(q))[limited]) / effort[limited]) ** 8))

    best = cost(home)
    for _ in range(passes):
        improved = False
        for j in np.flatnonzero(finite):
            room = max(HOME_ROOM * (upper[j] - lower[j]), 2.0 * margins[j])
            lo, hi = lower[j] + room, upper[j] - room
            for x in np.linspace(lo, hi, points):
                trial = home.copy()
                trial[j] = x
                load = cost(trial)
                if load < best * (1.0 - 1e-9):
                    best, home, improved = load, trial, True
        if not improved:
            break
    return home


#: The default excitation keeps every joint's peak speed below this fraction of its
#: URDF velocity limit (and its peak acceleration below the same fraction of an
#: acceleration limit, where the robot gives one).
VELOCITY_LOAD = 0.8


def peak_velocity(trajectory: SumOfSines) -> np.ndarray:
    """An upper bound of ``|dqN_i(t)|`` over all ``t``: ``Σ_k |A_ik| ω_ik``, shape (n,)."""
    return np.sum(np.abs(trajectory.amplitudes) * np.abs(trajectory.frequencies), axis=1)


def peak_acceleration(trajectory: SumOfSines) -> np.ndarray:
    """An upper bound of ``|ddqN_i(t)|`` over all ``t``: ``Σ_k |A_ik| ω_ik²``, shape (n,),
    plus ``1.5 / hold_blend`` times :func:`peak_velocity` for a held motion (the
    blend's ``|σ''| ≤ 1.5 / w``, :func:`sines_motion`)."""
    peak = np.sum(np.abs(trajectory.amplitudes) * trajectory.frequencies ** 2, axis=1)
    if trajectory.hold_after is not None and trajectory.hold_blend > 0.0:
        peak = peak + 1.5 / trajectory.hold_blend * peak_velocity(trajectory)
    return peak


def within_rate_limits(trajectory: SumOfSines, velocity_limits=None,
                       acceleration_limits=None, load: float = VELOCITY_LOAD) -> SumOfSines:
    """``trajectory`` with each joint's amplitudes scaled down (frequencies and
    offsets kept) until its peak speed is at most ``load`` times its velocity
    limit and its peak acceleration at most ``load`` times its acceleration
    limit; joints whose limit is unset (zero, not finite) are left alone, and
    so is a trajectory already inside the limits."""
    scale = np.ones(trajectory.n)
    for limits, peak in ((velocity_limits, peak_velocity(trajectory)),
                         (acceleration_limits, peak_acceleration(trajectory))):
        if limits is None:
            continue
        limits = np.asarray(limits, dtype=float).reshape(-1)
        if limits.shape != (trajectory.n,):
            continue
        limited = np.isfinite(limits) & (limits > 0.0) & (peak > 0.0)
        ratio = np.where(limited, load * np.where(limited, limits, 1.0)
                         / np.where(peak > 0.0, peak, 1.0), 1.0)
        scale = np.minimum(scale, np.minimum(ratio, 1.0))
    if np.all(scale == 1.0):
        return trajectory
    return replace(trajectory, amplitudes=trajectory.amplitudes * scale[:, None])


def robot_excitation_trajectory(robot, dynamics=None, **options) -> SumOfSines:
    """:func:`excitation_trajectory` from a robot's limits and neutral
    configuration (any object with ``lower_limits``, ``upper_limits`` and
    ``neutral()``, e.g. a :class:`~adaptive_rfpt.robots.Robot`).

    With ``dynamics`` (``gravity(q)`` and ``inverse_dynamics(q, dq, ddq)``, e.g. the
    plant's) and finite effort limits (``robot.effort_limits``), the default motion
    respects the actuators (docs/method.md §13): if the gravity torque at the home
    exceeds :data:`HOME_LOAD` of a limit, the home moves to
    :func:`low_gravity_home` (unless ``home`` is given); if the inverse-dynamics
    torque along the motion exceeds :data:`MOTION_LOAD`, the amplitude shrinks.
    Robots whose default motion loads them less (ur5, panda) are unchanged.
    Each joint's amplitudes also shrink so that its peak speed stays inside
    :data:`VELOCITY_LOAD` of its velocity limit (``robot.velocity_limits``,
    :func:`within_rate_limits`; no default arm is that slow).
    """
    lower, upper, neutral = robot.lower_limits, robot.upper_limits, robot.neutral()
    effort = np.asarray(getattr(robot, "effort_limits", np.full(len(neutral), np.inf)),
                        dtype=float)
    velocity = getattr(robot, "velocity_limits", None)
    acceleration = getattr(robot, "acceleration_limits", None)

    def build(**settings) -> SumOfSines:
        motion = excitation_trajectory(lower, upper, neutral, **settings)
        return within_rate_limits(motion, velocity, acceleration)

    traj = build(**options)
    if dynamics is None or not (np.isfinite(effort) & (effort > 0.0)).any():
        return traj
    if "home" not in options and effort_load(dynamics.gravity(traj.offsets), effort) > HOME_LOAD:
        home = low_gravity_home(traj.offsets, lower, upper, effort, dynamics.gravity,
                                margin=options.get("margin", EXCITATION_MARGIN))
        options = dict(options, home=home)
        traj = build(**options)
    amplitude = float(options.get("amplitude", EXCITATION_AMPLITUDE))
    times = np.arange(0.0, LOAD_CHECK_SPAN, LOAD_CHECK_STEP)
    for _ in range(SHRINK_STEPS):
        peak = max(effort_load(dynamics.inverse_dynamics(*traj(float(t))), effort)
                   for t in times)
        if peak <= MOTION_LOAD:
            break
        amplitude *= AMPLITUDE_SHRINK
        traj = build(**dict(options, amplitude=amplitude))
    return traj
