"""``simulate``: validation, metadata, logging and partial results around a
:class:`~.closed_loop.ClosedLoop` (docs/method.md §12)."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import __version__
from ..budget import check_run_budget
from ..kernels import NUMBA_ENABLED
from .closed_loop import ClosedLoop, Diverged
from .cycle_log import CycleLog
from .events import checked_events, event_cycle
from .loop_settings import LOG, LOOP
from .result import SimulationResult
from .run_length import end_problem, run_cycles, step_problem
from .stiffness import lugre_stiffness_hint
from .tracking import LOST_TRACKING, lost_tracking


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


def simulate(
    plant,
    controller,
    trajectory: Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]],
    *,
    duration: float,
    dt: float = LOOP.default("dt"),
    integrator: str = LOOP.default("integrator"),
    q0: np.ndarray | None = None,
    dq0: np.ndarray | None = None,
    log_every: int = LOG.default("log_every"),
    theta_true: np.ndarray | None = None,
    metadata: dict[str, Any] | None = None,
    progress: Callable[[Progress], None] | None = None,
    progress_every: float = 0.1,
    divergence_bound: float = LOOP.default("divergence_bound"),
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
    and ``metadata["rfpt_warnings"]``. A run that completes but ends farther from
    the nominal motion than the motion is large has the status ``lost-tracking``
    (:mod:`~.tracking`). Raises :class:`DivergenceError` (non-finite state,
    a singular plant, or a state beyond ``divergence_bound``) and
    :class:`SimulationInterrupted` (Ctrl-C), both carrying the partial result.

    The cycle is a :class:`~.closed_loop.ClosedLoop` (compiled laws; plain
    Python with ``ADAPTIVE_RFPT_NO_NUMBA=1``, the same numbers bit for bit);
    ``metadata["compiled"]`` says which ran. ``fast`` is accepted for
    compatibility and ignored (there is one cycle).
    """
    LOOP.check({"duration": duration, "dt": dt, "integrator": integrator,
                "divergence_bound": divergence_bound})
    LOG.check({"log_every": log_every})
    problem = step_problem(dt, duration)
    if problem is not None:
        raise ValueError(f"dt = {problem}")
    log_every = int(log_every)
    n = plant.n
    if controller.n != n:
        raise ValueError(f"the controller has {controller.n} joints but the plant has {n}")
    # What the run needs before anything is allocated (adaptive_rfpt.budget).
    check_run_budget(duration, dt, log_every, n, controller.theta.size)
    cycles = run_cycles(duration, dt)
    events = checked_events(events)
    for event in events:
        problem = end_problem(event_cycle(event, dt), event.time, cycles, dt)
        if problem is not None:
            raise ValueError(f"the event at t = {problem}")
    original_dynamics = plant.dynamics
    loop = ClosedLoop(plant, controller, trajectory, dt=dt, integrator=integrator, sensor=sensor,
                      events=events, divergence_bound=divergence_bound, theta_true=theta_true)
    try:
        loop.reset(q0, dq0)
    except BaseException:
        plant.dynamics = original_dynamics
        raise
    q, dq = loop.q.copy(), loop.dq.copy()
    log = CycleLog(cycles, log_every, n, controller.theta.size,
                   zero_fields=() if plant.friction else ("friction",))
    names = list(getattr(plant.dynamics, "joint_names", [f"q{i}" for i in range(n)]))
    meta: dict[str, Any] = {
        "dt": float(dt),
        "duration": float(duration),
        "integrator": integrator,
        "log_every": log_every,
        "controller": getattr(controller, "name", type(controller).__name__),
        "version": __version__,
        "compiled": NUMBA_ENABLED,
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

    report = None
    if progress is not None:
        def report(done: int, wall_now: float) -> None:
            progress(Progress(done * dt, duration, done, wall_now,
                              float(np.max(np.abs(controller.e)))))

    status, message, error = "completed", "", None
    wall0 = time.perf_counter()
    try:
        loop.run(cycles, log, report, progress_every)
    except Diverged as exc:
        status, message, error = "diverged", str(exc), DivergenceError
    except KeyboardInterrupt:
        status, error = "interrupted", SimulationInterrupted
        message = f"interrupted at t = {loop.cycle * dt:.6g} s"
    finally:
        plant.dynamics = original_dynamics
    wall = time.perf_counter() - wall0
    done = loop.cycle
    simulated = done * dt
    rfpt_first = _reliability_metadata(meta, loop, controller, sensor, dt)
    if status == "diverged" and rfpt_first is not None:
        message += f" (the RFPT left its convergence region first at t = {rfpt_first:.6g} s)"
    if status == "diverged":
        hint = lugre_stiffness_hint(plant, np.asarray(meta["initial_state"]["q"]), dt)
        message += f"; {hint}" if hint else ""
    meta["wall_time"] = wall
    meta["real_time_factor"] = simulated / wall if wall > 0 else math.inf
    result = log.result(
        joint_names=names,
        parameter_names=list(controller.space.names),
        metadata=meta,
        status=status,
        message=message,
    )
    if status == "completed":  # a run that tracked, or one that lost it (docs/method.md §15)
        lost = lost_tracking(result.t, result.e, result.qN, names)
        if lost is not None:
            result.status, result.message = LOST_TRACKING, lost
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


def _reliability_metadata(meta, loop: ClosedLoop, controller, sensor, dt) -> float | None:
    """Saturation, plant events, sensor faults and the RFPT monitor into ``meta``;
    returns when the RFPT first left its convergence region (None: never)."""
    saturation = loop.saturation()
    if saturation is not None:
        meta["saturation"] = saturation
    if loop.event_records:
        meta["events"] = loop.event_records
    stats = sensor.fault_statistics() if sensor is not None else None
    if stats is not None:
        meta["sensor_faults"] = stats
    rfpt = getattr(controller, "rfpt", None)
    if rfpt is None:
        return None
    report = rfpt.diagnostics(dt)
    meta["rfpt_warnings"] = report.pop("warnings")
    meta["rfpt_monitor"] = report
    return report["first_time"]
