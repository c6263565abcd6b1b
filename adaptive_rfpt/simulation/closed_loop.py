"""The closed loop, one control cycle at a time (docs/method.md §12).

:class:`ClosedLoop` runs a :class:`~adaptive_rfpt.controllers.RobotController`
on a :class:`~adaptive_rfpt.simulation.plant.Plant` along a trajectory. One
cycle ``k`` (``t_k = k δt``), in this order:

1. events due in this cycle (payload changes) are applied;
2. reference ``qN, dqN, ddqN`` at ``t_k``;
3. sensor: the measured ``q, dq`` and the acceleration estimate (optional);
4. control: the error signals, the command, the controller's torque;
5. saturation to the effort limits, friction, the external force;
6. plant: the forward dynamics ``ddq_k``;
7. tuning with ``ddq_k`` (or the estimate), the safeguard, the RFPT memory,
   ``ξ += δt e``; the log row of cycle k;
8. integration (explicit Euler, semi-implicit Euler or RK4) and the
   divergence test.

The work is done by three compiled entry kernels (:func:`cycle_start`,
:func:`cycle_torque`, :func:`cycle_finish`, which call the laws of the
controllers, the plant and the sensor) around the Pinocchio calls of the
parameter space's raw regressor blocks and of the forward dynamics; every
tenth cycle (the safeguard's default) a check adds the inertia basis and
:func:`cycle_finish_checked`; with RK4, three stages of :func:`rk4_stage` (each
followed by the forward dynamics at the stage's state) and :func:`rk4_end`
(the same laws as :func:`~.integrators.rk4`). Each kernel takes the loop's
:class:`~.cycle_arrays.CycleArrays`: every array of the loop, the
controller, the sensor and the log, by name, as one argument.
:meth:`ClosedLoop.step` runs one cycle and returns what it computed;
:meth:`ClosedLoop.run` runs many with the same per-cycle code, logging into
a :class:`~.cycle_log.CycleLog`.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from dataclasses import make_dataclass

import numpy as np

from ..controllers.adaptive import (
    CHECK_DUE,
    STEPPED_TWICE,
    RobotController,
    controller_check,
    controller_command,
    controller_finish,
    controller_torque,
    controller_tune,
)
from ..controllers.boundary import joint_vector
from ..disturbances import friction_forces
from ..dynamics import SingularInertiaError
from ..kernels import kernel, record, specialise
from ..trajectories import SumOfSines, sines_motion
from .cycle_arrays import cycle_arrays
from .cycle_log import CycleLog, log_row
from .events import checked_events, event_schedule, fire_events
from .integrators import (
    INTEGRATORS,
    euler_update,
    rk4_combine,
    rk4_stage_state,
    semi_implicit_euler_update,
    within_bound,
)
from .loop_settings import LOOP
from .plant import Plant, saturate
from .result import JOINT_ARRAYS
from .sensors import NEEDS_NOISE, SensorModel, sensor_measure

#: A state component beyond this magnitude (rad, m, rad/s, m/s) counts as divergence
#: (the default of :data:`~.loop_settings.LOOP`'s ``divergence_bound``).
DIVERGENCE_BOUND = LOOP.default("divergence_bound")
#: Integrator codes of the :data:`LOOP` record (the order of ``INTEGRATORS``).
EULER, SEMI_IMPLICIT_EULER, RK4 = range(3)

#: Status bits of the entry kernels (0: the cycle went through).
FLUSH = 1  # the log's chunk is full
CHECK = 2  # the safeguard checks this cycle: the basis, then cycle_finish_checked
NEEDS_RK4 = 4  # the integration is RK4: its stages (rk4_stage, forward dynamics, rk4_end)
NOISE = 8  # the sensor's noise block is used up
NOT_FINITE_TORQUE = 16
NOT_FINITE_DDQ = 32
OUT_OF_BOUND = 64
DOUBLE_STEP = 128  # the controller was stepped outside the loop

#: Settings and state of a loop: ``dt`` [s], the divergence ``bound``, the
#: ``integrator``, whether the reference is a compiled sum of sines, whether
#: there is a sensor, whether the plant saturates (``has_limit``) or has an
#: external force, the time of the first saturated cycle
#: (``saturation_first``, -1: none) and the number of the current ``cycle``
#: (its time is ``cycle · dt``).
LOOP = np.dtype([
    ("cycle", np.int64), ("dt", np.float64), ("bound", np.float64), ("integrator", np.int64),
    ("compiled_reference", np.bool_), ("has_sensor", np.bool_), ("has_limit", np.bool_),
    ("has_external", np.bool_), ("saturation_first", np.float64),
])
#: The loop's vectors, joint by joint: the reference ``qN, dqN, ddqN``, the
#: torque the plant receives ``tau`` (after saturation), the friction
#: ``force``, the external force ``ext``, the effort ``limit`` and the count of
#: ``saturated`` cycles.
LOOP_JOINT = np.dtype([(k, np.float64) for k in ("qN", "dqN", "ddqN", "tau", "force", "ext",
                                                  "limit")] + [("saturated", np.int64)])
#: The plant's friction states ``z`` and their derivatives ``dz``.
FRICTION_STATE = np.dtype([("z", np.float64), ("dz", np.float64)])


class Diverged(RuntimeError):
    """A cycle found a non-finite torque or acceleration, or the state left the bound;
    ``time`` [s] is when."""

    def __init__(self, t: float, cause: str):
        super().__init__(f"diverged at t = {t:.6g} s: {cause}")
        self.time = t


CycleOutput = make_dataclass(
    "CycleOutput", [("t", float), *((name, np.ndarray) for name in JOINT_ARRAYS),
                    ("theta", np.ndarray)])
CycleOutput.__module__ = __name__
CycleOutput.__doc__ = """What one cycle computed (copies): the time ``t`` [s] and, for
each name of :data:`~.result.JOINT_ARRAYS` (the result's per-joint arrays, the one
list of them: the state ``q, dq`` at the start of the cycle, the plant's ``ddq``, the
reference, ``e = qN − q``, ``S``, the torque the plant received ``tau``, ``ddq_des``,
the command ``a``, the ``friction``), an array (n,); the estimate ``theta`` (dim,)
the torque used."""


# -- the entry kernels --------------------------------------------------------------------
# Each takes the loop's CycleArrays ``b`` and hands its fields to the laws.


@kernel
def cycle_start(b):
    """Steps 2 to 4 (first half): reference, sensor, the controller's command."""
    s = b.loop_record[0]
    j = b.loop_joints
    qN, dqN, ddqN = j["qN"], j["dqN"], j["ddqN"]
    if s["compiled_reference"]:
        sines_motion(b.sines, b.offsets, b.hold, s["cycle"] * s["dt"], qN, dqN, ddqN)
    status = 0
    if s["has_sensor"]:
        sensor = b.sensor
        if sensor_measure(sensor, b.estimator, b.q, b.dq) == NEEDS_NOISE:
            status = NOISE
        code = controller_command(b.controller, sensor.joints["valid_q"],
                                  sensor.joints["valid_dq"], qN, dqN, ddqN)
    else:
        code = controller_command(b.controller, b.q, b.dq, qN, dqN, ddqN)
    return status | (DOUBLE_STEP if code == STEPPED_TWICE else 0)


