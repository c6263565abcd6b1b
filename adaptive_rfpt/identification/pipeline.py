"""From a joint log to parameter estimates (docs/method.md §17).

:func:`identify` derives the states (:mod:`.filtering`), stacks the parent
space's regressor over every sample
(:func:`~adaptive_rfpt.dynamics.stacked_regressor.stacked_regressor`), fits
the first ``1 − holdout`` of the log by ordinary and weighted least squares
(:mod:`.estimators`) and, where the space's parent carries every link's
inertial parameters, the physically consistent fit (:mod:`.consistent`), and
scores each on the held-out last part of the log.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..dynamics import (
    AugmentedSpace,
    BaseSpace,
    FullSpace,
    ParameterSpace,
    RigidBodyDynamics,
    make_parameter_space,
)
from ..dynamics.physical_space import link_blocks_of
from ..dynamics.stacked_regressor import stacked_regressor
from ..robots import Robot
from .consistent import PhysicalFit, lift, physical_fit
from .defaults import HOLDOUT
from .estimators import Estimate, joint_weights, ordinary_least_squares, weighted_least_squares
from .filtering import DEFAULT_CUTOFF, DerivedStates, derive_states, lowpass
from .log import JointLog, LogError

#: The fit samples a filtered log at this many times its cutoff (above Nyquist's 2).
FIT_RATE_FACTOR = 5.0
#: ``progress(stage, fraction)``.
Progress = Callable[[str, float], None]


@dataclass(frozen=True)
class IdentifySettings:
    """What :func:`identify` fits: the parameter ``space`` (a name of
    :data:`~adaptive_rfpt.dynamics.SPACE_NAMES`), its joint columns
    (``armature``; ``friction``: the joints with viscous and Coulomb columns),
    the filter's ``cutoff`` [Hz], ``logged_velocity`` (differentiate the logged
    velocities rather than the positions), ``holdout`` (share of the log's end
    not fitted) and ``physical`` (also the consistent fit)."""

    space: str = "base"
    armature: str | list = "auto"
    friction: str | list = "all"
    cutoff: float = DEFAULT_CUTOFF
    logged_velocity: bool = False
    holdout: float = HOLDOUT
    physical: bool = True


@dataclass
class Identification:
    """Everything :func:`identify` found. ``t``: the samples used (the ends the
    filter spoils dropped); the first ``fit_samples`` are fitted (every
    ``fit_stride``-th), the rest held out. ``held_tau``: the held-out torque as
    fitted (filtered when the states are), ``held_raw_tau``: as logged; the
    ``*_rms`` are per joint [N m or N]."""

    robot: Robot
    settings: IdentifySettings
    space: ParameterSpace
    parent: ParameterSpace
    to_space: np.ndarray
    states: DerivedStates
    t: np.ndarray
    fit_samples: int
    fit_stride: int
    ols: Estimate
    wls: Estimate
    held_t: np.ndarray
    held_tau: np.ndarray
    held_raw_tau: np.ndarray
    held_prediction: np.ndarray
    raw_prediction: np.ndarray
    fit_rms: np.ndarray
    fit_torque_rms: np.ndarray
    held_rms: np.ndarray
    held_raw_rms: np.ndarray
    physical: PhysicalFit | None = None
    physical_prediction: np.ndarray | None = None
    physical_held_rms: np.ndarray | None = None
    physical_held_raw_rms: np.ndarray | None = None
    physical_raw_prediction: np.ndarray | None = None
    physical_theta: np.ndarray | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def theta(self) -> np.ndarray:
        """The weighted least-squares estimate in :attr:`space`, (dim,)."""
        return self.wls.theta

    @property
    def names(self) -> list[str]:
        return list(self.space.names)

    def poorly_identified(self) -> list[tuple[str, float]]:
        """``(name, relative std [%])`` of the parameters the log does not excite."""
        rel = self.wls.relative_std
        return [(self.space.names[k], float(rel[k])) for k in self.wls.poorly_excited()]


def space_for(robot: Robot, settings: IdentifySettings) -> ParameterSpace:
    """The parameter space to identify (joint columns as the settings say)."""
    dynamics = RigidBodyDynamics(robot)
    try:
        return make_parameter_space(settings.space, dynamics, armature=settings.armature,
                                    viscous=settings.friction, coulomb=settings.friction)
    except ValueError as exc:
        raise LogError(f"parameter space: {exc}") from None


def parent_of(space: ParameterSpace) -> tuple[ParameterSpace, np.ndarray]:
    """The space whose columns the regressor is computed in and the map ``M``
    with ``Θ_space = M Θ_parent`` (a base space's ``K``; else the identity)."""
    if isinstance(space, BaseSpace):
        return space.parent, space.K
    return space, np.eye(space.dim)


def _independent(space: ParameterSpace, parent: ParameterSpace) -> np.ndarray:
    if isinstance(space, BaseSpace):
        return np.asarray(space.independent)
    return np.arange(parent.dim)


def has_link_parameters(parent: ParameterSpace) -> bool:
    """Whether ``parent`` is the full inertial parameters of every link (plus joint columns)."""
    rigid = parent.parent if isinstance(parent, AugmentedSpace) else parent
    return isinstance(rigid, FullSpace)


def identify(log: JointLog, robot: Robot, settings: IdentifySettings = IdentifySettings(),
             progress: Progress | None = None) -> Identification:
    """Identify ``robot``'s parameters from ``log`` (its joints in the robot's order)."""
    def report(stage, fraction):
        if progress is not None:
            progress(stage, fraction)

    if list(log.joint_names) != list(robot.joint_names):
        raise LogError(f"{log.source}: the log's joints {log.joint_names} are not the robot's "
                       f"{robot.joint_names}")
    if not 0.0 < settings.holdout < 1.0:
        raise LogError(f"the held-out share must be in (0, 1), got {settings.holdout}")
    space = space_for(robot, settings)
    parent, to_space = parent_of(space)
    report("filtering", 0.0)
    states = derive_states(log, cutoff=settings.cutoff, logged_velocity=settings.logged_velocity)
    n = robot.n
    A_parent = stacked_regressor(parent, states.q, states.dq, states.ddq,
                                 progress=lambda f: report("regressor", f))
    tau = states.tau
    edge = states.edge
    K = len(states.t) - 2 * edge
    fit = int(round((1.0 - settings.holdout) * K))
    # The held-out rows unfiltered: their prediction against the logged torque.
    held_unfiltered = A_parent[(edge + fit) * n:(len(states.t) - edge) * n].copy() \
        if states.filtered else None
    if states.filtered:  # parallel filtering: the torque and every regressor column alike
        report("filtering", 0.5)
        shape = A_parent.shape
        A_parent = lowpass(A_parent.reshape(len(states.t), -1), states.cutoff,
                           states.rate).reshape(shape)
        tau = lowpass(tau, states.cutoff, states.rate)
    keep = slice(edge * n, len(A_parent) - edge * n)
    A_parent, tau, raw, t = (A_parent[keep], states.trim(tau), states.trim(states.tau),
                             states.trim(states.t))
    if held_unfiltered is None:
        held_unfiltered = A_parent[fit * n:]
    if fit < 2 or K - fit < 1:
        raise LogError(f"{log.source}: {K} usable samples: too few to fit and hold out "
                       f"{100 * settings.holdout:g} %")
    stride = fit_stride(states)
    fit_rows = (np.arange(0, fit, stride)[:, None] * n + np.arange(n)).ravel()
    b = np.ascontiguousarray(tau).ravel()
    A = A_parent[:, _independent(space, parent)]
    rows = fit * n
    report("least squares", 0.0)
    ols = ordinary_least_squares(A[fit_rows], b[fit_rows], n)
    wls = weighted_least_squares(A[fit_rows], b[fit_rows], n)
    report("least squares", 1.0)
    prediction = (A[rows:] @ wls.theta).reshape(-1, n)
    independent = _independent(space, parent)
    raw_prediction = (held_unfiltered[:, independent] @ wls.theta).reshape(-1, n)
    fit_residual = (A[:rows] @ wls.theta - b[:rows]).reshape(-1, n)
    out = Identification(
        robot=robot, settings=settings, space=space, parent=parent, to_space=to_space,
        states=states, t=t, fit_samples=fit, fit_stride=stride, ols=ols, wls=wls,
        held_t=t[fit:], held_tau=tau[fit:], held_raw_tau=raw[fit:],
        held_prediction=prediction, fit_rms=_rms(fit_residual),
        fit_torque_rms=_rms(tau[:fit]), held_rms=_rms(prediction - tau[fit:]),
        raw_prediction=raw_prediction, held_raw_rms=_rms(raw_prediction - raw[fit:]))
    if settings.physical and has_link_parameters(parent):
        report("physical fit", 0.0)
        _physical(out, A_parent[fit_rows], b[fit_rows], A_parent[rows:], held_unfiltered)
        report("physical fit", 1.0)
    elif settings.physical:
        out.notes.append(f"no physically consistent fit: the {settings.space!r} space's "
                         "parameters are not per link (use base, full or log-cholesky)")
    return out


def _physical(out: Identification, A_fit: np.ndarray, b_fit: np.ndarray,
              A_held: np.ndarray, A_held_raw: np.ndarray) -> None:
    parent, n = out.parent, out.robot.n
    blocks = link_blocks_of(parent)
    weights = joint_weights(out.wls.sigma)[np.arange(len(b_fit)) % n]
    R = np.linalg.qr(np.column_stack([A_fit * weights[:, None], b_fit * weights]), mode="r")
    theta0 = parent.true_parameters()
    scale = np.abs(theta0) + 1e-6 * max(float(np.max(np.abs(theta0))), 1e-12)
    start = lift(out.wls.theta, out.to_space, theta0, scale)
    kinds = [kind for _, kind, _ in parent.joint_columns]
    fit = physical_fit(R[:, :-1], R[:, -1], start, theta0, blocks, kinds, out.to_space)
    out.physical = fit
    out.physical_theta = out.to_space @ fit.theta_parent
    out.physical_prediction = (A_held @ fit.theta_parent).reshape(-1, n)
    out.physical_held_rms = _rms(out.physical_prediction - out.held_tau)
    out.physical_raw_prediction = (A_held_raw @ fit.theta_parent).reshape(-1, n)
    out.physical_held_raw_rms = _rms(out.physical_raw_prediction - out.held_raw_tau)


def fit_stride(states: DerivedStates) -> int:
    """Every how many samples the fit takes: filtered signals carry nothing above
    the cutoff, so ``rate / (FIT_RATE_FACTOR cutoff)`` (1 for unfiltered logs)."""
    if not states.filtered:
        return 1
    return max(1, int(states.rate / (FIT_RATE_FACTOR * states.cutoff)))


def _rms(x: np.ndarray) -> np.ndarray:
    return np.sqrt(np.mean(np.asarray(x) ** 2, axis=0))


__all__ = ["HOLDOUT", "Identification", "IdentifySettings", "identify", "parent_of",
           "space_for"]
