"""The fused control cycle of the common case (issue 7).

:func:`fast_runner` returns a :class:`FastRunner` when a run fits the fast
path: explicit Euler, no sensor, no events, no torque limit, no external
force, a :class:`~adaptive_rfpt.controllers.RobotController` of the
Slotine-Li structure with diagonal Λ and K_D, no safeguard, Gram-Schmidt
tuning or none, an RFPT with fallback ``"none"`` or none, a
:class:`~adaptive_rfpt.trajectories.SumOfSines` and LuGre / viscous-Coulomb
friction (or none), on a parameter space the dynamics layer has a
:func:`~adaptive_rfpt.dynamics._fast_regressors.regressor_plan` for. Each
cycle is three kernels around the dynamics layer's raw calls:

- A: trajectory, error metric, RFPT command, the polarization velocities;
- (dynamics) ``A1, A2 [, G]`` of the Slotine-Li regressor;
- B: ``Y`` from them, ``τ = Y Θ^ + K_D S``, friction;
- (dynamics) ABA, then ``A0`` of the response regressor;
- C: ``Z``, Gram-Schmidt tuning, RFPT memory, ``ξ += δt e``, logging,
  explicit Euler and the divergence test.

The results equal the NumPy loop's to rounding (a few ulp: the sums run in
another order), checked to rtol 1e-12 by ``tests/simulation/test_reference_result.py``.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..controllers import _kernels as ck
from ..controllers._kernels import HAVE_NUMBA, jit
from ..controllers.adaptive import RobotController
from ..controllers.error_metric import ErrorMetric
from ..controllers.rfpt import ENVELOPE_DECAY, ENVELOPE_FRACTION, MAX_WARNINGS, RFPTDeformation
from ..controllers.tuning import GeometricTuning
from ..disturbances import LuGreFriction, ViscousCoulombFriction
from ..dynamics._fast_regressors import ForwardDynamicsPlan, regressor_plan
from ..trajectories import SumOfSines
from .plant import Plant
from .result import JOINT_ARRAYS

# Rows of the signal matrix: the logged arrays first, in JOINT_ARRAYS order.
(Q, DQ, DDQ, QN, DQN, DDQN, E, S, TAU, DDQ_DES, A, FRICTION,
 V, DV, HALF_SUM, HALF_DIFF, XI, REALIZED, APPLIED, DE, LAM, LAM2, TWO_LAM, KD, R) = range(25)
ROWS = 25
LOGGED = len(JOINT_ARRAYS)
#: Friction entry types.
LUGRE, VISCOUS = 0, 1

#: Status codes of kernel C.
OK, NOT_FINITE_DDQ, OUT_OF_BOUND = 0, 1, 2


def fast_runner(plant, controller, trajectory, *, integrator, sensor, events):
    """A :class:`FastRunner` for this run, or ``(None, reason)`` when it does not fit."""
    if integrator != "euler":
        return None, "integrator is not explicit Euler"
    if sensor is not None:
        return None, "a sensor model"
    if events:
        return None, "plant events"
    if getattr(plant, "torque_limit", None) is not None:
        return None, "torque saturation"
    if getattr(plant, "external_force", None) is not None:
        return None, "an external force"
    if type(controller) is not RobotController or controller.structure != "slotine-li":
        return None, "not a Slotine-Li RobotController"
    if type(plant) is not Plant:
        return None, f"the plant is a {type(plant).__name__}"
    # Methods replaced on an instance (a test's probe, a wrapper): the NumPy loop calls them.
    for obj, names in ((controller, ("step", "update", "reset")),
                       (controller.metric, ("signals", "integrate")),
                       (controller.space, ("regressor", "slotine_li_regressor")),
                       (controller.tuning, ("step",)), (controller.rfpt, ("command", "observe")),
                       (plant, ("acceleration", "friction_force"))):
        if obj is not None and any(name in getattr(obj, "__dict__", {}) for name in names):
            return None, f"{type(obj).__name__} has a method replaced on the instance"
    if type(controller.metric) is not ErrorMetric:
        return None, "not the ErrorMetric"
    if controller.safeguard is not None:
        return None, "an inertia safeguard"
    if controller.metric._lam is None or controller._K_D_diag is None:
        return None, "Λ or K_D is not diagonal"
    tuning, rfpt = controller.tuning, controller.rfpt
    if tuning is not None and type(tuning) is not GeometricTuning:
        return None, "tuning other than Gram-Schmidt"
    if rfpt is not None and (type(rfpt) is not RFPTDeformation or rfpt.fallback != "none"):
        return None, "an RFPT with a fallback"
    if type(trajectory) is not SumOfSines or trajectory.n != plant.n:
        return None, "the trajectory is not a SumOfSines"
    for model in plant.friction:
        if type(model) not in (LuGreFriction, ViscousCoulombFriction):
            return None, f"friction model {type(model).__name__}"
    plan = regressor_plan(controller.space)
    if plan is None:
        return None, "the parameter space has no regressor plan"
    return FastRunner(plant, controller, trajectory, plan), ""


class FastRunner:
    """The buffers and the Python loop of the fast path (see the module docstring)."""

    def __init__(self, plant, controller, trajectory, plan):
        self.plant, self.controller, self.trajectory = plant, controller, trajectory
        self.plan = plan
        self.forward = ForwardDynamicsPlan(plant.dynamics)
        self.k = 0
        self.logged = 0
        n, p = plant.n, controller.theta.size
        self.sg = np.zeros((ROWS, n))
        self.Y = np.empty((n, p))
        self.Z = np.empty((n, p))
        self.G = np.zeros((n, plan.block))
        self.theta = np.empty(p)
        self.theta_next = np.empty(p)
        self.work_z = np.empty((n, p))
        self.work_b = np.empty(n)
        self.norms2 = np.empty(n)
        self.b = np.empty(n)
        self.step = np.empty(p)
        # Friction entries: type, joint, z slot (or -1), six parameters.
        types, joints, slots, pars = [], [], [], []
        for model, sl in zip(plant.friction, plant._slices, strict=True):
            for m, j in enumerate(model.joints):
                joints.append(int(j))
                if type(model) is LuGreFriction:
                    types.append(LUGRE)
                    slots.append(sl.start + m)
                    pars.append([model.sigma0, model.sigma1, model.sigma2, model.Fc, model.Fs,
                                 model.vs])
                else:
                    types.append(VISCOUS)
                    slots.append(-1)
                    pars.append([model.viscous, model.coulomb, model.v_eps, 0.0, 0.0, 0.0])
        for j in joints:
            if not 0 <= j < n:
                raise ValueError(f"friction joints {joints} must be indices in 0..{n - 1}")
        self.fr_type = np.array(types, dtype=np.int64)
        self.fr_joint = np.array(joints, dtype=np.int64)
        self.fr_slot = np.array(slots, dtype=np.int64)
        self.fr_par = np.array(pars, dtype=float).reshape(len(types), 6)
        self.has_friction = bool(plant.friction)
        # Trajectory, flattened to (n, K).
        tr = trajectory
        self.tA = np.ascontiguousarray(tr.amplitudes, dtype=float)
        self.tw = np.ascontiguousarray(tr.frequencies, dtype=float)
        self.tph = np.ascontiguousarray(tr.phases, dtype=float)
        self.toff = np.ascontiguousarray(tr.offsets, dtype=float)
        # RFPT and tuning settings.
        rfpt = controller.rfpt
        self.has_rfpt = rfpt is not None
        self.rs = np.zeros(ck.RS_SIZE)
        self.rc = np.zeros(ck.RC_SIZE)
        self.warnings = np.zeros((MAX_WARNINGS, 4))
        if rfpt is not None:
            self.rc[:] = [rfpt.K_c, rfpt.B_c, rfpt.A_c, rfpt.h_min, float(rfpt._window),
                          rfpt.growth, ENVELOPE_DECAY, ENVELOPE_FRACTION]
        tuning = controller.tuning
        self.has_tuning = tuning is not None
        self.alpha = tuning.alpha if tuning is not None else 1.0
        self.epsilon = tuning.epsilon if tuning is not None else 0.0
        self.scale = np.ones(p)
        self.scaled = False

    def start(self, q, dq, z, dt):
        """Load the state after ``controller.reset(dt)``."""
        c, sg = self.controller, self.sg
        sg[Q], sg[DQ] = q, dq
        sg[XI] = c.metric.xi
        sg[LAM], sg[LAM2], sg[TWO_LAM] = c.metric._lam, c.metric._lam2, c.metric._two_lam
        sg[KD] = c._K_D_diag
        self.theta[:] = c.theta
        self.z = np.array(z, dtype=float)
        self.dz = np.zeros(self.z.size)
        if self.has_tuning and c.tuning.scale is not None:
            self.scale[:] = c.tuning.scale
            self.scaled = True
        rfpt = c.rfpt
        if rfpt is not None:
            self.rs[:] = [rfpt.cycle, rfpt._h_last, rfpt._h_start, rfpt._envelope, rfpt._rising,
                          rfpt.h_norm, 0.0, rfpt.warning_count]
            if rfpt.r is not None and rfpt.realized is not None:
                sg[R], sg[REALIZED] = rfpt.r, rfpt.realized
                self.rs[ck.RS_HAS_PREV] = 1.0
        self.dt = float(dt)

    def run(self, cycles, log, bound, diverged, check_state, progress=None):
        """Run the cycles; ``log`` a ``_Log``; raises like the NumPy loop."""
        sg, plan, G = self.sg, self.plan, self.G
        q, dq, a = sg[Q], sg[DQ], sg[A]
        half_sum, half_diff, applied = sg[HALF_SUM], sg[HALF_DIFF], sg[APPLIED]
        ddq_row = sg[DDQ]
        split = plan.split
        ptr, rows, vals = plan.col_ptr, plan.col_rows, plan.col_vals
        Y, Z, theta, theta_next = self.Y, self.Z, self.theta, self.theta_next
        tA, tw, tph, toff = self.tA, self.tw, self.tph, self.toff
        rs, rc, warnings = self.rs, self.rc, self.warnings
        fr = (self.fr_type, self.fr_joint, self.fr_slot, self.fr_par)
        z, dz = self.z, self.dz
        dt, every = self.dt, log.every
        has_rfpt, has_tuning, has_friction = self.has_rfpt, self.has_tuning, self.has_friction
        alpha, epsilon, scale, scaled = self.alpha, self.epsilon, self.scale, self.scaled
        work = (self.work_z, self.work_b, self.norms2, self.b, self.step)
        log_t, log_theta = log.t, log.theta_hat
        # The 12 joint logs as one (12, rows, n) buffer: log.joint[name] are its planes.
        log_rows = np.empty((LOGGED, log_t.size, q.size))
        for i, name in enumerate(JOINT_ARRAYS):
            log.joint[name] = log_rows[i]
        forward, response = self.forward.call, plan.response
        slotine_li_parts, gravity = plan.slotine_li_parts, plan.gravity
        wall0 = time.perf_counter()
        next_report = wall0 + (progress[1] if progress is not None else 0.0)
        check = check_state
        for k in range(cycles):
            self.k = k
            t = k * dt
            kernel_a(t, tA, tw, tph, toff, sg, rs, rc, warnings, has_rfpt)
            A1, A2 = slotine_li_parts(q, half_sum, a, half_diff)
            if split:
                Gv = gravity(q)
            else:
                Gv = G
            ok = kernel_b(A1, A2, Gv, G, split, ptr, rows, vals, theta, Y, sg, z, dz,
                          *fr, has_friction)
            if not ok:
                raise diverged(t, f"the controller's torque is not finite ({sg[TAU].copy()})")
            ddq_row[:] = forward(q, dq, applied)
            A0 = response(q, dq, ddq_row)
            code = kernel_c(k, t, dt, A0, G, split, ptr, rows, vals, ddq_row, theta,
                            theta_next, Z, sg, z, dz, has_tuning, alpha, epsilon, scale, scaled,
                            *work, has_rfpt, every, log_rows, log_t, log_theta, bound)
            if code != OK:
                if code == NOT_FINITE_DDQ:
                    raise self.forward.failed(q.copy(), dq.copy(), applied.copy())
                self.logged = k + 1
                check(t + dt, q, dq, z, bound)
                raise diverged(t + dt, "the state left the bound")
            self.logged = k + 1
            if progress is not None and time.perf_counter() >= next_report:
                progress[0](t + dt, k + 1, time.perf_counter() - wall0,
                            float(np.max(np.abs(sg[E]))))
                next_report = time.perf_counter() + progress[1]
        self.k = cycles - 1

    def finish(self, log):
        """The log's row count and the state back into the controller."""
        done = self.logged
        log.rows = (done - 1) // log.every + 1 if done > 0 else 0
        c, sg = self.controller, self.sg
        c.theta = self.theta.copy()
        c.metric.xi = sg[XI].copy()
        c._last = None
        rfpt = c.rfpt
        if rfpt is not None:
            rs = self.rs
            rfpt.cycle = int(rs[ck.RS_CYCLE])
            rfpt._h_last, rfpt._h_start = float(rs[ck.RS_H_LAST]), float(rs[ck.RS_H_START])
            rfpt._envelope, rfpt._rising = float(rs[ck.RS_ENVELOPE]), int(rs[ck.RS_RISING])
            rfpt.h_norm = float(rs[ck.RS_H_NORM])
            if rs[ck.RS_HAS_PREV]:
                rfpt.r, rfpt.realized = sg[R].copy(), sg[REALIZED].copy()
            count = int(rs[ck.RS_COUNT])
            kept = len(rfpt.warnings)
            for row in self.warnings[kept:min(count, MAX_WARNINGS)]:
                rfpt.warnings.append({
                    "cycle": int(row[0]),
                    "h_norm": float(row[1]),
                    "growth": float(row[2]),
                    "rising_cycles": int(row[3]),
                    "fallback": rfpt.fallback,
                })
            rfpt.warning_count = count


