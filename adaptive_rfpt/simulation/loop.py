"""The closed loop: reference → control → plant → tuning → integration (SPEC section 5)."""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import __version__
from ..dynamics import SingularInertiaError
from .events import event_schedule, fire_events
from .integrators import get_integrator
from .result import JOINT_ARRAYS, SimulationResult

_isfinite = np.isfinite

#: A state component beyond this magnitude (rad, m, rad/s, m/s) counts as divergence.
DIVERGENCE_BOUND = 1e4


class SimulationError(RuntimeError):
    """A run stopped early; ``result`` holds what was computed until then."""

    def __init__(self, message: str, result: SimulationResult):
        super().__init__(message)
        self.result = result


class DivergenceError(SimulationError):
    """The state became non-finite or left the bound; the message says when and why."""


class SimulationInterrupted(KeyboardInterrupt):
    """Ctrl-C during a run; ``result`` holds the partial result."""

    def __init__(self, message: str, result: SimulationResult):
        super().__init__(message)
        self.result = result


@dataclass
class Progress:
    """Passed to a progress callback: simulated time [s], its end [s], cycles
    done, wall time [s] and the current max |e| over the joints."""

    t: float
    duration: float
    cycles: int
    wall_time: float
    max_abs_error: float

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return self.t / self.wall_time if self.wall_time > 0 else math.inf


class _Log:
    """Preallocated log rows, one every ``every`` cycles."""

    def __init__(self, cycles: int, every: int, n: int, p: int):
        rows = (cycles - 1) // every + 1 if cycles > 0 else 0
        self.every = every
        self.rows = 0
        self.t = np.empty(rows)
        self.joint = {name: np.empty((rows, n)) for name in JOINT_ARRAYS}
        self.theta_hat = np.empty((rows, p))

    def due(self, k: int) -> bool:
        """Whether cycle ``k`` gets a row (the caller builds ``values`` only then)."""
        return k % self.every == 0

    def record(self, k: int, t: float, values: dict[str, np.ndarray], theta: np.ndarray) -> None:
        if k % self.every:
            return
        r = self.rows
        if r == self.t.size:
            raise RuntimeError(f"log full: {r} rows preallocated, cycle {k} wants one more")
        self.t[r] = t
        for name, arr in self.joint.items():
            arr[r] = values[name]
        self.theta_hat[r] = theta
        self.rows = r + 1

    def result(self, **kwargs: Any) -> SimulationResult:
        """The rows written so far; a full log hands over its buffers without a copy."""
        r = self.rows

        def rows(arr: np.ndarray) -> np.ndarray:
            return arr if r == len(arr) else arr[:r].copy()

        arrays = {name: rows(arr) for name, arr in self.joint.items()}
        return SimulationResult(t=rows(self.t), theta_hat=rows(self.theta_hat), **arrays, **kwargs)


