"""Plant events: sudden changes of the true plant during a run.

:class:`PayloadChange` is a rigid payload that appears on (or leaves) a link
at a given time: from that control cycle on, the plant's dynamics are those
of :func:`~adaptive_rfpt.robots.perturbation.with_payload` applied to the
plant's robot (the controller is not told; its adaptation has to notice).

The loop (:func:`~adaptive_rfpt.simulation.simulate`, keyword ``events``)
calls :meth:`PayloadChange.prepare` before the first cycle (so a bad payload
fails before the run, and the switch itself costs nothing) and
:meth:`PayloadChange.apply` at the start of the first cycle ``k`` with
``k δt >= time``; it restores the plant's original dynamics when the run ends,
so the same plant can be simulated again. :func:`payload_response` measures
the error spike and the re-convergence time from a result.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..declarations import Component, Setting
from ..dynamics import CartBeamHamperDynamics, RigidBodyDynamics
from ..robots import CartBeamHamperParameters
from ..robots.perturbation import with_payload
from ..value_words import describe_value
from .run_length import end_problem

#: Event types of scenario files (``events = [{type = "payload", ...}]``).
EVENT_TYPES = ("payload",)

#: A payload event's settings (docs/settings.md); besides them a payload takes ``com``,
#: ``inertia`` and ``joint`` (see :class:`PayloadChange`, :func:`payload_problem`).
PAYLOAD = Component(
    "payload event",
    settings=(
        Setting("time", np.float64, None, "when the payload appears (from the first cycle "
                "k with k dt >= time)", unit="s", low=0.0, required=True),
        Setting("mass", np.float64, None, "the payload's mass (negative removes mass)",
                unit="kg", nonzero=True, required=True),
    ),
    doc="A rigid payload that appears on (or leaves) a link during the run; optional "
        "`com` [m, joint frame], `inertia` [kg m^2: 3 moments or 3 x 3] and `joint` "
        "(default: the end link).",
    section="§10",
)
#: The keys of a payload event (scenario files: with ``type = "payload"``).
PAYLOAD_KEYS = (*PAYLOAD.keys, "com", "inertia", "joint")


def payload_problem(key: str, value: Any) -> str | None:
    """What is wrong with the payload event's ``key`` = ``value`` (None: nothing;
    ``value`` None: left out, allowed for the optional keys)."""
    if key in PAYLOAD.keys:
        return PAYLOAD[key].problem(value)
    if value is None:
        return None
    if key == "joint":
        return None if isinstance(value, str) and value else \
            f"must be a joint name, got {describe_value(value)}"
    try:
        shape = np.shape(np.asarray(value, dtype=float))
        finite = bool(np.all(np.isfinite(np.asarray(value, dtype=float))))
    except (TypeError, ValueError):
        shape, finite = None, False
    if key == "com":
        return None if shape == (3,) and finite else \
            f"must be 3 finite numbers [m], got {describe_value(value)}"
    if key == "inertia":
        return None if shape in ((3,), (3, 3)) and finite else \
            f"must be 3 principal moments or a 3 x 3 matrix [kg m^2], got {describe_value(value)}"
    return f"is not a payload key: use {', '.join(PAYLOAD_KEYS)}"


@dataclass
class PayloadChange:
    """At ``time`` [s] the plant's link carried by ``joint`` (default: the last
    joint, the end link) gains a payload of ``mass`` [kg] (negative: loses
    it) at ``com`` [m, joint frame; default the link's centre of mass] with
    rotational inertia ``inertia`` [kg m²] about ``com`` (None: a point
    mass; three principal moments or a 3 × 3 matrix).

    Works on Pinocchio plants (any URDF) and on the closed-form paper plant
    (there the payload must sit on the hamper's axle: ``com`` None or zero,
    ``joint`` None or ``"hamper"``; it adds ``mass`` to m and the inertia
    about the axle, the y axis, to θ).
    """

    time: float
    mass: float
    com: Any = None
    inertia: Any = None
    joint: str | None = None
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for key in PAYLOAD_KEYS:
            problem = payload_problem(key, getattr(self, key))
            if problem is not None:
                raise ValueError(f"payload event {key} {problem}")
        self.time = float(self.time)
        self.mass = float(self.mass)
        if self.com is not None:
            self.com = np.asarray(self.com, dtype=float).tolist()
        if self.inertia is not None:
            self.inertia = np.asarray(self.inertia, dtype=float).tolist()

    # -- the new dynamics --------------------------------------------------------------
    def dynamics_after(self, dynamics):
        """The plant dynamics with the payload (built once per ``dynamics`` object)."""
        key = id(dynamics)
        cached = self._cache.get(key)
        if cached is not None and cached[0] is dynamics:
            return cached[1]
        if isinstance(dynamics, RigidBodyDynamics):
            robot = with_payload(dynamics.robot, self.mass, com=self.com, inertia=self.inertia,
                                 joint=self.joint)
            new = RigidBodyDynamics(robot)
        elif isinstance(dynamics, CartBeamHamperDynamics):
            new = CartBeamHamperDynamics(self._closed_form_parameters(dynamics.params))
        else:
            raise ValueError(
                f"payload events need a Pinocchio or the closed-form plant, not "
                f"{type(dynamics).__name__} (use plant_engine = 'pinocchio')"
            )
        self._cache[key] = (dynamics, new)
        return new

    def _closed_form_parameters(self, p: CartBeamHamperParameters) -> CartBeamHamperParameters:
        if self.joint not in (None, "hamper"):
            raise ValueError("the closed-form plant carries payloads on the hamper only")
        if self.com is not None and np.any(np.asarray(self.com) != 0.0):
            raise ValueError(
                "the closed-form plant needs the payload on the hamper's axle (com = [0, 0, 0]); "
                "use plant_engine = 'pinocchio' for an offset payload"
            )
        inertia = 0.0
        if self.inertia is not None:
            arr = np.asarray(self.inertia, dtype=float)
            inertia = float(arr[1] if arr.shape == (3,) else arr[1, 1])
        m, theta = p.m + self.mass, p.theta + inertia
        if m <= 0.0 or theta <= 0.0:
            raise ValueError(f"a payload of {self.mass:g} kg leaves the hamper with m = {m:g} kg, "
                             f"θ = {theta:g} kg m^2: both must stay > 0")
        return CartBeamHamperParameters(M=p.M, m=m, theta=theta, L=p.L, g=p.g)

    # -- the loop's interface ----------------------------------------------------------
    def prepare(self, plant) -> None:
        """Build the new dynamics before the run (errors surface here)."""
        self.dynamics_after(plant.dynamics)

    def apply(self, plant) -> None:
        """Switch the plant to its dynamics with the payload."""
        plant.dynamics = self.dynamics_after(plant.dynamics)

    def to_dict(self) -> dict[str, Any]:
        """The scenario form: ``{"type": "payload", "time": ..., "mass": ..., ...}``."""
        out: dict[str, Any] = {"type": "payload", "time": self.time, "mass": self.mass}
        for key in ("com", "inertia", "joint"):
            value = getattr(self, key)
            if value is not None:
                out[key] = value
        return out


def event_from_dict(spec: dict[str, Any]) -> PayloadChange:
    """An event from its scenario form (``type`` ``payload``; other keys its fields)."""
    spec = dict(spec)
    kind = spec.pop("type", None)
    if kind != "payload":
        raise ValueError(f"unknown event type {kind!r}: choose one of {', '.join(EVENT_TYPES)}")
    unknown = sorted(set(spec) - set(PAYLOAD_KEYS))
    if unknown:
        raise ValueError(f"unknown payload event keys {unknown}: use {', '.join(PAYLOAD_KEYS)}")
    missing = [k for k in PAYLOAD.required if k not in spec]
    if missing:
        raise ValueError(f"a payload event needs {' and '.join(missing)}")
    return PayloadChange(**spec)


#: The most plant events of a run (each holds a copy of the plant's dynamics).
MAX_EVENTS = 100


def checked_events(events) -> list[PayloadChange]:
    """``events`` as a list, each a plant event; ``TypeError`` naming the first that is
    not, ``ValueError`` for more than :data:`MAX_EVENTS`."""
    try:
        events = list(events)
    except TypeError:
        raise TypeError(f"events must be a list of plant events, got "
                        f"{type(events).__name__}") from None
    if len(events) > MAX_EVENTS:
        raise ValueError(f"{len(events)} plant events: a run takes at most {MAX_EVENTS} (each "
                         "holds a copy of the plant's dynamics); merge the changes or split "
                         "the run")
    for k, event in enumerate(events):
        if not isinstance(event, PayloadChange):
            raise TypeError(f"events[{k}] is a {type(event).__name__}, not a plant event: "
                            "give PayloadChange(...) (adaptive_rfpt.simulation.events)")
    return events


def event_cycle(event, dt: float) -> int:
    """The cycle an event happens in: the first ``k`` with ``k dt >= time``."""
    return max(0, math.ceil(event.time / dt - 1e-9))


def event_schedule(events, plant, dt: float, cycles: int | None, *, space=None,
                   theta_true=None):
    """The loop's plan: ``[(cycle, event, record), ...]`` in time order, each event at
    :func:`event_cycle`. Builds the chained dynamics of payload events up front;
    with ``space`` and ``theta_true`` given, each record also holds the plant's
    Θ after the event (``theta_true``). ``ValueError`` for an event at or after
    the end of a run of ``cycles`` cycles (None: no end)."""
    schedule = []
    dynamics = plant.dynamics
    for event in sorted(events, key=lambda e: e.time):
        k = event_cycle(event, dt)
        problem = None if cycles is None else end_problem(k, event.time, cycles, dt)
        if problem is not None:
            raise ValueError(f"the event at t = {problem}")
        record = dict(event.to_dict(), applied_at=k * dt)
        after = getattr(event, "dynamics_after", None)
        if after is not None:
            dynamics = after(dynamics)
            if space is not None and theta_true is not None:
                record["theta_true"] = np.asarray(space.parameters_of(dynamics)).tolist()
        elif hasattr(event, "prepare"):
            event.prepare(plant)
        schedule.append((k, event, record))
    return schedule


def fire_events(schedule: list, k: int, plant, records: list) -> int:
    """Apply the events planned for cycle ``k`` (removing them from ``schedule``,
    appending their records); returns the cycle of the next event, or -1."""
    while schedule and schedule[0][0] == k:
        _, event, record = schedule.pop(0)
        event.apply(plant)
        records.append(record)
    return schedule[0][0] if schedule else -1


def payload_response(
    result,
    time: float,
    *,
    baseline=None,
    before: float = 1.0,
    window: float = 0.25,
    settle_factor: float = 2.0,
    recovery_fraction: float = 0.1,
) -> dict[str, Any]:
    """The tracking error's response to an event at ``time`` [s].

    The error after the event is taken per joint and per window of ``window``
    seconds (its max |e| there, the *envelope*) and compared with a reference:
    the same envelope of ``baseline`` (the same run without the event) when
    given, else the max |e| over ``[time − before, time)``. Returned:
    ``spike`` (per joint max |e| after the event), ``spike_ratio`` (the
    largest envelope / reference ratio over joints and windows),
    ``worst_joint`` and ``time_of_spike`` [s] (its peak), and
    ``reconvergence_time`` [s after the event]: the end of the last window in
    which some joint's envelope exceeds ``settle_factor`` times its reference
    (0: never exceeded; None: still exceeded in the last window);
    ``recovery_time`` [s after the event]: the end of the first window after
    the peak in which the excess ``x − 1`` of the largest ratio ``x`` is down
    to ``recovery_fraction`` of its peak value (None: not within the result).
    """
    t, e = result.t, np.abs(result.e)
    post = t >= time - 1e-12
    if not post.any():
        raise ValueError(f"the result has no rows after t = {time} s")
    end = float(t[-1])
    edges = np.arange(time, end + 1e-12, window)
    if edges.size < 2 or edges[-1] < end - 1e-12:
        edges = np.append(edges, end + 1e-12)
    tiny = np.finfo(float).tiny

    def envelope(res):
        rows = []
        for lo, hi in zip(edges[:-1], edges[1:], strict=True):
            mask = (res.t >= lo - 1e-12) & (res.t < hi - 1e-12)
            rows.append(np.abs(res.e[mask]).max(axis=0) if mask.any() else np.zeros(res.n))
        return np.array(rows)

    env = envelope(result)
    if baseline is not None:
        ref = np.maximum(envelope(baseline), tiny)
        level = ref[0]
    else:
        pre = (t >= time - before - 1e-12) & (t < time - 1e-12)
        if not pre.any():
            raise ValueError(f"the result has no rows in [{time - before}, {time}) s")
        level = e[pre].max(axis=0)
        ref = np.broadcast_to(np.maximum(level, tiny), env.shape)
    ratios = env / ref
    w, worst = np.unravel_index(int(np.argmax(ratios)), ratios.shape)
    outside = np.any(env > settle_factor * ref, axis=1)
    if not outside.any():
        settle = 0.0
    elif outside[-1]:
        settle = None
    else:
        settle = float(edges[int(np.nonzero(outside)[0][-1]) + 1] - time)
    excess = ratios.max(axis=1) - 1.0
    peak = int(np.argmax(excess))
    recovered = np.nonzero(excess[peak:] <= recovery_fraction * excess[peak])[0]
    recovery = float(edges[peak + int(recovered[0]) + 1] - time) if recovered.size else None
    after = e[post]
    return {
        "time": float(time),
        "level": np.asarray(level).tolist(),
        "spike": after.max(axis=0).tolist(),
        "spike_ratio": float(ratios[w, worst]),
        "worst_joint": result.joint_names[int(worst)],
        "time_of_spike": float(t[post][int(np.argmax(after[:, worst]))]),
        "reconvergence_time": settle,
        "settle_factor": float(settle_factor),
        "recovery_time": recovery,
        "window": float(window),
    }


__all__ = [
    "EVENT_TYPES",
    "PAYLOAD",
    "PAYLOAD_KEYS",
    "PayloadChange",
    "checked_events",
    "event_cycle",
    "event_from_dict",
    "event_schedule",
    "fire_events",
    "payload_problem",
    "payload_response",
]