# -- the kernels ------------------------------------------------------------------------


@jit
def sum_of_sines(t, A, w, ph, off, q, dq, ddq):
    """:meth:`SumOfSines.__call__` into ``q, dq, ddq``."""
    n, K = A.shape
    for i in range(n):
        sq = 0.0
        sd = 0.0
        sa = 0.0
        q0 = 0.0
        d0 = 0.0
        a0 = 0.0
        for k in range(K):
            arg = w[i, k] * t + ph[i, k]
            s = math.sin(arg)
            c = math.cos(arg)
            Aw = A[i, k] * w[i, k]
            # np.add.reduce: the first term plus the sum (from 0.0) of the others.
            if k == 0:
                q0 = A[i, k] * s
                d0 = Aw * c
                a0 = (Aw * w[i, k]) * s
            else:
                sq += A[i, k] * s
                sd += Aw * c
                sa += (Aw * w[i, k]) * s
        if K > 1:
            q0 += sq
            d0 += sd
            a0 += sa
        q[i] = off[i] + q0
        dq[i] = d0
        ddq[i] = -a0


@jit
def kernel_a(t, tA, tw, tph, toff, sg, rs, rc, warnings, has_rfpt):
    """Trajectory, error signals, the acceleration command and ``½(dq ± v)``."""
    sum_of_sines(t, tA, tw, tph, toff, sg[QN], sg[DQN], sg[DDQN])
    ck.error_signals(sg[Q], sg[DQ], sg[QN], sg[DQN], sg[DDQN], sg[XI], sg[LAM], sg[LAM2],
                     sg[TWO_LAM], sg[E], sg[DE], sg[S], sg[V], sg[DV], sg[DDQ_DES])
    n = sg.shape[1]
    if has_rfpt:
        ck.rfpt_command(sg[DDQ_DES], sg[REALIZED], sg[R], rs, rc, warnings)
        # This cycle's kernel C stores the response: the next command has one.
        rs[ck.RS_HAS_PREV] = 1.0
        for i in range(n):
            sg[A, i] = sg[R, i]
    else:
        for i in range(n):
            sg[A, i] = sg[DV, i]
    for i in range(n):
        sg[HALF_SUM, i] = 0.5 * (sg[DQ, i] + sg[V, i])
        sg[HALF_DIFF, i] = 0.5 * (sg[DQ, i] - sg[V, i])