@kernel
def cycle_torque(b):
    """Steps 4 (second half) and 5: the torque, saturation, friction and the torque
    ``applied`` that the plant's forward dynamics gets."""
    if not controller_torque(b.controller):
        return NOT_FINITE_TORQUE
    s = b.loop_record[0]
    joints = b.loop_joints
    commanded = b.controller.joints["tau"]
    tau = joints["tau"]
    if s["has_limit"]:
        if saturate(joints["limit"], commanded, tau, joints["saturated"]):
            if s["saturation_first"] < 0.0:
                s["saturation_first"] = s["cycle"] * s["dt"]
    else:
        for i in range(tau.shape[0]):
            tau[i] = commanded[i]
    force = joints["force"]
    friction_forces(b.table, b.dq, b.friction["z"], force, b.friction["dz"])
    ext = joints["ext"]
    external = s["has_external"]
    applied = b.applied
    for i in range(tau.shape[0]):
        x = tau[i] - force[i]
        if external:
            x = x + ext[i]
        applied[i] = x
    return 0


@kernel
def _cycle_tail(b):
    """Steps 7 (end) and 8: the controller's finish, integration, divergence test;
    the next cycle's number."""
    controller_finish(b.controller, b.acceleration)
    s = b.loop_record[0]
    s["cycle"] += 1
    q, dq, ddq, z, dz = b.q, b.dq, b.ddq, b.friction["z"], b.friction["dz"]
    if s["integrator"] == EULER:
        euler_update(s["dt"], q, dq, ddq, z, dz)
    elif s["integrator"] == SEMI_IMPLICIT_EULER:
        semi_implicit_euler_update(s["dt"], q, dq, ddq, z, dz)
    else:
        return NEEDS_RK4
    if not within_bound(q, dq, z, s["bound"]):
        return OUT_OF_BOUND
    return 0


