"""The controllers of docs/method.md §6 as one small object with explicit state.

A controller holds a parameter space (regressors only: it never sees
Pinocchio), its estimate Θ^, the error metric, an optional RFPT deformation,
an optional tuning law and an optional inertia safeguard. Each cycle:
:meth:`RobotController.step` returns the torque and its diagnostics;
:meth:`RobotController.update` takes the plant's response ``ddq_n`` of that
cycle (tuning, RFPT memory, ``ξ += δt e``).

The cycle is written as phase laws over the controller's explicit arrays,
by name (:data:`ControllerArrays`): :func:`controller_command` (error
signals, the acceleration command), then the space's raw regressor blocks,
:func:`controller_torque` (the regressor and the torque),
:func:`controller_tune` (the tuning step, the safeguard's cycle count),
:func:`controller_check` (the safeguard, when due) and
:func:`controller_finish` (Θ^, RFPT memory, ξ), in the order of
:data:`PHASES`. ``step`` and ``update`` call them; the simulation's closed
loop calls the same laws inside its own kernels.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..dynamics.column_maps import (
    assemble_regressor,
    assemble_slotine_li,
    polarization_velocities,
)
from ..dynamics.parameter_scales import base_scales, parameter_scales
from ..dynamics.parameter_spaces import BaseSpace, has_physical_blocks
from ..kernels import kernel, named_struct, record, struct_values
from .boundary import JointArrayError, joint_vector
from .error_metric import DECLARATION as METRIC_DECLARATION
from .error_metric import METRIC, ErrorMetric, ErrorSignals, error_signals, integrate_error
from .gains import GainError, diagonal_or_none, gain_matrix, positive_scalar
from .parametrization import (
    IDENTITY,
    KINDS,
    LOG_CHOLESKY,
    NATURAL_STEP,
    Parametrization,
    parametrization_finish,
    parametrized_regressor,
    parametrized_step,
)
from .prediction import forward_difference
from .rfpt import DECLARATION as RFPT_DECLARATION
from .rfpt import RFPT, RFPT_STATE, RFPTDeformation, rfpt_command, rfpt_observe
from .safeguard import SAFEGUARD, InertiaSafeguard, safeguard_limit
from .torque import DECLARATION as TORQUE_DECLARATION
from .torque import control_torque
from .tuning import (
    COMPOSITE,
    COMPOSITE_DECLARATION,
    GEOMETRIC,
    GEOMETRIC_DECLARATION,
    LYAPUNOV,
    LYAPUNOV_DECLARATION,
    NATURAL,
    NATURAL_DECLARATION,
    NO_TUNING,
    TUNING,
    CompositeTuning,
    GeometricTuning,
    LyapunovTuning,
    NaturalTuning,
    TuningLaw,
    composite_rate,
    memory_offer,
    memory_rows,
    memory_step,
    no_tuning,
    tuning_law_rate,
    tuning_rate,
    tuning_residual,
)

#: Torque structures: Slotine-Li ``Y(q, dq, v, a) Θ^ + K_D S`` or computed
#: torque ``Y(q, dq, dq, a) Θ^ = H^ a + C^ dq + g^``.
STRUCTURES = ("slotine-li", "computed-torque")
SLOTINE_LI, COMPUTED_TORQUE = range(2)
#: Which regressor the tuning law uses: none, ``Z(q, dq, ddq_n)`` (geometric),
#: ``Y(q, dq, v, dv)`` computed for it, or the torque's own ``Y`` (Lyapunov
#: with the Slotine-Li torque and ``a = dv``).
TUNE_NONE, TUNE_RESPONSE, TUNE_SLOTINE_LI, TUNE_TORQUE_REGRESSOR = range(4)
#: Status codes of the phase laws.
OK, STEPPED_TWICE, NOT_STEPPED, CHECK_DUE = range(4)

#: Settings and state of a controller: ``structure`` (index into
#: :data:`STRUCTURES`), ``has_rfpt``, ``diagonal_gain`` (K_D diagonal),
#: ``tuning_kind`` (:mod:`.tuning` kinds), ``tuning_regressor`` (``TUNE_*``),
#: ``polarize`` (compute ``½(dq ± v)`` for a Slotine-Li regressor),
#: ``has_safeguard``, ``dt`` [s]; state ``stepped`` (a step awaits its update);
#: and the records of its parts side by side (one kernel argument for all):
#: ``metric``, ``rfpt`` and ``rfpt_state``, ``tuning``, ``safeguard`` (each part's
#: ``record``, ``settings`` or ``state`` is a view of its field after
#: :meth:`RobotController.reset`).
CONTROLLER = np.dtype([
    ("structure", np.int64), ("has_rfpt", np.bool_), ("diagonal_gain", np.bool_),
    ("tuning_kind", np.int64), ("tuning_regressor", np.int64), ("polarize", np.bool_),
    ("has_safeguard", np.bool_), ("dt", np.float64), ("stepped", np.bool_),
    ("metric", METRIC), ("rfpt", RFPT), ("rfpt_state", RFPT_STATE), ("tuning", TUNING),
    ("safeguard", SAFEGUARD),
])
#: A controller's vectors, joint by joint: the measured state ``q, dq`` of the
#: current step, the error signals ``e, de, S, v, dv, ddq_des`` (docs/method.md
#: §5), the command ``a``, the torque ``tau``, the polarization velocities
#: ``plus, minus`` (``½(dq ± v)``), and what :meth:`RobotController.update`
#: received: ``acceleration`` and ``tau_used``.
CONTROLLER_JOINT = np.dtype([(k, np.float64) for k in (
    "q", "dq", "e", "de", "S", "v", "dv", "ddq_des", "a", "tau", "plus", "minus",
    "acceleration", "tau_used")])
#: Per parameter: the estimate ``theta`` (Θ^_n) and the tuning's ``theta_next``.
PARAMETER = np.dtype([("theta", np.float64), ("theta_next", np.float64)])


@dataclass
class ControlOutput:
    """What one cycle computed: ``tau`` the torque, ``a`` the acceleration
    command it used, ``theta`` the estimate it used (before tuning), plus the
    error signals; arrays of shape (n,) except ``theta`` (dim,)."""

    tau: np.ndarray
    a: np.ndarray
    theta: np.ndarray
    signals: ErrorSignals


#: The arrays of a controller the phase laws take, by name, grouped by owner:
#: the controller's ``record`` (:data:`CONTROLLER`), ``joints`` (n,)
#: :data:`CONTROLLER_JOINT`, ``parameters`` (dim,) :data:`PARAMETER`, the torque's
#: regressor ``Y`` and the tuning's ``R`` (n, dim), ``K_D`` (n, n); the error
#: metric's ``gains`` and ``xi``; the RFPT's ``rfpt_vectors``; the tuning law's
#: :data:`~.tuning.TuningArrays` ``tuning``; the safeguard's
#: :data:`~.safeguard.SafeguardArrays` ``guard``; the space's raw regressor
#: blocks and column map ``nonzeros``, ``extras``, ``PT``, ``MT``, ``GT``; the
#: parametrization's :data:`~.parametrization.ParametrizationArrays` ``param``.
ControllerArrays = named_struct("ControllerArrays", (
    "record", "joints", "parameters", "Y", "R", "K_D",
    "gains", "xi",
    "rfpt_vectors",
    "tuning",
    "guard",
    "nonzeros", "extras", "PT", "MT", "GT",
    "param",
), __name__)


@kernel
def _new_controller_arrays(*values):
    return ControllerArrays(*values)


# -- the phase laws -----------------------------------------------------------------------
# Each takes a controller's ControllerArrays ``c``; RobotController.step/update and
# the closed loop's entry kernels call them in the order of PHASES.


@kernel
def controller_command(c, q_in, dq_in, qN, dqN, ddqN):
    """Phase 1: store the measured state, the error signals (docs/method.md §5) and the
    acceleration command ``a`` (``r`` of the RFPT, else ``dv`` for Slotine-Li,
    ``ddq_des`` for computed torque; §6-7); ``½(dq ± v)`` for the regressor.

    Returns :data:`STEPPED_TWICE` (and changes nothing) when the previous step
    has not had its update.
    """
    rec, joints = c.record, c.joints
    s = rec[0]
    if s["stepped"]:
        return STEPPED_TWICE
    s["stepped"] = True
    q, dq, a, v, dv = joints["q"], joints["dq"], joints["a"], joints["v"], joints["dv"]
    ddq_des = joints["ddq_des"]
    n = q.shape[0]
    for i in range(n):
        q[i] = q_in[i]
        dq[i] = dq_in[i]
    gains = c.gains
    error_signals(rec["metric"], gains["Lambda"], gains["Lambda2"], c.xi, q, dq, qN, dqN,
                  ddqN, joints["e"], joints["de"], joints["S"], v, dv, ddq_des)
    if s["has_rfpt"]:
        vectors = c.rfpt_vectors
        r = vectors["r"]
        rfpt_command(rec["rfpt"], rec["rfpt_state"], ddq_des, vectors["realized"], r)
        for i in range(n):
            a[i] = r[i]
    elif s["structure"] == SLOTINE_LI:
        for i in range(n):
            a[i] = dv[i]
    else:
        for i in range(n):
            a[i] = ddq_des[i]
    if s["polarize"]:
        polarization_velocities(dq, v, joints["plus"], joints["minus"])
    return OK


@kernel
def controller_torque(c):
    """Phase 2 (after the torque regressor's raw blocks): ``Y`` and the torque
    (docs/method.md §6); returns whether the torque is finite."""
    joints, Y = c.joints, c.Y
    s = c.record[0]
    dq, a = joints["dq"], joints["a"]
    slotine_li = s["structure"] == SLOTINE_LI
    if slotine_li:
        assemble_slotine_li(c.nonzeros, c.extras, c.PT, c.MT, c.GT, dq, joints["v"], a, Y)
    else:
        assemble_regressor(c.nonzeros, c.extras, c.PT, c.GT, dq, a, Y)
    return control_torque(slotine_li, s["diagonal_gain"], Y, c.parameters["theta"], c.K_D,
                          joints["S"], joints["tau"])


@kernel
def _pulled_back_memory(param, memory, theta):
    """The memory's ``rows``: each kept ``Z_j ∂π/∂η`` at the current η."""
    SZ, rows = memory.SZ, memory.rows
    n = SZ.shape[1]
    for j in range(memory.state[0]["count"]):
        parametrized_regressor(param, SZ[j], theta, rows[j * n:(j + 1) * n])


@kernel
def controller_tune(c, acceleration, tau_used):
    """Phase 3 (after the tuning regressor's raw blocks): ``Θ^_{n+1}`` of the tuning
    law (docs/method.md §8; with the Gram-Schmidt law's memory of data when it keeps
    one) into ``theta_next``, in the parametrization's coordinates (docs/method.md
    §16); counts the safeguard's cycles.

    ``acceleration``: the plant's response ``ddq_n`` (or its estimate), ``tau_used``
    the torque the plant received. Returns :data:`CHECK_DUE` when the safeguard
    checks this step (``q_next`` then holds ``q + δt dq``: the inertia basis at it,
    then :func:`controller_check`), :data:`NOT_STEPPED` without a step.
    """
    rec, joints, parameters, R = c.record, c.joints, c.parameters, c.R
    s = rec[0]
    if not s["stepped"]:
        return NOT_STEPPED
    if s["tuning_kind"] == NO_TUNING:
        return OK
    q, dq = joints["q"], joints["dq"]
    mode = s["tuning_regressor"]
    if mode == TUNE_RESPONSE:
        assemble_regressor(c.nonzeros, c.extras, c.PT, c.GT, dq, acceleration, R)
    elif mode == TUNE_SLOTINE_LI:
        assemble_slotine_li(c.nonzeros, c.extras, c.PT, c.MT, c.GT, dq, joints["v"],
                            joints["dv"], R)
    theta, theta_next = parameters["theta"], parameters["theta_next"]
    settings = rec["tuning"]
    tuning = c.tuning
    param = c.param
    if s["tuning_kind"] == COMPOSITE:
        # The prediction's blocks are this cycle's (docs/method.md §18).
        composite_rate(settings, tuning, param, c.nonzeros, c.extras, c.GT, q, dq, tau_used,
                       theta, R, joints["S"], s["dt"])
    elif param.record[0]["kind"] == LOG_CHOLESKY:
        # The residual in Θ, the law on the rows R ∂π/∂η (docs/method.md §16); the
        # memory keeps R in Θ and projects its rows pulled back at this η (§8).
        due = memory_offer(settings, tuning, R, tau_used)
        tuning_residual(settings, tuning, R, tau_used, theta)
        parametrized_regressor(param, R, theta, param.Rc)
        tuning_law_rate(settings, tuning, param.Rc, joints["S"])
        if due:
            _pulled_back_memory(param, tuning.memory, theta)
            memory_step(settings, tuning, theta, s["dt"])
    else:
        # The geometric law's memory (docs/method.md §8): offered Z before the
        # Gram-Schmidt overwrites it, projected after the cycle's rate.
        due = memory_offer(settings, tuning, R, tau_used)
        tuning_rate(settings, tuning, R, joints["S"], tau_used, theta)
        if due:
            memory_rows(settings, tuning)
            memory_step(settings, tuning, theta, s["dt"])
    dt = s["dt"]
    parametrized_step(param, tuning.parameters["rate"], dt, theta, theta_next)
    if s["has_safeguard"]:
        q_next = c.guard.q_next
        g = rec["safeguard"][0]
        g["cycle"] += 1
        if g["cycle"] % g["every"] == 0:
            for i in range(q.shape[0]):
                q_next[i] = q[i] + dt * dq[i]
            return CHECK_DUE
    return OK


@kernel
def controller_check(c):
    """Phase 3b (when :func:`controller_tune` returned :data:`CHECK_DUE`, after the
    inertia basis at ``q_next``): the safeguard limits ``theta_next``."""
    safeguard_limit(c.record["safeguard"], c.guard, c.parameters["theta_next"])


@kernel
def controller_finish(c, acceleration):
    """Phase 4: ``Θ^ ← Θ^_{n+1}`` (and the parametrization's coordinates), the RFPT's
    memory ``f_n``, ``ξ += δt e``; the step is done."""
    rec, parameters = c.record, c.parameters
    s = rec[0]
    if s["tuning_kind"] != NO_TUNING:
        theta, theta_next = parameters["theta"], parameters["theta_next"]
        for k in range(theta.shape[0]):
            theta[k] = theta_next[k]
        parametrization_finish(c.param)
    if s["has_rfpt"]:
        rfpt_observe(rec["rfpt_state"], acceleration, c.rfpt_vectors["realized"])
    integrate_error(c.xi, c.joints["e"], s["dt"])
    s["stepped"] = False


#: The order of a cycle's phases, between which the caller computes a space's raw
#: regressor blocks (Pinocchio), the plant's response and the safeguard's basis:
#: :meth:`RobotController.step` (command, torque blocks, torque), then
#: :meth:`RobotController.update` (tuning blocks, tune, [basis, check], finish); the
#: closed loop's entry kernels run the same phases in the same order.
PHASES = ("command", "torque blocks", "torque", "tuning blocks", "tune", "inertia basis",
          "check", "finish")


# -- the controller -----------------------------------------------------------------------


class RobotController:
    """Slotine-Li / computed-torque controller with optional RFPT and tuning.

    ``space``: a parameter space (regressors and raw blocks, ``dim``);
    ``theta0``: initial estimate Θ^_0; ``Lambda`` [1/s] and ``K_D``
    [N s/m or N m s/rad]: scalars, per-joint vectors or matrices;
    ``safeguard``: an optional
    :class:`~adaptive_rfpt.controllers.safeguard.InertiaSafeguard` that limits
    every tuning step (None: the tuning law's step as it is; it may be
    assigned before :meth:`reset`).

    State (the same arrays from one :meth:`reset` to the next): ``record``
    (:data:`CONTROLLER`), ``joints`` (n,) :data:`CONTROLLER_JOINT` (each field
    also an attribute: ``controller.e`` is ``controller.joints['e']``),
    ``parameters`` (dim,) :data:`PARAMETER` (``theta``, ``theta_next``), the
    regressors ``Y`` (n, dim) of the torque and ``R_tuning`` (n, dim) of the
    tuning.
    """

    def __init__(
        self,
        space,
        theta0,
        *,
        Lambda=METRIC_DECLARATION.defaults["Lambda"],
        K_D=TORQUE_DECLARATION.defaults["K_D"],
        structure: str = "slotine-li",
        rfpt: RFPTDeformation | None = None,
        tuning: TuningLaw | None = None,
        name: str | None = None,
        safeguard=None,
    ):
        if structure not in STRUCTURES:
            raise ValueError(f"unknown structure {structure!r}: choose one of {STRUCTURES}")
        n = space.dynamics.n
        self.space = space
        self.n = n
        self.theta0 = self._checked_theta(theta0)
        self.metric = ErrorMetric(Lambda, n)
        self.structure = structure
        self.K_D = gain_matrix(K_D, n, "K_D") if structure == "slotine-li" else None
        self.rfpt = rfpt
        self.tuning = tuning
        # Optional InertiaSafeguard (controllers/safeguard.py): limits the
        # tuning steps so that H^(q) stays positive definite.
        self.safeguard = safeguard
        self.name = name or _default_name(structure, rfpt, tuning)
        self.dt = np.nan
        self.record = record(CONTROLLER)
        self.terms = space.regressor_terms()
        self.joints = np.zeros(n, dtype=CONTROLLER_JOINT)
        for key in CONTROLLER_JOINT.names:
            setattr(self, key, self.joints[key])
        self.parameters = np.zeros(space.dim, dtype=PARAMETER)
        self.parameters["theta"] = self.theta0
        self.theta_next = self.parameters["theta_next"]
        self.Y = np.zeros((n, space.dim))
        self.R_tuning = np.zeros((n, space.dim))
        # The coordinates the tuning law moves (docs/method.md §16), set by reset().
        self.parametrization = Parametrization()
        #: The arrays of the phase laws (a ControllerArrays), built by reset().
        self.kernels = None
        self._torque_blocks: Callable[[], None] | None = None
        self._tuning_blocks: Callable[[], None] | None = None
        self._base: tuple[np.ndarray, np.ndarray] | None = None  # _base_map(), once

    def _checked_theta(self, theta0) -> np.ndarray:
        try:
            theta0 = np.array(theta0, dtype=float)
        except (TypeError, ValueError) as exc:
            raise JointArrayError(f"theta0: is not an array of numbers ({exc})") from None
        space = self.space
        if theta0.shape != (space.dim,):
            raise JointArrayError(
                f"theta0 has {theta0.size} entries but the parameter space has {space.dim} "
                f"({', '.join(space.names[:6])}{', ...' if space.dim > 6 else ''})"
            )
        if not np.all(np.isfinite(theta0)):
            raise ValueError("theta0 must be finite")
        return theta0

    @property
    def theta(self) -> np.ndarray:
        """The current estimate Θ^ (dim,) (a view of ``parameters``; assignments copy
        into it)."""
        return self.parameters["theta"]

    @theta.setter
    def theta(self, value) -> None:
        self.parameters["theta"] = value

    # -- set-up ------------------------------------------------------------------------
    def reset(self, dt: float, theta0: np.ndarray | None = None) -> None:
        """Start a run with control period ``dt`` [s]: ξ = 0, Θ^ = Θ^_0, RFPT cleared."""
        self.dt = positive_scalar(dt, "dt")
        if theta0 is not None:
            self.theta0 = self._checked_theta(theta0)
        n, dim = self.n, self.space.dim
        self.parameters["theta"] = self.theta0
        self.parameters["theta_next"] = self.theta0
        self.metric.reset()
        rfpt, tuning, safeguard = self.rfpt, self.tuning, self.safeguard
        if rfpt is not None:
            if not isinstance(rfpt, RFPTDeformation):
                raise TypeError(f"rfpt must be an RFPTDeformation, got {type(rfpt).__name__}")
            rfpt.reset(n)
        if tuning is not None:
            if not ((isinstance(tuning, TuningLaw) and tuning.kind in (GEOMETRIC, LYAPUNOV,
                                                                       NATURAL)
                     and type(tuning).step is TuningLaw.step)
                    or type(tuning) is CompositeTuning):
                raise TypeError(
                    f"tuning must be a GeometricTuning, a LyapunovTuning, a NaturalTuning or "
                    f"a CompositeTuning (the cycle runs their compiled laws), got "
                    f"{type(tuning).__name__}"
                )
        start, coordinates = self._reset_parametrization(n, tuning, safeguard)
        self.parameters["theta"] = start
        self.parameters["theta_next"] = start
        if isinstance(tuning, CompositeTuning):
            terms = self.terms
            base = columns = None
            if self.parametrization.kind == KINDS[LOG_CHOLESKY]:
                base = self._base_map()
                columns = (self.parametrization.link_columns,
                           self.parametrization.free_columns)
            scales = parameter_scales(self.space)
            if base is not None and scales is not None:  # the gain is over K Θ (§18)
                scales = base_scales(base[0], scales)
            tuning.attach((*terms.prediction_arrays(), terms.GT), dim, base, columns, scales)
        if isinstance(tuning, GeometricTuning):  # its memory keeps rows in Θ (§8)
            tuning.set_sample_width(dim)
        if tuning is not None:
            tuning.reset(coordinates, n)
        law = tuning if tuning is not None else no_tuning(n, dim)
        if safeguard is not None:
            safeguard.reset(self.space, self.theta0)
        guard = safeguard if safeguard is not None and tuning is not None else None
        s = self.record[0]
        s["structure"] = STRUCTURES.index(self.structure)
        s["has_rfpt"] = rfpt is not None
        K_D = self.K_D if self.K_D is not None else np.zeros((n, n))
        s["diagonal_gain"] = diagonal_or_none(K_D) is not None
        s["tuning_kind"] = law.kind
        if tuning is None:
            mode = TUNE_NONE
        elif tuning.needs_response_regressor:
            mode = TUNE_RESPONSE
        elif self.structure == "slotine-li" and rfpt is None:
            mode = TUNE_TORQUE_REGRESSOR
        else:
            mode = TUNE_SLOTINE_LI
        s["tuning_regressor"] = mode
        s["polarize"] = self.structure == "slotine-li" or mode == TUNE_SLOTINE_LI
        s["has_safeguard"] = guard is not None
        s["dt"] = self.dt
        s["stepped"] = False
        self._K_D = K_D
        R = self.Y if mode == TUNE_TORQUE_REGRESSOR else self.R_tuning
        rfpt_part = rfpt if rfpt is not None else RFPTDeformation()
        guard_part = guard if guard is not None else InertiaSafeguard()
        self._adopt(self.metric, "settings", "metric")
        self._adopt(rfpt_part, "settings", "rfpt")
        self._adopt(rfpt_part, "state", "rfpt_state")
        self._adopt(law, "settings", "tuning")
        self._adopt(guard_part, "record", "safeguard")
        nonzeros, extras, PT, MT, GT = self.terms.arrays
        self.kernels = _new_controller_arrays(*struct_values(ControllerArrays, dict(
            record=self.record, joints=self.joints, parameters=self.parameters, Y=self.Y,
            R=R, K_D=K_D, gains=self.metric.gains, xi=self.metric.xi,
            rfpt_vectors=rfpt_part.vectors, tuning=law.kernel_data,
            guard=guard_part.kernel_data, nonzeros=nonzeros, extras=extras, PT=PT, MT=MT, GT=GT,
            param=self.parametrization.kernel_data)))
        terms = self.terms
        if self.structure == "slotine-li":
            self._torque_blocks = terms.slotine_li_call(self.q, self.dq, self.v, self.a,
                                                        self.plus, self.minus)
        else:
            self._torque_blocks = terms.response_call(self.q, self.dq, self.a)
        self._tuning_blocks = self.tuning_blocks(self.acceleration)

    def _reset_parametrization(self, n: int, tuning, safeguard) -> tuple[np.ndarray, np.ndarray]:
        """The tuning's coordinates (docs/method.md §16): log-Cholesky in a space with
        physical blocks, the natural step for the natural law, else Θ itself.
        Returns the start Θ^_0 (moved inside the cone where a link is on its
        boundary) and the law's start coordinates."""
        physical = has_physical_blocks(self.space)
        if isinstance(tuning, NaturalTuning):
            if not physical:
                raise ValueError(natural_space_message(self.space))
            kind = NATURAL_STEP
        elif tuning is not None and physical:
            kind = LOG_CHOLESKY
        else:
            kind = IDENTITY
        if kind != IDENTITY and safeguard is not None:
            raise ValueError(
                f"controller {self.name!r}: no inertia safeguard in the {KINDS[kind]} "
                "coordinates: every link's estimate is a physical body by construction and "
                "the safeguard's backtracking would move Θ^ off them (free joint columns are "
                "not kept physical; the H^ diagnostic reports them, docs/method.md §16); "
                "remove the safeguard")
        if kind == LOG_CHOLESKY and isinstance(tuning, GeometricTuning) and tuning.scaling:
            raise GainError(
                f"controller {self.name!r}: scaling (s = |Θ^_0|) has no meaning in the "
                "log-cholesky coordinates η (log-scale and shear entries, some of them ~0, "
                "in units that depend on the mass unit): set gains.scaling = false, or use "
                "the full parameter space for a scaled Gram-Schmidt law (docs/method.md §16)")
        blocks = self.space.physical_blocks() if kind != IDENTITY else None
        gains = {}
        if kind == NATURAL_STEP:
            gains = {"link_gain": tuning.link_gains(blocks.links),
                     "free_gain": tuning.free_gains(blocks.free_columns.size)}
        return self.parametrization.reset(kind, n, self.theta0, blocks, **gains)

    def _base_map(self) -> tuple[np.ndarray, np.ndarray]:
        """``(K, independent)`` of the space's base space (``Θ_b = K Θ``, its columns
        ``Z[:, independent]``): the coordinates of the composite law's memory in the
        log-Cholesky space (docs/method.md §18); computed once per controller."""
        if self._base is None:
            base = BaseSpace(self.space)
            self._base = (base.K, np.asarray(base.independent, dtype=np.int64))
        return self._base

    def space_kind(self) -> str:
        """The kind of the tuning's coordinates (``identity``, ``log-cholesky``,
        ``natural``) of the last :meth:`reset`."""
        return self.parametrization.kind

    def _adopt(self, part, attribute: str, field: str) -> None:
        """Move a part's record into the field ``field`` of the controller's record; the
        part's ``attribute`` becomes a view of it (its values are kept)."""
        own = getattr(part, attribute)
        view = self.record[field]
        if own is not view:
            view[0] = own[0]
            setattr(part, attribute, view)

    def torque_blocks(self) -> Callable[[], None]:
        """The raw-block call of the torque regressor (after :func:`controller_command`),
        bound to the controller's arrays."""
        self._require_reset()
        return self._torque_blocks

    def tuning_blocks(self, acceleration: np.ndarray) -> Callable[[], None] | None:
        """The raw-block call of the tuning regressor for the response in the array
        ``acceleration`` (None: the tuning needs none)."""
        mode = self.record[0]["tuning_regressor"]
        terms = self.terms
        if isinstance(self.tuning, CompositeTuning):
            # Y(q, dq, v, dv) when the torque's regressor is not it and its term counts
            # (tracking > 0: with 0 the term is 0 · Y, whatever Y holds), and the
            # prediction's block at the previous state with the velocity's forward
            # difference as acceleration (docs/method.md §18).
            comp, dq, dt = self.tuning.composite, self.dq, self.dt
            dq_prev, ddq_prev = comp["dq_prev"], comp["ddq_prev"]
            previous = terms.prediction_call(comp["q_prev"], dq_prev, ddq_prev)

            def predict():
                forward_difference(dq, dq_prev, dt, ddq_prev)
                previous()
            if mode != TUNE_SLOTINE_LI or self.tuning.values["tracking"] == 0.0:
                return predict
            slotine_li = terms.slotine_li_call(self.q, self.dq, self.v, self.dv, self.plus,
                                               self.minus)

            def call():
                slotine_li()
                predict()
            return call
        if mode == TUNE_RESPONSE:
            # The torque's blocks computed R(q, 0, 0) at this q already.
            return terms.response_call(self.q, self.dq, acceleration, gravity=False)
        if mode == TUNE_SLOTINE_LI:
            return terms.slotine_li_call(self.q, self.dq, self.v, self.dv, self.plus,
                                         self.minus)
        return None

    def _require_reset(self) -> None:
        if self.kernels is None:
            raise RuntimeError(f"controller {self.name!r}: call reset(dt) before step()")

    # -- the cycle ---------------------------------------------------------------------
    def step(self, q, dq, qN, dqN, ddqN) -> ControlOutput:
        """Torque of this cycle from the measured state and the nominal motion
        (the arrays of the result are copies)."""
        self.command(q, dq, qN, dqN, ddqN)
        return ControlOutput(
            tau=self.tau.copy(),
            a=self.a.copy(),
            theta=self.theta.copy(),
            signals=ErrorSignals(self.e.copy(), self.de.copy(), self.S.copy(), self.v.copy(),
                                 self.dv.copy(), self.ddq_des.copy()),
        )

    def command(self, q, dq, qN, dqN, ddqN) -> np.ndarray:
        """What :meth:`step` computes, without copies: returns the controller's own
        torque array ``tau`` (n,), overwritten by the next cycle (for a paced loop:
        with float64 arrays in, it allocates nothing)."""
        self._require_reset()
        k, n = self.kernels, self.n
        code = controller_command(k, joint_vector(q, n, "q"), joint_vector(dq, n, "dq"),
                                  joint_vector(qN, n, "qN"), joint_vector(dqN, n, "dqN"),
                                  joint_vector(ddqN, n, "ddqN"))
        if code == STEPPED_TWICE:
            raise RuntimeError(
                f"controller {self.name!r}: step() called again before update(): give it "
                "the response of the previous step first (a lost tuning step otherwise)"
            )
        self._torque_blocks()
        controller_torque(k)
        return self.tau

    def update(self, ddq: np.ndarray, tau_applied: np.ndarray | None = None) -> None:
        """Take the plant's response ``ddq_n`` of this cycle (shape (n,)).

        ``tau_applied`` is the torque the plant received (after saturation);
        the tuning uses it when given, else the commanded torque.
        """
        self._require_reset()
        if not self.record[0]["stepped"]:
            raise RuntimeError("update() needs a step() first in the same cycle")
        self.acceleration[:] = joint_vector(ddq, self.n, "ddq")
        self.tau_used[:] = (self.tau if tau_applied is None
                            else joint_vector(tau_applied, self.n, "tau_applied"))
        k = self.kernels
        if self._tuning_blocks is not None:
            self._tuning_blocks()
        code = controller_tune(k, self.acceleration, self.tau_used)
        if code == CHECK_DUE:
            guard = self.safeguard
            self.space.inertia_basis_into(guard.q_next, guard.basis)
            controller_check(k)
        controller_finish(k, self.acceleration)


def natural_space_message(space) -> str:
    """Why the natural law cannot run in ``space``, and the fix."""
    return (f"the natural adaptation law moves each link's pseudo-inertia, so it needs a "
            f"parameter space of per-link inertial parameters: use parameter_space = "
            f"'log-cholesky' (CLI --space log-cholesky), not {type(space).__name__}")


def _default_name(structure, rfpt, tuning) -> str:
    if structure == "computed-torque":
        return "rfpt" if rfpt is not None else "computed-torque"
    if isinstance(tuning, NaturalTuning):
        return "natural-slotine-li-rfpt" if rfpt is not None else "natural-slotine-li"
    if isinstance(tuning, LyapunovTuning):
        return "slotine-li"
    if isinstance(tuning, GeometricTuning):
        return "modified-slotine-li-rfpt" if rfpt is not None else "modified-slotine-li"
    if isinstance(tuning, CompositeTuning):
        return "composite-slotine-li-rfpt" if rfpt is not None else "composite-slotine-li"
    return "slotine-li-fixed"


# -- the named controllers of docs/method.md §6 ------------------------------------------

#: The declarations of a controller's parts (error metric, torque, RFPT, tuning laws).
DECLARATIONS = (METRIC_DECLARATION, TORQUE_DECLARATION, RFPT_DECLARATION,
                GEOMETRIC_DECLARATION, LYAPUNOV_DECLARATION, NATURAL_DECLARATION,
                COMPOSITE_DECLARATION)
#: The factories' default gains, from the declarations (Gamma: the Lyapunov law's and
#: the natural law's free columns' share their default).
_D = {key: c.default(key) for c in DECLARATIONS for key in c.keys if key != "h_min"}


def computed_torque(space, theta, *, Lambda=_D["Lambda"]) -> RobotController:
    """``Q = H^ ddq_des + C^ dq + g^`` with a fixed model."""
    return RobotController(space, theta, Lambda=Lambda, structure="computed-torque")




def fixed_model_rfpt(space, theta, *, Lambda=_D["Lambda"], K_c=_D["K_c"], B_c=_D["B_c"],
                     A_c=_D["A_c"]) -> RobotController:
    """``Q = H^ r + C^ dq + g^`` with the RFPT-deformed ``r`` and a fixed model."""
    return RobotController(
        space,
        theta,
        Lambda=Lambda,
        structure="computed-torque",
        rfpt=RFPTDeformation(K_c=K_c, B_c=B_c, A_c=A_c),
    )


def slotine_li(space, theta0, *, Lambda=_D["Lambda"], K_D=_D["K_D"],
               Gamma=_D["Gamma"]) -> RobotController:
    """Classic ASLRC: ``Q = Y(q, dq, v, dv) Θ^ + K_D S``, Lyapunov tuning."""
    return RobotController(space, theta0, Lambda=Lambda, K_D=K_D, tuning=LyapunovTuning(Gamma))


#: The geometric law's memory defaults (the composite law declares the same keys with
#: its own defaults, which :data:`_D` holds).
_G = {key: GEOMETRIC_DECLARATION.default(key) for key in ("history", "select_every")}


def modified_slotine_li(
    space, theta0, *, Lambda=_D["Lambda"], K_D=_D["K_D"], alpha=_D["alpha"],
    epsilon=_D["epsilon"], scaling=_D["scaling"], history=_G["history"],
    select_every=_G["select_every"]
) -> RobotController:
    """``Q = Y(q, dq, v, dv) Θ^ + K_D S`` with the Gram-Schmidt tuning (with ``history >
    0``: its memory of data, docs/method.md §8)."""
    return RobotController(
        space,
        theta0,
        Lambda=Lambda,
        K_D=K_D,
        tuning=GeometricTuning(alpha=alpha, epsilon=epsilon, scaling=scaling,
                               history=history, select_every=select_every),
    )


def modified_slotine_li_rfpt(
    space,
    theta0,
    *,
    Lambda=_D["Lambda"],
    K_D=_D["K_D"],
    alpha=_D["alpha"],
    epsilon=_D["epsilon"],
    scaling=_D["scaling"],
    history=_G["history"],
    select_every=_G["select_every"],
    K_c=_D["K_c"],
    B_c=_D["B_c"],
    A_c=_D["A_c"],
) -> RobotController:
    """``Q = Y(q, dq, v, r) Θ^ + K_D S``: Gram-Schmidt tuning (with ``history > 0`` its
    memory of data) and the RFPT command ``r``."""
    return RobotController(
        space,
        theta0,
        Lambda=Lambda,
        K_D=K_D,
        rfpt=RFPTDeformation(K_c=K_c, B_c=B_c, A_c=A_c),
        tuning=GeometricTuning(alpha=alpha, epsilon=epsilon, scaling=scaling,
                               history=history, select_every=select_every),
    )


def natural_slotine_li(space, theta0, *, Lambda=_D["Lambda"], K_D=_D["K_D"],
                       gamma=_D["gamma"], Gamma=_D["Gamma"]) -> RobotController:
    """``Q = Y(q, dq, v, dv) Θ^ + K_D S`` with the natural adaptation law (docs/method.md
    §16): ``dĴ_i/dt = (1/γ_i) Ĵ_i W_i Ĵ_i``, ``W_i`` the adjoint of link i's part
    of ``Yᵀ(q, dq, v, dv) S``. Its Lyapunov function (Lee, Kwon, Park 2018)

        V = ½ Sᵀ H S + Σ_i γ_i D(J_i ‖ Ĵ_i),
        D(J ‖ Ĵ) = log det Ĵ − log det J + tr(Ĵ⁻¹ J) − 4,

    with ``S = v − dq`` and ``H dS = −Y (Θ^ − Θ) − C S − K_D S`` gives
    ``d/dt ½ SᵀHS = −Sᵀ Y (Θ^ − Θ) − Sᵀ K_D S`` (``Ḣ − 2C`` skew) and
    ``γ_i dD/dt = tr(Ĵ_i⁻¹ dĴ_i Ĵ_i⁻¹ (Ĵ_i − J_i)) γ_i = tr(W_i (Ĵ_i − J_i))``, which is
    link i's part of ``(Yᵀ S)ᵀ (Θ^ − Θ)``: so ``V̇ = −Sᵀ K_D S ≤ 0``. ``gamma``
    [J = N m: ``γ D`` is an energy, ``D`` is dimensionless]: a positive scalar or one
    per link with a mass. ``Gamma``: the Lyapunov gain of the free columns (the
    space's joint columns: ``Θ_k += δt (Yᵀ S)_k / Γ_k``; they add
    ``½ Σ_k Γ_k Θ~_k²`` to ``V``): a positive scalar, one positive value per free
    column or a diagonal matrix.
    Needs the ``log-cholesky`` space (its link blocks)."""
    _require_link_blocks(space)
    return RobotController(space, theta0, Lambda=Lambda, K_D=K_D,
                           tuning=NaturalTuning(gamma=gamma, Gamma=Gamma))


def natural_slotine_li_rfpt(space, theta0, *, Lambda=_D["Lambda"], K_D=_D["K_D"],
                            gamma=_D["gamma"], Gamma=_D["Gamma"], K_c=_D["K_c"],
                            B_c=_D["B_c"], A_c=_D["A_c"]) -> RobotController:
    """``Q = Y(q, dq, v, r) Θ^ + K_D S``: the natural law (:func:`natural_slotine_li`, its
    gradient from ``Y(q, dq, v, dv)``, ``gamma`` and ``Gamma`` as there) and the RFPT
    command ``r``."""
    _require_link_blocks(space)
    return RobotController(space, theta0, Lambda=Lambda, K_D=K_D,
                           rfpt=RFPTDeformation(K_c=K_c, B_c=B_c, A_c=A_c),
                           tuning=NaturalTuning(gamma=gamma, Gamma=Gamma))


def composite_slotine_li(space, theta0, *, Lambda=_D["Lambda"], K_D=_D["K_D"],
                         bandwidth=_D["bandwidth"], forgetting=_D["forgetting"],
                         gain_start=_D["gain_start"], gain_shape=_D["gain_shape"],
                         gain_bound=_D["gain_bound"],
                         gain_floor=_D["gain_floor"], gain_check=_D["gain_check"],
                         history=_D["history"], select_every=_D["select_every"],
                         tracking=_D["tracking"],
                         friction_min_speed=_D["friction_min_speed"]) -> RobotController:
    """``Q = Y(q, dq, v, dv) Θ^ + K_D S`` with the composite law (docs/method.md §18):
    ``dΘ^/dt = P (tracking · Yᵀ S + Wᵀ(τ_f − W Θ^) + Σ_j W_jᵀ(τ_f,j − W_j Θ^))``, the
    least-squares gain ``P`` with bounded-gain forgetting and the memory of
    ``history`` samples (0: off); ``friction_min_speed`` > 0 leaves out the rows of slow
    joints with friction columns (:mod:`.slow_rows`)."""
    return RobotController(space, theta0, Lambda=Lambda, K_D=K_D, tuning=CompositeTuning(
        bandwidth=bandwidth, forgetting=forgetting, gain_start=gain_start,
        gain_shape=gain_shape, gain_bound=gain_bound, gain_floor=gain_floor,
        gain_check=gain_check, history=history, select_every=select_every, tracking=tracking,
        friction_min_speed=friction_min_speed))


def composite_slotine_li_rfpt(space, theta0, *, Lambda=_D["Lambda"], K_D=_D["K_D"],
                              bandwidth=_D["bandwidth"], forgetting=_D["forgetting"],
                              gain_start=_D["gain_start"], gain_shape=_D["gain_shape"],
                              gain_bound=_D["gain_bound"],
                              gain_floor=_D["gain_floor"], gain_check=_D["gain_check"],
                              history=_D["history"], select_every=_D["select_every"],
                              tracking=_D["tracking"],
                              friction_min_speed=_D["friction_min_speed"], K_c=_D["K_c"],
                              B_c=_D["B_c"], A_c=_D["A_c"]) -> RobotController:
    """``Q = Y(q, dq, v, r) Θ^ + K_D S``: the composite law (:func:`composite_slotine_li`,
    its tracking term from ``Y(q, dq, v, dv)``) and the RFPT command ``r``."""
    return RobotController(space, theta0, Lambda=Lambda, K_D=K_D,
                           rfpt=RFPTDeformation(K_c=K_c, B_c=B_c, A_c=A_c),
                           tuning=CompositeTuning(
                               bandwidth=bandwidth, forgetting=forgetting,
                               gain_start=gain_start, gain_shape=gain_shape,
                               gain_bound=gain_bound, gain_floor=gain_floor,
                               gain_check=gain_check, history=history,
                               select_every=select_every, tracking=tracking,
                               friction_min_speed=friction_min_speed))


def _require_link_blocks(space) -> None:
    if not has_physical_blocks(space):
        raise ValueError(natural_space_message(space))


#: Controller names (CLI and scenario files) -> factory.
CONTROLLERS = {
    "computed-torque": computed_torque,
    "rfpt": fixed_model_rfpt,
    "slotine-li": slotine_li,
    "modified-slotine-li": modified_slotine_li,
    "modified-slotine-li-rfpt": modified_slotine_li_rfpt,
    "natural-slotine-li": natural_slotine_li,
    "natural-slotine-li-rfpt": natural_slotine_li_rfpt,
    "composite-slotine-li": composite_slotine_li,
    "composite-slotine-li-rfpt": composite_slotine_li_rfpt,
}
#: Controller name -> the declaration of its tuning law (where two laws declare the
#: same key, ``history`` and ``select_every``, the controller's law says what it means).
TUNING_DECLARATIONS = {
    "slotine-li": LYAPUNOV_DECLARATION,
    "modified-slotine-li": GEOMETRIC_DECLARATION,
    "modified-slotine-li-rfpt": GEOMETRIC_DECLARATION,
    "natural-slotine-li": NATURAL_DECLARATION,
    "natural-slotine-li-rfpt": NATURAL_DECLARATION,
    "composite-slotine-li": COMPOSITE_DECLARATION,
    "composite-slotine-li-rfpt": COMPOSITE_DECLARATION,
}


def make_controller(name: str, space, theta0, **gains) -> RobotController:
    """A controller by name (see :data:`CONTROLLERS`) with its gains as keywords."""
    try:
        factory = CONTROLLERS[name]
    except KeyError:
        raise ValueError(
            f"unknown controller {name!r}: choose one of {', '.join(CONTROLLERS)}"
        ) from None
    try:
        return factory(space, theta0, **gains)
    except TypeError as exc:
        import inspect

        allowed = [
            p
            for p in inspect.signature(factory).parameters
            if p not in ("space", "theta", "theta0")
        ]
        raise ValueError(
            f"controller {name!r} takes the gains {', '.join(allowed)}: {exc}"
        ) from None
