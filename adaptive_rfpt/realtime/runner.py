"""The paced control loop: a controller drives a :class:`~.interface.RobotInterface`
at a fixed rate, one deadline per period.

One cycle ``k`` (release ``t0 + k T``, deadline ``t0 + (k + 1) T``, see
:mod:`.pacing`; docs/method.md §12, the paced loop), in this order:

1. wait for the release (sleep, then a short spin);
2. read ``q_k, dq_k`` from the robot (the latency clock starts when it returns);
3. the response of the previous cycle: the acceleration estimated from the
   velocities (:class:`~adaptive_rfpt.controllers.AccelerationEstimator`, a real
   robot has no acceleration sensor) and the controller's ``update`` with the
   torque that was sent;
4. the nominal motion at ``t_k = k T`` and the controller's torque
   (:meth:`~adaptive_rfpt.controllers.RobotController.command`), clipped to the
   effort limits when given;
5. send it (the latency clock stops: ``latency_k`` = read → send) and log the row
   (:func:`~adaptive_rfpt.simulation.cycle_log.log_row`, the simulation's law; its
   ``ddq`` comes one cycle later, :func:`~adaptive_rfpt.simulation.cycle_log.log_response`);
6. with a live view (:class:`~.view.LiveView`), write ``t_k, q_k, qN_k`` into its
   shared block (one compiled call, after the send: not in the latency).

The clock is read once more between 4 and 5 (``computed``), so the latency
splits into the controller's part (read → computed) and the send's.

A cycle is a deadline miss when its torque was sent after its deadline. The
cycle keeps no memory once warmed up (the controller's arrays, preallocated
log rows written by a compiled kernel), so the garbage collector is switched
off during the run: no collection pauses a cycle. After the last cycle the
loop reads once more for the last response, then stops the robot. Ctrl-C
(``KeyboardInterrupt``) stops the robot too and keeps the rows whose response
was read (status ``interrupted``); a torque that is not finite stops it with
status ``diverged``.

With ``scheduling`` (:class:`~.scheduling.Scheduling`: a real-time priority, a
CPU, locked memory) the settings hold from the warm-up to the last cycle and
are undone after it; the view is opened before them, so its viewer keeps the
normal policy.
"""

from __future__ import annotations

import gc
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..budget import check_run_budget
from ..controllers import AccelerationEstimator, RobotController
from ..controllers.acceleration_estimate import DEFAULT_CUTOFF, estimate_acceleration
from ..kernels import kernel
from ..simulation.cycle_log import CycleLog, log_response, log_row
from ..simulation.plant import saturate
from ..simulation.result import SimulationResult
from ..simulation.tracking import LOST_TRACKING, lost_tracking
from ..trajectories import SumOfSines, sines_motion
from .interface import RobotInterface
from .pacing import SPIN, Pacer
from .scheduling import Scheduling
from .state_buffer import publish_state
from .view import LiveView

#: Cycles run at the start state before the clock starts (loads every compiled kernel).
WARM_UP = 25
#: How often [s of wall time] the progress callback is called.
REPORT_EVERY = 0.1


@kernel
def all_finite(x) -> bool:
    """Whether every entry of ``x`` is finite."""
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return False
    return True


@dataclass
class RealtimeProgress:
    """Passed to a progress callback (the fields
    :class:`~adaptive_rfpt.cli.run_progress.ProgressBar` shows): time along the motion
    [s], its end [s], cycles done, wall time [s], the current max |e| and the
    deadline misses so far."""

    t: float
    duration: float
    cycles: int
    wall_time: float
    max_abs_error: float
    deadline_misses: int

    @property
    def real_time_factor(self) -> float:
        return self.t / self.wall_time if self.wall_time > 0 else math.inf