@kernel
def cycle_finish(b):
    """Steps 7 and 8 after the plant's ``ddq`` (and the tuning regressor's blocks):
    the log row, tuning, and unless the safeguard checks this cycle
    (:data:`CHECK`: then :func:`cycle_finish_checked`), the rest."""
    ddq = b.ddq
    for i in range(ddq.shape[0]):
        if not math.isfinite(ddq[i]):
            return NOT_FINITE_DDQ
    s = b.loop_record[0]
    controller = b.controller
    j, c = b.loop_joints, controller.joints
    full = log_row(b.log, s["cycle"] * s["dt"], b.q, b.dq, ddq, j["qN"], j["dqN"], j["ddqN"],
                   c["S"], j["tau"], c["ddq_des"], c["a"], j["force"],
                   controller.parameters["theta"])
    status = FLUSH if full else 0
    if controller_tune(controller, b.acceleration, j["tau"]) == CHECK_DUE:
        return status | CHECK
    return status | _cycle_tail(b)


@kernel
def cycle_finish_checked(b):
    """The rest of :func:`cycle_finish` after the safeguard's inertia basis."""
    controller_check(b.controller)
    return _cycle_tail(b)


@kernel
def _rk4_input(b):
    """The friction at the RK4 stage's state and the torque its forward dynamics gets
    (as :func:`cycle_torque` does for the cycle's state)."""
    J, Z = b.rk4_joints, b.rk4_z
    dz = Z[1]
    for i in range(dz.shape[0]):
        dz[i] = 0.0
    force, applied, tau, ext = J[3], J[2], b.loop_joints["tau"], b.rk4_ext
    friction_forces(b.table, J[1], Z[0], force, dz)
    external = b.loop_record[0]["has_external"]
    for i in range(tau.shape[0]):
        x = tau[i] - force[i]
        if external:
            x = x + ext[i]
        applied[i] = x


@kernel
def _rk4_keep(b, stage):
    """Keep the derivatives of RK4 stage ``stage`` (1 to 3: its state's ``dq``, its
    ``ddq``, its ``dz``) as the next stage's slopes; returns whether ``ddq`` is finite."""
    J, K, Z, ddq = b.rk4_joints, b.rk4_k, b.rk4_z, b.rk4_ddq
    j = stage - 1
    finite = True
    for i in range(ddq.shape[0]):
        K[j, i] = J[1, i]
        K[3 + j, i] = ddq[i]
        if not math.isfinite(ddq[i]):
            finite = False
    for i in range(Z.shape[1]):
        Z[2 + j, i] = Z[1, i]
    return finite