def simulate(
    plant,
    controller,
    trajectory: Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]],
    *,
    duration: float,
    dt: float = 1e-4,
    integrator: str = "euler",
    q0: np.ndarray | None = None,
    dq0: np.ndarray | None = None,
    log_every: int = 1,
    theta_true: np.ndarray | None = None,
    metadata: dict[str, Any] | None = None,
    progress: Callable[[Progress], None] | None = None,
    progress_every: float = 0.1,
    divergence_bound: float = DIVERGENCE_BOUND,
    sensor=None,
    events=(),
    fast: bool | None = None,
) -> SimulationResult:
    """Run ``controller`` on ``plant`` along ``trajectory`` for ``duration`` [s].

    ``dt`` [s] is the control period and integration step; ``integrator`` one of
    ``euler`` (normative for the paper), ``semi-implicit-euler``, ``rk4``;
    ``q0, dq0`` default to the trajectory at t = 0 (``metadata["initial_state"]``
    records the state used; the integrated error starts at 0); one log row every
    ``log_every`` cycles; ``progress`` is called every ``progress_every``
    seconds of wall time. ``sensor`` (a
    :class:`~adaptive_rfpt.simulation.sensors.SensorModel`): the controller's
    step sees the measured ``q, dq`` and its update the estimated ``ddq``;
    the logged ``q, dq, ddq`` stay the plant's and ``e`` is the true
    ``qN − q``; a sensor with faults holds the last valid value of a faulty
    sample (``metadata["sensor_faults"]`` counts them). ``plant.torque_limit``
    (not None): the torque is clipped to ``±limit`` before the plant gets it;
    the logged ``tau`` and the tuning's torque are the applied (clipped) one,
    ``metadata["saturation"]`` counts the saturated cycles per joint.
    ``events``: plant events (:mod:`~adaptive_rfpt.simulation.events`), applied
    at the start of their cycle and recorded in ``metadata["events"]``; the
    plant's original dynamics are restored when the run ends. A controller
    with an RFPT reports its convergence monitor in ``metadata["rfpt_monitor"]``
    and ``metadata["rfpt_warnings"]``. Raises :class:`DivergenceError` (non-finite state,
    a singular plant, or a state beyond ``divergence_bound``) and
    :class:`SimulationInterrupted` (Ctrl-C), both carrying the partial result.

    ``fast``: the compiled cycle of :mod:`._fast_loop` (issue 7; needs numba,
    the ``fast`` extra). None (default): taken when numba is available (and
    ``ADAPTIVE_RFPT_NO_NUMBA`` is not set) and the run fits it (explicit
    Euler, no sensor, events, saturation or external force, a diagonal
    Slotine-Li controller with Gram-Schmidt tuning, a SumOfSines, ...);
    False: always this NumPy loop; True: the fast path or a ValueError saying
    why it does not fit (without numba its kernels run as plain Python, slowly).
    Both give the same results to rounding (rtol 1e-12);
    ``metadata["fast"]`` says which one ran.
    """
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a positive finite number of seconds, got {dt!r}")
    if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be a positive finite number of seconds, got {duration!r}")
    if dt > duration:
        raise ValueError(f"dt = {dt} s is longer than the duration {duration} s")
    if int(log_every) != log_every or log_every < 1:
        raise ValueError(f"log_every must be a whole number >= 1, got {log_every!r}")
    log_every = int(log_every)
    step = get_integrator(integrator)
    n = plant.n
    if controller.n != n:
        raise ValueError(f"the controller has {controller.n} joints but the plant has {n}")
    cycles = int(round(duration / dt))
    qN, dqN, _ = trajectory(0.0)
    q = np.array(qN if q0 is None else q0, dtype=float).reshape(n)
    dq = np.array(dqN if dq0 is None else dq0, dtype=float).reshape(n)
    z = plant.initial_state()
    controller.reset(dt)
    if sensor is not None:  # -- sensor hook (simulation/sensors.py) --
        sensor.reset(dt, q, dq)
    log = _Log(cycles, log_every, n, controller.theta.size)
    names = list(getattr(plant.dynamics, "joint_names", [f"q{i}" for i in range(n)]))
    meta: dict[str, Any] = {
        "dt": float(dt),
        "duration": float(duration),
        "integrator": integrator,
        "log_every": log_every,
        "controller": getattr(controller, "name", type(controller).__name__),
        "version": __version__,
    }
    robot = getattr(plant.dynamics, "robot", None)
    if robot is not None:
        meta["robot"] = robot.spec
    if theta_true is not None:
        meta["theta_true"] = np.asarray(theta_true, dtype=float).tolist()
    if sensor is not None:
        meta["sensor"] = sensor.to_dict()
    # The state the run started from (xi_0 = 0); "reference": q0, dq0 were not given.
    meta["initial_state"] = {"q": q.tolist(), "dq": dq.tolist(),
                             "source": "reference" if q0 is None and dq0 is None else "given"}
    meta.update(metadata or {})
    # -- reliability hooks: torque saturation and plant events (simulation/events.py) --
    limit = getattr(plant, "torque_limit", None)
    saturated = None if limit is None else np.zeros(n, dtype=np.int64)
    saturation_first = None
    schedule = event_schedule(events, plant, dt, cycles, space=getattr(controller, "space", None),
                              theta_true=theta_true)
    next_event = schedule[0][0] if schedule else -1
    event_records: list[dict[str, Any]] = []
    original_dynamics = plant.dynamics
    runner = None
    meta["fast"] = False

    # Finite, so that an infinite state fails the loop's fast test too.
    fast_bound = min(float(divergence_bound), sys.float_info.max)
    status, message, error = "completed", "", None
    wall0 = time.perf_counter()
    next_report = wall0 + progress_every
    k = 0
    try:
        if runner is not None:
            runner.start(q, dq, z, dt)

            def report(t_now, done_cycles, wall_now, max_err):
                progress(Progress(t_now, duration, done_cycles, wall_now, max_err))

            runner.run(cycles, log, fast_bound, _Diverged,
                       lambda t_, q_, dq_, z_, _b: _check_state(t_, q_, dq_, z_, divergence_bound),
                       None if progress is None else (report, progress_every))
        for k in range(cycles if runner is None else 0):
            t = k * dt
            if k == next_event:  # -- plant events --
                next_event = fire_events(schedule, k, plant, event_records)
            qN, dqN, ddqN = trajectory(t)
            if sensor is None:
                out = controller.step(q, dq, qN, dqN, ddqN)
            else:  # -- sensor hook: the controller sees measurements --
                out = controller.step(*sensor.measure(q, dq), qN, dqN, ddqN)
            tau = out.tau
            if not _isfinite(tau).all():
                raise _Diverged(t, f"the controller's torque is not finite ({tau})")
            if limit is not None:  # -- torque saturation: the plant gets the clipped torque --
                applied = np.minimum(np.maximum(tau, -limit), limit)
                hit = applied != tau
                if hit.any():
                    saturated += hit
                    saturation_first = t if saturation_first is None else saturation_first
                    tau = applied
            ddq, force, dz = plant.acceleration(t, q, dq, z, tau)
            if limit is None:
                controller.update(ddq if sensor is None else sensor.acceleration())
            else:
                controller.update(ddq if sensor is None else sensor.acceleration(), tau)
            sig = out.signals
            if log.due(k):
                log.record(
                    k,
                    t,
                    {
                        "q": q,
                        "dq": dq,
                        "ddq": ddq,
                        "qN": qN,
                        "dqN": dqN,
                        "ddqN": ddqN,
                        "e": sig.e if sensor is None else qN - q,
                        "S": sig.S,
                        "tau": tau,
                        "ddq_des": sig.ddq_des,
                        "a": out.a,
                        "friction": force,
                    },
                    out.theta,
                )
            q, dq, z = step(plant, t, dt, q, dq, z, tau, ddq, dz)
            # Fast test first (NaN fails every comparison); the full one says why.
            if not (
                np.abs(q).max() <= fast_bound
                and np.abs(dq).max() <= fast_bound
                and (np.size(z) == 0 or _isfinite(z).all())
            ):
                _check_state(t + dt, q, dq, z, divergence_bound)
            if progress is not None and time.perf_counter() >= next_report:
                progress(
                    Progress(
                        t + dt,
                        duration,
                        k + 1,
                        time.perf_counter() - wall0,
                        float(np.max(np.abs(sig.e))),
                    )
                )
                next_report = time.perf_counter() + progress_every
    except _Diverged as exc:
        status, message, error = "diverged", str(exc), DivergenceError
        k = k if runner is None else runner.k
    except SingularInertiaError as exc:
        status, error = "diverged", DivergenceError
        k = k if runner is None else runner.k
        message = f"diverged at t = {k * dt:.6g} s: {exc}"
    except KeyboardInterrupt:
        status, error = "interrupted", SimulationInterrupted
        k = k if runner is None else runner.k
        message = f"interrupted at t = {k * dt:.6g} s"
    finally:
        plant.dynamics = original_dynamics
        if runner is not None:
            k = runner.k if status == "completed" else k
            runner.finish(log)
    wall = time.perf_counter() - wall0
    simulated = (k + 1) * dt if status == "completed" else k * dt
    done = cycles if status == "completed" else k
    rfpt_first = _reliability_metadata(meta, controller, sensor, dt, done, limit, saturated,
                                       saturation_first, event_records)
    if status == "diverged" and rfpt_first is not None:
        message += f" (the RFPT left its convergence region first at t = {rfpt_first:.6g} s)"
    meta["wall_time"] = wall
    meta["real_time_factor"] = simulated / wall if wall > 0 else math.inf
    result = log.result(
        joint_names=names,
        parameter_names=list(controller.space.names),
        metadata=meta,
        status=status,
        message=message,
    )
    if progress is not None and status == "completed":
        progress(
            Progress(
                simulated,
                duration,
                cycles,
                wall,
                float(np.max(np.abs(result.e[-1]))) if len(result.t) else 0.0,
            )
        )
    if error is not None:
        raise error(message, result)
    return result