@dataclass
class RealtimeRun:
    """What a paced run produced: the ``result`` (rows whose response was read),
    and per cycle, on the loop's clock [s], ``release``, ``read`` (when the state
    was in), ``sent`` (when the torque was out) and the robot's ``stamp`` of the
    state; ``deadline`` per cycle; ``interrupted``: stopped by Ctrl-C; ``computed``
    (when the torque was ready to send; None: not recorded)."""

    result: SimulationResult
    release: np.ndarray
    read: np.ndarray
    sent: np.ndarray
    stamp: np.ndarray
    deadline: np.ndarray
    interrupted: bool = False
    metadata: dict[str, Any] = field(default_factory=dict)
    computed: np.ndarray | None = None

    @property
    def latency(self) -> np.ndarray:
        """Compute latency read → send per cycle [s]."""
        return self.sent - self.read

    @property
    def period(self) -> np.ndarray:
        """Time between consecutive reads [s], one fewer than the cycles."""
        return np.diff(self.read)

    @property
    def misses(self) -> np.ndarray:
        """Per cycle: the torque was sent after the cycle's deadline."""
        return self.sent > self.deadline

    def parts(self) -> dict[str, np.ndarray]:
        """Per cycle [s]: ``read`` (release → the state in: the robot's read, for
        MuJoCo any catching up), ``compute`` (state in → torque ready: estimate,
        update, reference, command, clipping) and ``send`` (torque ready → out:
        for MuJoCo the period's integration). ``compute + send`` is the latency."""
        computed = self.sent if self.computed is None else self.computed
        return {"read": self.read - self.release, "compute": computed - self.read,
                "send": self.sent - computed}

    def timing(self) -> dict[str, Any]:
        """``latency_us`` and ``period_us`` (p50, p99, p999, max [µs]), ``deadline_misses``,
        ``cycles`` and ``parts_us`` (the same statistics of :meth:`parts`; JSON-able)."""
        return {"cycles": int(self.sent.size), "latency_us": percentiles_us(self.latency),
                "period_us": percentiles_us(self.period),
                "deadline_misses": int(np.count_nonzero(self.misses)),
                "parts_us": {key: percentiles_us(value) for key, value in self.parts().items()}}


def percentiles_us(seconds: np.ndarray) -> dict[str, float | None]:
    """``{p50, p99, p999, max}`` of ``seconds`` in µs (None for no samples)."""
    if seconds.size == 0:
        return {key: None for key in ("p50", "p99", "p999", "max")}
    us = 1e6 * np.asarray(seconds, dtype=float)
    p50, p99, p999 = np.percentile(us, [50.0, 99.0, 99.9])
    return {"p50": float(p50), "p99": float(p99), "p999": float(p999), "max": float(us.max())}