@kernel
def rk4_stage(b, stage):
    """Stage ``stage`` (1 to 3) of the classic RK4 with the torque held (docs/method.md
    §12): after the previous stage's forward dynamics (``stage > 1``) keeps its slopes,
    then the state ``x + h k`` (``h = δt/2, δt/2, δt``) and the input of this stage's
    forward dynamics. Returns :data:`NOT_FINITE_DDQ` when the previous stage's ``ddq``
    is not finite, else 0. ``rk4_ext`` holds the external force at ``t + h``."""
    dt = b.loop_record[0]["dt"]
    J, Z = b.rk4_joints, b.rk4_z
    if stage == 1:
        h = 0.5 * dt
        rk4_stage_state(b.q, h, b.dq, J[0])
        rk4_stage_state(b.dq, h, b.ddq, J[1])
        rk4_stage_state(b.friction["z"], h, b.friction["dz"], Z[0])
    else:
        if not _rk4_keep(b, stage - 1):
            return NOT_FINITE_DDQ
        h = 0.5 * dt if stage == 2 else dt
        j = stage - 2
        K = b.rk4_k
        rk4_stage_state(b.q, h, K[j], J[0])
        rk4_stage_state(b.dq, h, K[3 + j], J[1])
        rk4_stage_state(b.friction["z"], h, Z[2 + j], Z[0])
    _rk4_input(b)
    return 0


@kernel
def rk4_end(b):
    """After the third stage's forward dynamics: ``x += δt/6 (k1 + 2 k2 + 2 k3 + k4)``
    for ``q, dq, z`` and the divergence test (:data:`NOT_FINITE_DDQ`,
    :data:`OUT_OF_BOUND` or 0)."""
    if not _rk4_keep(b, 3):
        return NOT_FINITE_DDQ
    s = b.loop_record[0]
    w = s["dt"] / 6.0
    K, Z = b.rk4_k, b.rk4_z
    z, dz = b.friction["z"], b.friction["dz"]
    rk4_combine(b.q, w, b.dq, K[0], K[1], K[2])  # q before dq: k1 of q is dq
    rk4_combine(b.dq, w, b.ddq, K[3], K[4], K[5])
    rk4_combine(z, w, dz, Z[2], Z[3], Z[4])
    if not within_bound(b.q, b.dq, z, s["bound"]):
        return OUT_OF_BOUND
    return 0


# -- the loop -----------------------------------------------------------------------------