@jit
def assemble(P1, P2, G, split, subtract, ptr, rows, vals, out):
    """``out = [P1 (− P2) (, G)] M`` with M as CSC (``ptr, rows, vals``)."""
    n = out.shape[0]
    block = P1.shape[1]
    for j in range(out.shape[1]):
        for i in range(n):
            acc = 0.0
            for m in range(ptr[j], ptr[j + 1]):
                c = rows[m]
                if c < block:
                    x = P1[i, c] - P2[i, c] if subtract else P1[i, c]
                else:
                    x = G[i, c - block]
                acc += x * vals[m]
            out[i, j] = acc


@jit
def kernel_b(A1, A2, Gv, G, split, ptr, rows, vals, theta, Y, sg, z, dz,
             fr_type, fr_joint, fr_slot, fr_par, has_friction):
    """``Y``, ``τ = Y Θ^ + K_D S``, friction and the applied torque; False if τ is not finite."""
    if split:
        for i in range(G.shape[0]):
            for c in range(G.shape[1]):
                G[i, c] = Gv[i, c]
    assemble(A1, A2, G, split, True, ptr, rows, vals, Y)
    n, p = Y.shape
    finite = True
    for i in range(n):
        acc = 0.0
        for k in range(p):
            acc += Y[i, k] * theta[k]
        tau = acc + sg[KD, i] * sg[S, i]
        sg[TAU, i] = tau
        if not math.isfinite(tau):
            finite = False
        sg[FRICTION, i] = 0.0
    if has_friction:
        for m in range(fr_type.shape[0]):
            j = fr_joint[m]
            v = sg[DQ, j]
            if fr_type[m] == LUGRE:
                s0, s1, s2 = fr_par[m, 0], fr_par[m, 1], fr_par[m, 2]
                Fc, Fs, vs = fr_par[m, 3], fr_par[m, 4], fr_par[m, 5]
                x = v / vs
                Gf = Fc + (Fs - Fc) * math.exp(-(x * x))
                zm = z[fr_slot[m]]
                d = v - s0 * abs(v) * zm / Gf
                dz[fr_slot[m]] = d
                sg[FRICTION, j] += s0 * zm + s1 * d + s2 * v
            else:
                sg[FRICTION, j] += fr_par[m, 0] * v + fr_par[m, 1] * math.tanh(v / fr_par[m, 2])
        for i in range(n):
            sg[APPLIED, i] = sg[TAU, i] - sg[FRICTION, i]
    else:
        for i in range(n):
            sg[APPLIED, i] = sg[TAU, i]
    return finite


