"""The controllers of SPEC section 4 as one small object with explicit state.

A controller holds a parameter space (regressors only: it never sees
Pinocchio), its estimate Θ^, the error metric, an optional RFPT deformation
and an optional tuning law. Each cycle: :meth:`RobotController.step` returns
the torque and its diagnostics; :meth:`RobotController.update` takes the
plant's response ``ddq_n`` of that cycle (tuning, RFPT memory, ``ξ += δt e``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .error_metric import ErrorMetric, ErrorSignals
from .gains import diagonal_or_none, gain_matrix, positive_scalar
from .rfpt import RFPTDeformation
from .tuning import GeometricTuning, LyapunovTuning, TuningLaw

#: Torque structures: Slotine-Li ``Y(q, dq, v, a) Θ^ + K_D S`` or computed
#: torque ``Y(q, dq, dq, a) Θ^ = H^ a + C^ dq + g^``.
STRUCTURES = ("slotine-li", "computed-torque")


@dataclass
class ControlOutput:
    """What one cycle computed: ``tau`` the torque, ``a`` the acceleration
    command it used, ``theta`` the estimate it used (before tuning), plus the
    error signals; arrays of shape (n,) except ``theta`` (dim,)."""

    tau: np.ndarray
    a: np.ndarray
    theta: np.ndarray
    signals: ErrorSignals


class RobotController:
    """Slotine-Li / computed-torque controller with optional RFPT and tuning.

    ``space``: a parameter space (``regressor``, ``slotine_li_regressor``,
    ``dim``); ``theta0``: initial estimate Θ^_0; ``Lambda`` [1/s] and
    ``K_D`` [N s/m or N m s/rad]: scalars, per-joint vectors or matrices;
    ``safeguard``: an optional
    :class:`~adaptive_rfpt.controllers.safeguard.InertiaSafeguard` that limits
    every tuning step (None: the tuning law's step as it is).
    """

    def __init__(
        self,
        space,
        theta0,
        *,
        Lambda=10.0,
        K_D=100.0,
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
        self.theta0 = np.array(theta0, dtype=float)
        if self.theta0.shape != (space.dim,):
            raise ValueError(
                f"theta0 has {self.theta0.size} entries but the parameter space has {space.dim} "
                f"({', '.join(space.names[:6])}{', ...' if space.dim > 6 else ''})"
            )
        if not np.all(np.isfinite(self.theta0)):
            raise ValueError("theta0 must be finite")
        self.metric = ErrorMetric(Lambda, n)
        self.structure = structure
        self.K_D = gain_matrix(K_D, n, "K_D") if structure == "slotine-li" else None
        # A diagonal K_D acts as a vector: K_D S == k * S to the last bit, and cheaper.
        self._K_D_diag = diagonal_or_none(self.K_D) if self.K_D is not None else None
        self.rfpt = rfpt
        self.tuning = tuning
        # Optional InertiaSafeguard (controllers/safeguard.py): limits the
        # tuning steps so that H^(q) stays positive definite.
        self.safeguard = safeguard
        self.name = name or _default_name(structure, rfpt, tuning)
        self.dt = np.nan
        self.theta = self.theta0.copy()
        self._last: ControlOutput | None = None

    def reset(self, dt: float, theta0: np.ndarray | None = None) -> None:
        """Start a run with control period ``dt`` [s]: ξ = 0, Θ^ = Θ^_0, RFPT cleared."""
        self.dt = positive_scalar(dt, "dt")
        if theta0 is not None:
            self.theta0 = np.array(theta0, dtype=float)
        self.theta = self.theta0.copy()
        self.metric.reset()
        if self.rfpt is not None:
            self.rfpt.reset()
        if self.tuning is not None:
            self.tuning.reset(self.theta0)
        if self.safeguard is not None:
            self.safeguard.reset(self.space, self.theta0)
        self._last = None

    def step(self, q, dq, qN, dqN, ddqN) -> ControlOutput:
        """Torque of this cycle from the measured state and the nominal motion."""
        sig = self.metric.signals(q, dq, qN, dqN, ddqN)
        if self.rfpt is not None:
            a = self.rfpt.command(sig.ddq_des)
        elif self.structure == "slotine-li":
            a = sig.dv
        else:
            a = sig.ddq_des
        if self.structure == "slotine-li":
            Y = self.space.slotine_li_regressor(q, dq, sig.v, a)
            damping = self.K_D @ sig.S if self._K_D_diag is None else self._K_D_diag * sig.S
            tau = Y @ self.theta + damping
        else:
            Y = self.space.regressor(q, dq, a)
            tau = Y @ self.theta
        out = ControlOutput(tau=tau, a=np.array(a), theta=self.theta.copy(), signals=sig)
        self._last = out
        self._q, self._dq, self._Y = q, dq, Y
        return out

    def update(self, ddq: np.ndarray, tau_applied: np.ndarray | None = None) -> None:
        """Take the plant's response ``ddq_n`` of this cycle (shape (n,)).

        ``tau_applied`` is the torque the plant received (after saturation);
        the tuning uses it when given, else the commanded torque.
        """
        out = self._last
        if out is None:
            raise RuntimeError("update() needs a step() first in the same cycle")
        sig = out.signals
        if self.tuning is not None:
            Z = None
            if self.tuning.needs_response_regressor:
                Z = self.space.regressor(self._q, self._dq, ddq)
            Y = self._Y
            if isinstance(self.tuning, LyapunovTuning) and (
                self.structure != "slotine-li" or self.rfpt is not None
            ):
                Y = self.space.slotine_li_regressor(self._q, self._dq, sig.v, sig.dv)
            tau = out.tau if tau_applied is None else tau_applied
            theta_next = self.theta + self.dt * self.tuning.step(
                self.theta, Y=Y, S=sig.S, Z=Z, tau=tau
            )
            # -- safeguard hook (controllers/safeguard.py) --
            if self.safeguard is not None:
                theta_next = self.safeguard.limit(
                    self.theta, theta_next, q=self._q, dq=self._dq, dt=self.dt
                )
            self.theta = theta_next
        if self.rfpt is not None:
            self.rfpt.observe(ddq)
        self.metric.integrate(sig.e, self.dt)
        self._last = None


def _default_name(structure, rfpt, tuning) -> str:
    if structure == "computed-torque":
        return "rfpt" if rfpt is not None else "computed-torque"
    if isinstance(tuning, LyapunovTuning):
        return "slotine-li"
    if isinstance(tuning, GeometricTuning):
        return "modified-slotine-li-rfpt" if rfpt is not None else "modified-slotine-li"
    return "slotine-li-fixed"


# -- the named controllers of SPEC section 4 ------------------------------------------


def computed_torque(space, theta, *, Lambda=10.0) -> RobotController:
    """``Q = H^ ddq_des + C^ dq + g^`` with a fixed model."""
    return RobotController(space, theta, Lambda=Lambda, structure="computed-torque")


def fixed_model_rfpt(space, theta, *, Lambda=10.0, K_c=-1e7, B_c=1.0, A_c=1e-8) -> RobotController:
    """``Q = H^ r + C^ dq + g^`` with the RFPT-deformed ``r`` and a fixed model."""
    return RobotController(
        space,
        theta,
        Lambda=Lambda,
        structure="computed-torque",
        rfpt=RFPTDeformation(K_c=K_c, B_c=B_c, A_c=A_c),
    )


def slotine_li(space, theta0, *, Lambda=10.0, K_D=100.0, Gamma=1.0) -> RobotController:
    """Classic ASLRC: ``Q = Y(q, dq, v, dv) Θ^ + K_D S``, Lyapunov tuning."""
    return RobotController(space, theta0, Lambda=Lambda, K_D=K_D, tuning=LyapunovTuning(Gamma))


def modified_slotine_li(
    space, theta0, *, Lambda=10.0, K_D=100.0, alpha=1.0, epsilon=1e-6, scaling=False
) -> RobotController:
    """``Q = Y(q, dq, v, dv) Θ^ + K_D S`` with the Gram-Schmidt tuning."""
    return RobotController(
        space,
        theta0,
        Lambda=Lambda,
        K_D=K_D,
        tuning=GeometricTuning(alpha=alpha, epsilon=epsilon, scaling=scaling),
    )


def modified_slotine_li_rfpt(
    space,
    theta0,
    *,
    Lambda=10.0,
    K_D=100.0,
    alpha=1.0,
    epsilon=1e-6,
    scaling=False,
    K_c=-1e7,
    B_c=1.0,
    A_c=1e-8,
) -> RobotController:
    """``Q = Y(q, dq, v, r) Θ^ + K_D S``: Gram-Schmidt tuning and the RFPT command ``r``."""
    return RobotController(
        space,
        theta0,
        Lambda=Lambda,
        K_D=K_D,
        rfpt=RFPTDeformation(K_c=K_c, B_c=B_c, A_c=A_c),
        tuning=GeometricTuning(alpha=alpha, epsilon=epsilon, scaling=scaling),
    )


#: Controller names (CLI and scenario files) -> factory.
CONTROLLERS = {
    "computed-torque": computed_torque,
    "rfpt": fixed_model_rfpt,
    "slotine-li": slotine_li,
    "modified-slotine-li": modified_slotine_li,
    "modified-slotine-li-rfpt": modified_slotine_li_rfpt,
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