class RealtimeLoop:
    """``controller`` (a reset-able :class:`~adaptive_rfpt.controllers.RobotController`)
    drives ``robot`` along ``trajectory`` (``t -> (qN, dqN, ddqN)``, compiled when a
    :class:`~adaptive_rfpt.trajectories.SumOfSines`) with period ``period`` [s].

    ``torque_limit`` (n,) [N m or N]: the torque sent is clipped to it (None: not
    clipped); ``cutoff`` [Hz]: the acceleration estimate's low-pass; ``spin`` [s]:
    the busy wait before each release (``math.inf``: spin through the whole wait,
    never sleep); ``clock``/``sleep``: the loop's time; ``view``: a
    :class:`~.view.LiveView` shown during the run (opened by :meth:`run`
    unless already open, closed by it); ``scheduling``: a :class:`~.scheduling.Scheduling` applied
    during the paced cycles.
    """

    def __init__(self, robot: RobotInterface, controller: RobotController, trajectory, *,
                 period: float, torque_limit: np.ndarray | None = None,
                 cutoff: float = DEFAULT_CUTOFF, spin: float = SPIN,
                 clock: Callable[[], float] = time.perf_counter,
                 sleep: Callable[[float], None] = time.sleep, view: LiveView | None = None,
                 scheduling: Scheduling | None = None):
        if not isinstance(robot, RobotInterface):
            raise TypeError(f"robot must implement RobotInterface (start, read, send, stop), "
                            f"got {type(robot).__name__}")
        n = controller.n
        if len(robot.joint_names) != n:
            raise ValueError(f"the robot has {len(robot.joint_names)} joints, the controller "
                             f"{n}")
        self.robot, self.controller, self.trajectory = robot, controller, trajectory
        self.pacer = Pacer(period, spin=spin, clock=clock, sleep=sleep)
        self.period = self.pacer.period
        self.clock = clock
        self.limit = None if torque_limit is None else np.array(torque_limit, dtype=float)
        self.estimator = AccelerationEstimator(cutoff)
        self.n = n
        if view is not None and view.n != n:
            raise ValueError(f"the view shows {view.n} joints, the controller has {n}")
        self.view, self.scheduling = view, scheduling

    def run(self, duration: float, *, progress: Callable[[RealtimeProgress], None] | None
            = None, metadata: dict | None = None, theta_true: np.ndarray | None = None
            ) -> RealtimeRun:
        """Run ``round(duration / period)`` cycles (at least 2); see the module docs.
        A log of every cycle that would not fit in memory raises
        :class:`~adaptive_rfpt.budget.RunBudgetError` before the robot starts, a
        refused scheduling a :class:`~.scheduling.SchedulingError` (the robot not
        started)."""
        cycles = max(int(round(duration / self.period)), 2)
        n, c, T = self.n, self.controller, self.period
        p = c.space.dim
        check_run_budget(cycles * T, T, 1, n, p)  # the log of every cycle fits in memory
        q, dq = np.zeros(n), np.zeros(n)
        qN, dqN, ddqN = np.zeros(n), np.zeros(n), np.zeros(n)
        sent_tau, saturated = np.zeros(n), np.zeros(n, dtype=np.int64)
        # every row in one chunk: no flush (a copy) inside the paced cycles
        log = CycleLog(cycles, 1, n, p, chunk=cycles, zero_fields=("friction",))
        rows_log, no_friction, later = log.kernel_data, np.zeros(n), np.zeros(n)
        release, read, computed, sent, stamp = (np.full(cycles, np.nan) for _ in range(5))
        reference = self._reference(qN, dqN, ddqN)
        limit = self.limit
        estimator, robot, pacer, clock = self.estimator, self.robot, self.pacer, self.clock
        view = self.view
        if view is not None:
            view.open()  # a viewer that cannot start is reported; the run goes on (Ctrl-C
            # while it starts ends it and stops the run, before the robot starts)
        shown = view.buffer.block if view is not None and view.running else None
        try:
            applied, unschedule = (self.scheduling.apply() if self.scheduling is not None
                                   else (None, lambda: None))
        except BaseException:
            if view is not None:
                view.close()
            raise
        try:
            robot.start()
            robot.read(q, dq)
            self._warm_up(q, dq, reference, qN, dqN, ddqN, sent_tau, saturated, log, shown)
            robot.start()  # the warm-up took time: the clock starts now
            first_stamp = robot.read(q, dq)
            estimator.reset(T, dq, first_sample=True)
            est_settings, est_state = estimator.settings, estimator.state
            est_joints, estimate = estimator.joints, estimator.estimate
            valid = estimator.all_valid
            e, S, ddq_des, a, theta = c.e, c.S, c.ddq_des, c.a, c.theta
            status, message, interrupted = "completed", "", False
            done = 0  # rows whose response was read
            pacer.start()
            wall0 = pacer.t0
            next_report = wall0 + REPORT_EVERY
            k = 0
            collecting = gc.isenabled()
            gc.disable()  # the cycle keeps nothing: no collection pause in it
            try:
                for k in range(cycles):
                    release[k] = pacer.wait(k)
                    stamp[k] = robot.read(q, dq)
                    read[k] = clock()
                    if k > 0:
                        estimate_acceleration(est_settings, est_state, est_joints, estimate, dq,
                                              valid)
                        c.update(estimate, sent_tau)
                        log_response(rows_log, estimate)
                        done = k
                    reference(k * T)
                    tau = c.command(q, dq, qN, dqN, ddqN)
                    if not all_finite(tau):
                        status, message = "diverged", (f"the controller's torque is not finite at "
                                                       f"t = {k * T:.6g} s: the robot was stopped")
                        break
                    if limit is not None:
                        saturate(limit, tau, sent_tau, saturated)
                    else:
                        np.copyto(sent_tau, tau)
                    computed[k] = clock()
                    robot.send(sent_tau)
                    sent[k] = clock()
                    log_row(rows_log, k * T, q, dq, later, qN, dqN, ddqN, S, sent_tau, ddq_des,
                            a, no_friction, theta)
                    if shown is not None:
                        publish_state(shown, k * T, q, qN)
                    if progress is not None and sent[k] >= next_report:
                        progress(RealtimeProgress(k * T, cycles * T, k + 1, sent[k] - wall0,
                                                  float(np.max(np.abs(e))), self._misses(
                                                      sent, pacer, k)))
                        next_report = clock() + REPORT_EVERY
                else:
                    pacer.wait(cycles)
                    robot.read(q, dq)
                    estimate_acceleration(est_settings, est_state, est_joints, estimate, dq, valid)
                    log_response(rows_log, estimate)
                    done = cycles
            except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM/SIGHUP raised as one
                status, message, interrupted = "interrupted", (
                    f"{exc or 'interrupted (Ctrl-C)'} after {done} of {cycles} cycles"), True
            finally:
                robot.stop()
                unschedule()  # the rest (the result, the view's close) at the normal policy
                if collecting:
                    gc.enable()
            rows = done
            sent, read = sent[:rows], read[:rows]
            deadline = pacer.t0 + (np.arange(rows) + 1) * T
            log.keep(rows)
            result = log.result(
                joint_names=list(robot.joint_names), parameter_names=list(c.space.names),
                metadata={"dt": T, "duration": cycles * T, "controller": c.name,
                          "theta_true": theta_true, "realtime": True, **(metadata or {})},
                status=status, message=message)
            if theta_true is None:
                del result.metadata["theta_true"]
            if limit is not None:
                result.metadata["saturation"] = {"saturated_cycles": saturated.tolist()}
            spin_only = math.isinf(pacer.spin)
            result.metadata["pacing"] = {"spin_us": None if spin_only else 1e6 * pacer.spin,
                                         "spin_only": spin_only}
            if applied is not None:
                result.metadata["scheduling"] = applied
            if status == "completed":
                lost = lost_tracking(result.t, result.e, result.qN, result.joint_names)
                if lost:
                    result.status, result.message = LOST_TRACKING, lost
            run = RealtimeRun(result, release[:rows], read, sent, stamp[:rows] - first_stamp,
                              deadline, interrupted=interrupted, computed=computed[:rows])
            result.metadata["timing"] = run.timing()
            if view is not None:
                result.metadata["view"] = view.close().to_dict()
            return run
        finally:
            unschedule()
            if view is not None:
                view.close()

    @staticmethod
    def _misses(sent: np.ndarray, pacer: Pacer, k: int) -> int:
        deadlines = pacer.t0 + (np.arange(k + 1) + 1) * pacer.period
        return int(np.count_nonzero(sent[:k + 1] > deadlines))

    def _reference(self, qN, dqN, ddqN) -> Callable[[float], None]:
        """``reference(t)``: the nominal motion at ``t`` into ``qN, dqN, ddqN``."""
        trajectory = self.trajectory
        if isinstance(trajectory, SumOfSines) and trajectory.n == self.n:
            sines, offsets, hold = trajectory.kernel_data

            def compiled(t: float) -> None:
                sines_motion(sines, offsets, hold, t, qN, dqN, ddqN)

            return compiled

        def python(t: float) -> None:  # a trajectory of one's own allocates its arrays
            for out, value in zip((qN, dqN, ddqN), trajectory(t), strict=True):
                out[:] = value

        return python

    def _warm_up(self, q, dq, reference, qN, dqN, ddqN, sent_tau, saturated,
                 log: CycleLog, shown: np.ndarray | None) -> None:
        """:data:`WARM_UP` cycles of every call at the start state, so that loading the compiled
        kernels is not the first cycle's latency; the controller then starts anew."""
        c = self.controller
        c.reset(self.period)
        self.estimator.reset(self.period, dq, first_sample=True)
        est = self.estimator
        est_settings, est_state, est_joints, estimate = (est.settings, est.state, est.joints,
                                                         est.estimate)
        no_friction = np.zeros(self.n)
        for _ in range(WARM_UP):  # beyond a safeguard check (every 10 cycles by default)
            reference(0.0)
            tau = c.command(q, dq, qN, dqN, ddqN)
            all_finite(tau)
            if self.limit is not None:
                saturate(self.limit, tau, sent_tau, saturated)
            estimate_acceleration(est_settings, est_state, est_joints, estimate, dq,
                                  est.all_valid)
            c.update(estimate, sent_tau)
            log_row(log.kernel_data, 0.0, q, dq, estimate, qN, dqN, ddqN, c.S, sent_tau,
                    c.ddq_des, c.a, no_friction, c.theta)
            log_response(log.kernel_data, estimate)
            log.keep(0)
            if shown is not None:
                publish_state(shown, 0.0, q, qN)
        saturated[:] = 0
        sent_tau[:] = 0.0
        c.reset(self.period)


__all__ = ["RealtimeLoop", "RealtimeProgress", "RealtimeRun", "percentiles_us"]