@jit
def kernel_c(k, t, dt, A0, G, split, ptr, rows, vals, ddq_row, theta, theta_next, Z, sg,
             z, dz, has_tuning, alpha, epsilon, scale, scaled, work_z, work_b, norms2, b, step,
             has_rfpt, every, log_rows, log_t, log_theta, bound):
    """Tuning, RFPT memory, ξ, the log row, explicit Euler and the divergence test."""
    n = sg.shape[1]
    p = theta.shape[0]
    for i in range(n):
        if not math.isfinite(ddq_row[i]):
            return NOT_FINITE_DDQ
    if has_tuning:
        assemble(A0, A0, G, split, False, ptr, rows, vals, Z)
        ck.geometric_tuning(Z, sg[TAU], theta, dt, alpha, epsilon, scale, scaled, work_z,
                            work_b, norms2, b, step, theta_next)
    if has_rfpt:
        for i in range(n):
            sg[REALIZED, i] = ddq_row[i]
    for i in range(n):
        sg[XI, i] = sg[XI, i] + dt * sg[E, i]
    if k % every == 0:
        r = k // every
        log_t[r] = t
        for m in range(LOGGED):
            for i in range(n):
                log_rows[m, r, i] = sg[m, i]
        for i in range(p):
            log_theta[r, i] = theta[i]
    if has_tuning:
        for i in range(p):
            theta[i] = theta_next[i]
    worst = 0.0
    for i in range(n):
        qi = sg[Q, i] + dt * sg[DQ, i]
        dqi = sg[DQ, i] + dt * ddq_row[i]
        sg[Q, i] = qi
        sg[DQ, i] = dqi
        aq = abs(qi)
        adq = abs(dqi)
        if not (aq <= bound and adq <= bound):
            worst = math.inf
    finite_z = True
    for i in range(z.shape[0]):
        zi = z[i] + dt * dz[i]
        z[i] = zi
        if not math.isfinite(zi):
            finite_z = False
    if worst != 0.0 or not finite_z:
        return OUT_OF_BOUND
    return OK

__all__ = ["HAVE_NUMBA", "FastRunner", "fast_runner"]