def _reliability_metadata(meta, controller, sensor, dt, cycles, limit, saturated, first,
                          event_records) -> float | None:
    """Saturation, plant events, sensor faults and the RFPT monitor into ``meta``;
    returns when the RFPT first left its convergence region (None: never)."""
    if limit is not None:
        meta["saturation"] = {
            "limit": [float(x) if math.isfinite(x) else None for x in limit],
            "saturated_cycles": saturated.tolist(),
            "cycles": int(cycles),
            "first_time": first,
        }
    if event_records:
        meta["events"] = event_records
    stats = getattr(sensor, "fault_statistics", None)
    if stats is not None and stats() is not None:
        meta["sensor_faults"] = stats()
    rfpt = getattr(controller, "rfpt", None)
    if rfpt is None or not hasattr(rfpt, "diagnostics"):
        return None
    report = rfpt.diagnostics(dt)
    meta["rfpt_warnings"] = report.pop("warnings")
    meta["rfpt_monitor"] = report
    return report["first_time"]


class _Diverged(Exception):
    def __init__(self, t: float, cause: str):
        super().__init__(f"diverged at t = {t:.6g} s: {cause}")


def _check_state(t: float, q, dq, z, bound: float) -> None:
    for name, x in (("q", q), ("dq", dq), ("friction state z", z)):
        if not np.all(np.isfinite(x)):
            raise _Diverged(t, f"{name} is not finite ({x})")
    worst = max(float(np.max(np.abs(q))), float(np.max(np.abs(dq))))
    if worst > bound:
        raise _Diverged(t, f"|q| or |dq| reached {worst:.3g}, beyond the bound {bound:g}")