class ClosedLoop:
    """``controller`` on ``plant`` along ``trajectory`` with control period ``dt`` [s].

    ``integrator``: a name of :data:`~.integrators.INTEGRATORS`; ``sensor``: a
    :class:`~.sensors.SensorModel` (the controller then sees measurements;
    the log keeps the plant's true state and ``e = qN − q_true``); ``events``:
    plant events applied at the start of their cycle (``theta_true`` and the
    space give their records the plant's Θ after the event);
    ``divergence_bound``: the largest ``|q|, |dq|`` [rad, m, rad/s, m/s]
    before a run counts as diverged.

    Call :meth:`reset` (state at the start; default: the reference at t = 0),
    then :meth:`step` per cycle or :meth:`run` for many. State:
    ``record`` (:data:`LOOP`), the plant's ``q, dq`` (n,), ``joints`` (n,)
    :data:`LOOP_JOINT`, ``applied`` (n,) (the plant's input), ``friction``
    (state,) :data:`FRICTION_STATE`; ``cycle`` (cycles done) and ``t``.
    """

    def __init__(self, plant: Plant, controller: RobotController, trajectory, *, dt: float,
                 integrator: str = "euler", sensor: SensorModel | None = None, events=(),
                 divergence_bound: float = DIVERGENCE_BOUND, theta_true=None):
        if not isinstance(controller, RobotController):
            raise TypeError(
                f"ClosedLoop runs a RobotController, got {type(controller).__name__}; a "
                "controller of your own runs in a loop of your own (examples/robot_loop.py)"
            )
        for key in ("step", "update"):
            if key in controller.__dict__:
                raise TypeError(f"the controller's {key}() was replaced on the instance: the "
                                "loop runs its compiled phase laws, not the method")
        if integrator not in INTEGRATORS:
            raise ValueError(f"unknown integrator {integrator!r}: choose one of "
                             f"{', '.join(INTEGRATORS)}")
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a positive finite number of seconds, got {dt!r}")
        if controller.n != plant.n:
            raise ValueError(f"the controller has {controller.n} joints but the plant has "
                             f"{plant.n}")
        if sensor is not None and not isinstance(sensor, SensorModel):
            raise TypeError(f"sensor must be a SensorModel, got {type(sensor).__name__}")
        self.plant, self.controller, self.trajectory = plant, controller, trajectory
        self.dt = float(dt)
        self.integrator = integrator
        self.sensor = sensor
        self.events = checked_events(events)
        self.theta_true = (None if theta_true is None
                           else joint_vector(theta_true, controller.space.dim, "theta_true",
                                        "parameter"))
        self.divergence_bound = float(divergence_bound)
        self._base_dynamics = plant.dynamics
        self._ready = False
        self.cycle = 0
        self.event_records: list[dict] = []

    @property
    def t(self) -> float:
        """Time [s] of the next cycle."""
        return self.cycle * self.dt

    # -- set-up ------------------------------------------------------------------------
    def reset(self, q0=None, dq0=None) -> None:
        """Start at ``q0, dq0`` (default: the reference at t = 0); the controller,
        the sensor and the plant's friction states start anew, the plant's
        dynamics are those it had when the loop was made."""
        plant, n = self.plant, self.plant.n
        plant.dynamics = self._base_dynamics
        qN, dqN, ddqN = self.trajectory(0.0)
        for name, value in (("the trajectory's qN(0)", qN), ("the trajectory's dqN(0)", dqN),
                            ("the trajectory's ddqN(0)", ddqN)):
            joint_vector(value, n, name)
        self.q = joint_vector(qN if q0 is None else q0, n, "q0").copy()
        self.dq = joint_vector(dqN if dq0 is None else dq0, n, "dq0").copy()
        self.controller.reset(self.dt)
        if self.sensor is not None:
            self.sensor.reset(self.dt, self.q, self.dq)
        self.record = record(LOOP)
        s = self.record[0]
        s["dt"] = self.dt
        s["bound"] = min(self.divergence_bound, sys.float_info.max)
        s["integrator"] = list(INTEGRATORS).index(self.integrator)
        traj = self.trajectory
        compiled = type(traj).__call__ is SumOfSines.__call__ and traj.n == n
        s["compiled_reference"] = compiled
        s["has_sensor"] = self.sensor is not None
        if self.sensor is None:  # its arrays stand in (types only)
            self._no_sensor = SensorModel()
            self._no_sensor.reset(self.dt, self.q, self.dq)
        limit = plant.torque_limit
        s["has_limit"] = limit is not None
        s["has_external"] = plant.external_force is not None
        s["saturation_first"] = -1.0
        self.joints = np.zeros(n, dtype=LOOP_JOINT)
        if limit is not None:
            self.joints["limit"] = limit
        self.applied = np.zeros(n)
        self.friction = np.zeros(plant.state_size, dtype=FRICTION_STATE)
        # RK4's stages: rows q, dq, applied, force of the stage (n,); the slopes dq and
        # ddq of stages 1-3; rows z, dz of the stage and the slopes dz of stages 1-3.
        self._rk4_joints = np.zeros((4, n))
        self._rk4_k = np.zeros((6, n))
        self._rk4_z = np.zeros((5, plant.state_size))
        self._rk4_ext = np.zeros(n)
        self._table = plant.friction_table()
        self._reference = traj.kernel_data if compiled else SumOfSines([[0.0]], [[0.0]]
                                                                       ).kernel_data
        self._python_reference = None if compiled else traj
        self._schedule = event_schedule(self.events, plant, self.dt, None,
                                        space=self.controller.space, theta_true=self.theta_true)
        self._next_event = self._schedule[0][0] if self._schedule else -1
        self.event_records = []
        self.cycle = 0
        s["cycle"] = 0
        self._ready = True
        self._step_log = CycleLog(1, 1, n, self.controller.space.dim, chunk=1)
        self._bind(self._step_log)

    def _bind(self, log: CycleLog) -> None:
        """The per-cycle function with its calls and arguments, for the current plant
        dynamics and this log."""
        self._log = log
        c = self.controller
        k = c.kernels
        dynamics = self.plant.dynamics
        self._plan = plan = dynamics.forward_dynamics_plan(self.q, self.dq, self.applied)
        rk4_state = self._rk4_joints
        self._stage_plan = dynamics.forward_dynamics_plan(rk4_state[0], rk4_state[1],
                                                          rk4_state[2])
        sensor = self.sensor if self.sensor is not None else self._no_sensor
        acceleration = plan.ddq if self.sensor is None else sensor.estimator.estimate
        sines, offsets, hold = self._reference
        self.arrays = b = cycle_arrays(
            loop_record=self.record, q=self.q, dq=self.dq, loop_joints=self.joints,
            applied=self.applied, friction=self.friction, table=self._table, sines=sines,
            offsets=offsets, hold=hold, ddq=plan.ddq, acceleration=acceleration,
            rk4_joints=self._rk4_joints, rk4_k=self._rk4_k, rk4_z=self._rk4_z,
            rk4_ext=self._rk4_ext, rk4_ddq=self._stage_plan.ddq,
            controller=k,
            sensor=sensor.kernel_data, estimator=sensor.estimator.kernel_data,
            log=log.kernel_data,
        )
        start = specialise(cycle_start, (b,))
        torque = specialise(cycle_torque, (b,))
        finish = specialise(cycle_finish, (b,))
        self._finish_checked = None  # compiled at the first safeguard check
        if self.integrator == "rk4":
            self._rk4_stage = specialise(rk4_stage, (b, 1))
            self._rk4_end = specialise(rk4_end, (b,))
        torque_blocks = c.torque_blocks()
        tuning_blocks = c.tuning_blocks(acceleration)
        aba = plan.call
        reference = self._python_reference
        reference_views = (self.joints["qN"], self.joints["dqN"], self.joints["ddqN"])
        external = self.plant.external_force
        ext = self.joints["ext"]
        dt = self.dt
        owner = self

        def run_cycle() -> None:
            k = owner.cycle
            if k == owner._next_event:
                owner._next_event = fire_events(owner._schedule, k, owner.plant,
                                                owner.event_records)
                owner._bind(owner._log)
                return owner._run_cycle()
            if reference is not None:
                for view, value in zip(reference_views, reference(k * dt), strict=True):
                    view[:] = value
            code = start(b)
            if code:
                owner._after_start(code)
            torque_blocks()
            if external is not None:
                ext[:] = np.asarray(external(k * dt), dtype=float)
            if torque(b):
                raise Diverged(k * dt, "the controller's torque is not finite "
                                       f"({owner.controller.tau})")
            try:
                aba()
            except SingularInertiaError as exc:
                raise Diverged(k * dt, str(exc)) from None
            if tuning_blocks is not None:
                tuning_blocks()
            code = finish(b)
            if code:
                owner._finish_cycle(code, k * dt)
            owner.cycle = k + 1

        self._run_cycle = run_cycle

    def _after_start(self, code: int) -> None:
        """The rare outcomes of the start kernel."""
        if code & DOUBLE_STEP:
            raise RuntimeError(
                f"controller {self.controller.name!r} was stepped outside the loop without "
                "its update(): the loop cannot run its cycle"
            )
        if code & NOISE:
            self.sensor.draw_noise()

    def _finish_cycle(self, code: int, t: float) -> None:
        """The rare outcomes of :func:`cycle_finish`."""
        if code & NOT_FINITE_DDQ:
            raise Diverged(t, str(self._plan.failure()))
        if code & FLUSH:
            self._log.flush()
        if code & CHECK:
            guard = self.controller.safeguard
            self.controller.space.inertia_basis_into(guard.q_next, guard.basis)
            if self._finish_checked is None:
                self._finish_checked = specialise(cycle_finish_checked, (self.arrays,))
            code = self._finish_checked(self.arrays)
        if code & NEEDS_RK4:
            code = self._integrate_rk4(t)
        if code & OUT_OF_BOUND:  # the cycle's row is logged; the state is the next one's
            check_state(t + self.dt, self.q, self.dq, self.friction["z"],
                        self.divergence_bound)
            raise Diverged(t + self.dt, "the state left the bound")

    def _integrate_rk4(self, t: float) -> int:
        """The RK4 step of the cycle at ``t`` [s]: three stages of :func:`rk4_stage` and
        the forward dynamics at the stage's state, then :func:`rk4_end`; its status."""
        b, plan, external = self.arrays, self._stage_plan, self.plant.external_force
        dt = self.dt
        for stage, h in ((1, 0.5 * dt), (2, 0.5 * dt), (3, dt)):
            if external is not None:
                self._rk4_ext[:] = np.asarray(external(t + h), dtype=float)
            if self._rk4_stage(b, stage):
                raise Diverged(t, str(plan.failure()))
            plan.call()
        code = self._rk4_end(b)
        if code & NOT_FINITE_DDQ:
            raise Diverged(t, str(plan.failure()))
        return code

    def step(self) -> CycleOutput:
        """Run one cycle; what it computed (see :class:`CycleOutput`)."""
        if not self._ready:
            raise RuntimeError("ClosedLoop.step() needs reset() first")
        if self._log is not self._step_log:
            self._bind(self._step_log)
        log = self._step_log
        log.rows = 0
        log.record[0]["countdown"] = 0
        self._run_cycle()
        log.flush()
        j = log.joint
        return CycleOutput(t=float(log.t[0]), theta=log.theta_hat[0].copy(),
                           **{name: arr[0].copy() for name, arr in j.items()})

    def run(self, cycles: int, log: CycleLog,
            report: Callable[[int, float], None] | None = None,
            report_every: float = 0.1) -> None:
        """Run ``cycles`` cycles, logging into ``log``; ``report(cycles_done, wall)`` is
        called every ``report_every`` seconds of wall time. Raises
        :class:`Diverged` and ``KeyboardInterrupt``; ``cycle`` says how far it got
        (the log holds the rows written so far: flush it)."""
        if not self._ready:
            raise RuntimeError("ClosedLoop.run() needs reset() first")
        self._bind(log)
        stop = self.cycle + int(cycles)
        try:
            if report is None and not self._schedule:
                run_cycle = self._run_cycle  # no event can rebind it
                for _ in range(int(cycles)):
                    run_cycle()
                return
            wall0 = time.perf_counter()
            next_report = wall0 + report_every
            while self.cycle < stop:
                self._run_cycle()
                if report is None:
                    continue
                now = time.perf_counter()
                if now >= next_report:
                    report(self.cycle, now - wall0)
                    next_report = time.perf_counter() + report_every
        finally:
            log.flush()

    # -- reports -----------------------------------------------------------------------
    def saturation(self) -> dict | None:
        """The saturation counters of the run (None without effort limits)."""
        limit = self.plant.torque_limit
        if limit is None:
            return None
        first = float(self.record[0]["saturation_first"])
        return {
            "limit": [float(x) if math.isfinite(x) else None for x in limit],
            "saturated_cycles": self.joints["saturated"].tolist(),
            "cycles": int(self.cycle),
            "first_time": None if first < 0.0 else first,
        }


def check_state(t: float, q, dq, z, bound: float) -> None:
    """Raise :class:`Diverged` naming what is not finite or beyond ``bound``."""
    for name, x in (("q", q), ("dq", dq), ("friction state z", z)):
        if not np.all(np.isfinite(x)):
            raise Diverged(t, f"{name} is not finite ({np.asarray(x)})")
    worst = max(float(np.max(np.abs(q))), float(np.max(np.abs(dq))))
    if worst > bound:
        raise Diverged(t, f"|q| or |dq| reached {worst:.3g}, beyond the bound {bound:g}")


__all__ = ["DIVERGENCE_BOUND", "ClosedLoop", "CycleOutput", "Diverged", "check_state"]
