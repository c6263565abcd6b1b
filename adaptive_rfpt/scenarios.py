"""Scenarios: a complete, serialisable description of one run, and the built-ins.

A :class:`Scenario` names the plant's robot, the controller's model, the
controller and its gains, the parameter space, the trajectory, the
disturbances and the integration settings; :meth:`Scenario.build` turns it
into objects and :meth:`Scenario.run` into a result. The four paper scenarios
of SPEC section 6 are in :data:`BUILTIN_SCENARIOS`, with scenarios for the
ur5 and the panda (:data:`ARM_GAINS` explains their gains).
"""

from __future__ import annotations

import copy
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from .checks import warn_trajectory_limits
from .controllers import CONTROLLERS, make_controller
from .controllers.safeguard import InertiaSafeguard
from .disturbances import LuGreFriction, ViscousCoulombFriction
from .dynamics import CartBeamHamperDynamics, RigidBodyDynamics, make_parameter_space
from .robots import CartBeamHamperParameters, load_robot
from .robots.perturbation import perturbed_from_spec
from .simulation import Plant, simulate
from .simulation.events import event_from_dict
from .simulation.plant import effort_limits
from .simulation.sensors import SensorModel
from .trajectories import SumOfSines, paper_trajectory, robot_excitation_trajectory

#: The mutually exclusive kinds of the controller's model (``Scenario.model``),
#: besides an explicit ``theta``.
MODEL_KINDS = ("parameters", "urdf", "mass_scale", "perturbation")
#: Gains of SPEC section 6 (common to the paper scenarios).
PAPER_GAINS = {"Lambda": 10.0, "alpha": 1.0, "K_D": 100.0, "K_c": -1e7, "B_c": 1.0, "A_c": 1e-8}
#: The paper's approximate model (SPEC section 2).
PAPER_MODEL = {"parameters": {"M": 60.0, "m": 20.0, "theta": 50.0, "L": 2.5, "g": 8.0}}
#: LuGre at the cart (model joint 0, paper axle 3) with the SPEC section 5 values.
PAPER_LUGRE = {"type": "lugre", "joints": ["cart"]}

#: Gains of the arm scenarios (ur5, panda; any fixed-base URDF at δt = 1e-4 s).
#:
#: - ``Lambda = 10 /s``: the error relaxes in ~0.1-0.3 s, slow next to the
#:   1 ms of the RFPT's inner iteration and far below the Nyquist rate.
#: - ``K_D = {"relative": 200}``: ``K_D = 200/s · H^_0(q_home)``, the initial
#:   model's inertia matrix at the trajectory's start, so ``K_D S`` is an
#:   acceleration ``≈ 200/s · S``: with Λ = 10 /s a stiffness 2Λκ = 4000 /s²
#:   (~10 Hz) and damping κ = 200 /s on every joint. An absolute K_D (the
#:   paper's 100) is an acceleration gain ``K_D / H`` of 1e2-1e6 /s on arm
#:   joints whose inertias are 1e-4-5 kg m² (the xarm7's last joint:
#:   1.4e-4), and explicit Euler needs ``δt · eig(H^-1 K_D) < 2``; relative to
#:   H^_0 the eigenvalues stay below 200 · 16 /s on the six example-robot-data
#:   arms along their excitation motions (``δt ·`` that = 0.32).
#: - ``alpha = 1 /s`` (the paper's): larger rates learn faster but drive
#:   H^ towards indefiniteness sooner (the safeguard then works harder).
#: - ``K_c = -1e7, B_c = 1, A_c = 1e-8``: for ``‖h‖ ≪ 1/A_c`` the RFPT step is
#:   ``r_n − r_{n−1} ≈ B_c A_c K_c h + B_c A_c ‖h‖ r_{n−1}``, a fixed-point
#:   iteration with per-cycle gain ``B_c A_c |K_c| = 0.1`` on the response
#:   error (the second term is ~1e-8 ‖h‖ r: negligible). It contracts while
#:   ``0.1 λ < 2`` for the eigenvalues λ of the response's sensitivity
#:   ``H^-1 H^`` (1.5 for a 1.5× model; up to 20× model errors), and it
#:   settles in ~10/λ cycles = ~1 ms at δt = 1e-4 s, 100× faster than Λ. The
#:   product, not the factors, matters and it does not depend on the
#:   robot's units, so the paper's values carry over; ``|K_c|`` must stay
#:   far above the commanded accelerations (rad/s²) so that the fixed point
#:   is the one of the response, not of the sigmoid.
ARM_GAINS = {
    "Lambda": 10.0,
    "alpha": 1.0,
    "K_D": {"relative": 200.0},
    "K_c": -1e7,
    "B_c": 1.0,
    "A_c": 1e-8,
}
#: The safeguard of new scenarios (``Scenario.safeguard``; None: off), see
#: :class:`~adaptive_rfpt.controllers.safeguard.InertiaSafeguard`.
DEFAULT_SAFEGUARD = {"relative": 0.1, "every": 10}
#: LuGre at the ur5's elbow [N m, rad]: the paper's shape with torques of the
#: elbow's size (its gravity torque is ~16 N m) and a bristle stiffness that
#: explicit Euler at δt = 1e-4 s integrates stably (σ0 |v| / G δt < 0.3).
UR5_LUGRE = {
    "type": "lugre",
    "joints": ["elbow_joint"],
    "sigma0": 1e4,
    "sigma1": 100.0,
    "sigma2": 0.4,
    "Fc": 3.0,
    "Fs": 4.5,
    "vs": 0.01,
}
#: Parameter spaces chosen by ``parameter_space = "auto"``.
AUTO_SPACE = {"cart_beam_hamper": "paper"}
#: ... for every other robot.
AUTO_SPACE_DEFAULT = "base"
#: Plant engines of :attr:`Scenario.plant_engine`.
PLANT_ENGINES = ("pinocchio", "closed-form", "mujoco")
#: ``Scenario.initial_state`` that starts the plant on the nominal motion,
#: ``q_0 = qN(0), dq_0 = dqN(0)`` (the default, and what a result written
#: before scenarios had an initial state did).
REFERENCE_START = "reference"
#: The paper's initial state (SPEC section 6): at rest at zero, ``ξ_0 = 0``.
PAPER_INITIAL_STATE = {"q": [0.0, 0.0, 0.0], "dq": [0.0, 0.0, 0.0]}


@dataclass
class Scenario:
    """One run, described by plain data (TOML/JSON-able).

    ``robot``: ``{"name": ...}`` (bundled or example-robot-data name, or URDF
    path) with optional ``parameters`` (cart-beam-hamper ``M, m, theta, L, g``),
    ``gravity`` [m/s^2], ``lock_joints``. ``model``: the controller's model,
    one of ``{"parameters": {...}}`` (cart-beam-hamper values),
    ``{"urdf": path}`` (a second URDF with the plant's joints),
    ``{"mass_scale": f}`` (the plant's URDF with masses and inertias scaled
    by f), ``{"perturbation": {...}}`` (the plant's URDF perturbed: keys
    ``mass_scale, com_shift, com_shift_fraction, sigma, com_sigma, seed`` of
    :func:`~adaptive_rfpt.robots.perturbation.perturbed`), ``{"theta": [...]}``
    (explicit Θ^_0), or ``{}`` (the plant's own model).
    ``gains``: see :data:`PAPER_GAINS`, :data:`ARM_GAINS`; ``K_D`` may be
    ``{"relative": κ}`` for ``κ [1/s] · H^_0(q_0)``.
    ``parameter_space``: a name of ``make_parameter_space`` or ``auto`` (the
    default: ``paper`` for the cart-beam-hamper, ``base`` for other robots;
    resolved on construction). ``trajectory``: ``{"type": "paper"}``,
    ``{"type": "sines", amplitudes, frequencies, phases, offsets}`` or
    ``{"type": "excitation", ...}`` (the robot's default excitation, options of
    :func:`~adaptive_rfpt.trajectories.excitation_trajectory`).
    ``disturbances``: dicts with ``type`` = ``lugre`` or ``viscous-coulomb``
    and ``joints`` (names or indices).
    ``plant_engine``: ``pinocchio``, ``closed-form`` (cart-beam-hamper only)
    or ``mujoco`` (the optional MuJoCo plant on the same URDF).
    ``safeguard``: settings of the inertia safeguard (keys of
    :class:`~adaptive_rfpt.controllers.safeguard.InertiaSafeguard`: ``mu,
    relative, every, halvings, bisections``), on by default
    (:data:`DEFAULT_SAFEGUARD`; ``True``: those settings), ``False`` (or
    None): off (the paper scenarios).
    ``sensor``: ``False`` (the default; or None: the controller sees the true
    state and ``ddq``) or the settings of a
    :class:`~adaptive_rfpt.simulation.sensors.SensorModel` (``True`` or ``{}``:
    an exact sensor that still estimates ``ddq`` by filtered differences);
    its ``faults`` may name joints.
    ``saturation``: clip the torque to the URDF's effort limits (``True``,
    ``False`` or ``"auto"``, the default: on for every robot but the
    bundled ``cart_beam_hamper``, whose limits of 1e6 are placeholders);
    the result's ``tau`` is then the applied torque, the tuning uses it, and
    ``metadata["saturation"]`` counts the saturated cycles per joint.
    ``events``: plant events, ``{"type": "payload", "time", "mass", "com",
    "inertia", "joint"}`` (:class:`~adaptive_rfpt.simulation.events.PayloadChange`).
    ``rfpt_monitor``: the RFPT's convergence monitor (``window``, ``growth``,
    ``fallback``: see :mod:`adaptive_rfpt.controllers.rfpt`); ``{}`` (the
    default) detects and records only, ``False`` switches it off.
    ``initial_state``: the plant's state at t = 0 (the integrated error
    ``ξ_0`` is always 0): ``"reference"`` (the default) starts on the nominal
    motion, ``q_0 = qN(0), dq_0 = dqN(0)``; a table ``{"q": [...], "dq":
    [...]}`` gives it in model order [rad or m, rad/s or m/s], or by joint name
    (``{"q": {"beam": 0.1}}``: the joints not named are 0); ``dq`` left out
    is 0 (at rest). The paper scenarios start at rest at zero
    (:data:`PAPER_INITIAL_STATE`); a ``q`` outside the joint limits warns.
    """

    name: str
    description: str = ""
    robot: dict[str, Any] = field(default_factory=lambda: {"name": "cart_beam_hamper"})
    model: dict[str, Any] = field(default_factory=dict)
    controller: str = "modified-slotine-li-rfpt"
    gains: dict[str, Any] = field(default_factory=lambda: dict(PAPER_GAINS))
    parameter_space: str = "auto"
    trajectory: dict[str, Any] = field(default_factory=lambda: {"type": "paper"})
    disturbances: list[dict[str, Any]] = field(default_factory=list)
    integrator: str = "euler"
    duration: float = 20.0
    dt: float = 1e-4
    log_every: int = 1
    plant_engine: str = "pinocchio"
    safeguard: dict[str, Any] | bool = field(default_factory=lambda: dict(DEFAULT_SAFEGUARD))
    sensor: dict[str, Any] | bool = False
    saturation: bool | str = "auto"
    events: list[dict[str, Any]] = field(default_factory=list)
    rfpt_monitor: dict[str, Any] | bool = field(default_factory=dict)
    initial_state: dict[str, Any] | str = REFERENCE_START

    def __post_init__(self) -> None:
        if self.parameter_space == "auto":
            name = str(self.robot.get("name", ""))
            self.parameter_space = AUTO_SPACE.get(name, AUTO_SPACE_DEFAULT)
        # Off is False (TOML has no null); None is accepted for it.
        if self.safeguard is None:
            self.safeguard = False
        elif self.safeguard is True:
            self.safeguard = dict(DEFAULT_SAFEGUARD)
        if self.sensor is None:
            self.sensor = False
        elif self.sensor is True:
            self.sensor = {}
        if self.rfpt_monitor is None or self.rfpt_monitor is True:
            self.rfpt_monitor = {}
        if self.events is None:
            self.events = []
        if self.initial_state is None:
            self.initial_state = REFERENCE_START

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form (the scenario's settings in a result's metadata)."""
        return copy.deepcopy(asdict(self))

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Scenario:
        """Inverse of :meth:`to_dict`."""
        return cls(**copy.deepcopy(data))

    def replace(self, **changes: Any) -> Scenario:
        """A copy with some fields changed."""
        data = self.to_dict()
        data.update(copy.deepcopy(changes))
        return Scenario.from_dict(data)

    def build(self) -> BuiltScenario:
        """Make the plant, the controller's parameter space and controller, and the trajectory."""
        robot_spec = dict(self.robot)
        name = robot_spec.pop("name")
        robot = load_robot(name, **_robot_options(robot_spec))
        if self.plant_engine == "closed-form":
            params = CartBeamHamperParameters(**self.robot.get("parameters", {}))
            plant_dynamics = CartBeamHamperDynamics(params)
        elif self.plant_engine == "pinocchio":
            plant_dynamics = RigidBodyDynamics(robot)
        elif self.plant_engine == "mujoco":
            from .dynamics.mujoco_dynamics import MuJoCoDynamics

            plant_dynamics = MuJoCoDynamics(robot)
        else:
            raise ValueError(
                f"unknown plant_engine {self.plant_engine!r}: {', '.join(PLANT_ENGINES)}"
            )
        model_dynamics = self._model_dynamics(robot, plant_dynamics)
        # The controller's kinematics: the plant's own, unless the plant is
        # MuJoCo (the space needs a Pinocchio or closed-form model).
        if self.plant_engine == "mujoco" and model_dynamics is plant_dynamics:
            model_dynamics = RigidBodyDynamics(robot)
        space = make_parameter_space(self.parameter_space, model_dynamics)
        if "theta" in self.model:
            theta0 = np.asarray(self.model["theta"], dtype=float)
            if theta0.shape != (space.dim,):
                names = ", ".join(space.names[:5]) + (", ..." if space.dim > 5 else "")
                raise ValueError(
                    f"model.theta has {theta0.size} values, the {self.parameter_space!r} space "
                    f"needs {space.dim} ({names}): give {space.dim} values or leave "
                    "model.theta out (the model's own parameters)"
                )
        else:
            theta0 = space.true_parameters()
        theta_true = space.parameters_of(plant_dynamics)
        trajectory = _trajectory(self.trajectory, plant_dynamics, robot)
        gains = _controller_gains(self.controller, self.gains)
        if isinstance(gains.get("K_D"), dict):
            gains["K_D"] = _relative_gain(gains["K_D"], space, theta0, trajectory(0.0)[0])
        controller = make_controller(self.controller, space, theta0, **gains)
        if self.safeguard is not False and getattr(controller, "tuning", None) is not None:
            controller.safeguard = InertiaSafeguard(**self.safeguard)
        friction = [_disturbance(d, plant_dynamics.joint_names) for d in self.disturbances]
        plant = Plant(plant_dynamics, friction=friction, torque_limit=self._torque_limit(robot))
        sensor = None
        if self.sensor is not False:
            sensor = SensorModel(**_sensor_settings(self.sensor, plant_dynamics.joint_names))
        events = [event_from_dict(e) for e in self.events]
        for event in events:
            event.prepare(plant)  # a payload the plant cannot take fails here
        if getattr(controller, "rfpt", None) is not None:
            if self.rfpt_monitor is False:
                controller.rfpt.monitor(window=None)
            else:
                controller.rfpt.monitor(**self.rfpt_monitor)
        warn_trajectory_limits(trajectory, robot, self.duration)
        q0, dq0 = resolve_initial_state(self.initial_state, robot)
        return BuiltScenario(self, robot, plant, controller, trajectory, theta_true, sensor,
                             events, q0=q0, dq0=dq0)

    def _torque_limit(self, robot):
        """The effort limits the plant saturates at (None: off)."""
        if self.saturation not in (True, False, "auto"):
            raise ValueError(f"saturation must be true, false or 'auto', got {self.saturation!r}")
        if self.saturation is False or (
            self.saturation == "auto" and self.robot.get("name") == "cart_beam_hamper"
        ):
            return None
        return effort_limits(robot)

    def _model_dynamics(self, robot, plant_dynamics):
        model = self.model
        keys = set(model) - {"theta"}
        if len(keys) > 1:
            raise ValueError(f"model takes one of {', '.join(MODEL_KINDS)}; got {sorted(keys)}")
        if "parameters" in model:
            params = CartBeamHamperParameters(**model["parameters"])
            if isinstance(plant_dynamics, CartBeamHamperDynamics):
                return CartBeamHamperDynamics(params)
            return RigidBodyDynamics(load_robot(self.robot["name"], **model["parameters"]))
        if "urdf" in model:
            return RigidBodyDynamics(
                load_robot(
                    model["urdf"],
                    **_robot_options(
                        {k: v for k, v in self.robot.items() if k in ("gravity", "lock_joints")}
                    ),
                )
            )
        if "mass_scale" in model or "perturbation" in model:
            spec = dict(model.get("perturbation", {"mass_scale": model.get("mass_scale")}))
            if isinstance(plant_dynamics, CartBeamHamperDynamics):
                if set(spec) - {"mass_scale"}:
                    raise ValueError(
                        "the closed-form plant takes only mass_scale as a perturbation; "
                        "use plant_engine = 'pinocchio' for the others"
                    )
                p = plant_dynamics.params
                f = float(spec.get("mass_scale", 1.0))
                return CartBeamHamperDynamics(
                    CartBeamHamperParameters(M=p.M * f, m=p.m * f, theta=p.theta * f, L=p.L, g=p.g)
                )
            return RigidBodyDynamics(perturbed_from_spec(robot, spec))
        if keys:
            raise ValueError(f"unknown model kind {sorted(keys)}: {', '.join(MODEL_KINDS)}")
        return plant_dynamics

    def run(self, *, progress=None, fast: bool | None = None, **overrides: Any):
        """Build and simulate; ``overrides`` change ``duration``, ``dt``, ``log_every``, ...
        (``fast``: see :func:`~adaptive_rfpt.simulation.simulate`).

        Raises the simulation's ``DivergenceError`` with the partial result.
        """
        scenario = self.replace(**overrides) if overrides else self
        return scenario.build().run(progress=progress, fast=fast)


def _robot_options(spec: dict[str, Any]) -> dict[str, Any]:
    options = {}
    if "gravity" in spec:
        options["gravity"] = spec["gravity"]
    if "lock_joints" in spec:
        options["lock_joints"] = spec["lock_joints"]
    options.update(spec.get("parameters", {}))
    return options


def _controller_gains(controller: str, gains: dict[str, Any]) -> dict[str, Any]:
    """The subset of ``gains`` that ``controller`` takes (scenarios share one gain table)."""
    import inspect

    if controller not in CONTROLLERS:
        raise ValueError(
            f"unknown controller {controller!r}: choose one of {', '.join(CONTROLLERS)}"
        )
    accepted = set(inspect.signature(CONTROLLERS[controller]).parameters)
    known = set().union(*(inspect.signature(f).parameters for f in CONTROLLERS.values()))
    unknown = sorted(set(gains) - known)
    if unknown:
        raise ValueError(
            f"unknown gains {unknown}: gains are {sorted(known - {'space', 'theta', 'theta0'})}"
        )
    return {k: v for k, v in gains.items() if k in accepted}


def _sensor_settings(settings: dict[str, Any], names: list[str]) -> dict[str, Any]:
    """The sensor table with the joint names of its faults as model indices."""
    settings = copy.deepcopy(settings)
    for fault in settings.get("faults", []):
        if fault.get("joints") is not None:
            fault["joints"] = [_joint_index(j, names) for j in fault["joints"]]
    return settings


def _joint_index(joint, names: list[str]) -> int:
    if isinstance(joint, str):
        if joint not in names:
            raise ValueError(f"unknown joint {joint!r}: joints are {names}")
        return names.index(joint)
    if not 0 <= int(joint) < len(names):
        raise ValueError(
            f"joint index {joint} is out of range: the robot has {len(names)} joints "
            f"(0..{len(names) - 1}: {', '.join(names)})"
        )
    return int(joint)


def _disturbance(spec: dict[str, Any], names: list[str]):
    spec = dict(spec)
    kind = spec.pop("type", None)
    joints = [_joint_index(j, names) for j in spec.pop("joints", [])]
    if kind == "lugre":
        return LuGreFriction(joints, **spec)
    if kind == "viscous-coulomb":
        return ViscousCoulombFriction(joints, **spec)
    raise ValueError(f"unknown disturbance type {kind!r}: lugre or viscous-coulomb")


def resolve_initial_state(spec: dict[str, Any] | str, robot
                          ) -> tuple[np.ndarray | None, np.ndarray | None]:
    """``(q_0, dq_0)`` of a scenario's ``initial_state`` (see :class:`Scenario`), each
    shape (n,) in model order, or ``(None, None)`` for ``"reference"`` (the
    simulation then starts on ``qN(0), dqN(0)``); ``ValueError`` naming the key
    for a wrong length, an unknown joint or a value that is not finite, a
    warning for a ``q_0`` outside the joint limits."""
    if spec == REFERENCE_START:
        return None, None
    if not isinstance(spec, dict):
        raise ValueError(f"initial_state must be {REFERENCE_START!r} or a table with q and dq, "
                         f"got {spec!r}")
    unknown = sorted(set(spec) - {"q", "dq"})
    if unknown:
        raise ValueError(f"initial_state has unknown keys {unknown}: it takes q and dq")
    if "q" not in spec:
        raise ValueError("initial_state needs q (model order, or a table by joint name); "
                         f"use initial_state = {REFERENCE_START!r} to start on the nominal motion")
    names = list(robot.joint_names)
    q0 = _joint_vector(spec["q"], names, "initial_state.q")
    dq0 = _joint_vector(spec.get("dq", [0.0] * len(names)), names, "initial_state.dq")
    warn_initial_limits(q0, robot)
    return q0, dq0


def _joint_vector(value, names: list[str], key: str) -> np.ndarray:
    """One value per joint from an array (model order) or a table by joint name."""
    n = len(names)
    if isinstance(value, dict):
        out = np.zeros(n)
        for name, x in value.items():
            if name not in names:
                raise ValueError(f"{key} names the joint {name!r}, which the robot does not "
                                 f"have: its joints are {', '.join(names)}")
            out[names.index(name)] = _finite(x, f"{key}.{name}")
        return out
    if not isinstance(value, (list, tuple, np.ndarray)):
        raise ValueError(f"{key} must be an array of {n} numbers (model order: "
                         f"{', '.join(names)}) or a table by joint name, got {value!r}")
    if len(value) != n:
        raise ValueError(f"{key} has {len(value)} values but the robot has {n} joints "
                         f"(model order: {', '.join(names)})")
    return np.array([_finite(x, f"{key}[{i}]") for i, x in enumerate(value)], dtype=float)


def _finite(x, key: str) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float, np.floating, np.integer)) or \
            not np.isfinite(x):
        raise ValueError(f"{key} must be a finite number, got {x!r}")
    return float(x)


def warn_initial_limits(q0: np.ndarray, robot) -> list[str]:
    """Warn (:class:`~adaptive_rfpt.checks.TrajectoryLimitWarning`) for the joints whose
    ``q_0`` lies outside their position limits (the plant has no joint stops)."""
    import warnings

    from .checks import LIMIT_TOLERANCE, TrajectoryLimitWarning

    lower = np.asarray(robot.lower_limits, dtype=float)
    upper = np.asarray(robot.upper_limits, dtype=float)
    limited = np.isfinite(lower) & np.isfinite(upper) & (lower < upper)
    messages = []
    for j, name in enumerate(robot.joint_names):
        if limited[j] and not (lower[j] - LIMIT_TOLERANCE <= q0[j] <= upper[j] + LIMIT_TOLERANCE):
            messages.append(f"initial_state.q puts joint {name!r} at {q0[j]:.4g}, outside its "
                            f"limits [{lower[j]:.4g}, {upper[j]:.4g}]; the plant has no joint "
                            "stops, so the run goes on")
    for message in messages:
        warnings.warn(message, TrajectoryLimitWarning, stacklevel=3)
    return messages


def _relative_gain(spec: dict[str, Any], space, theta0: np.ndarray, q0: np.ndarray):
    """``κ H^_0(q0)`` for a gain ``{"relative": κ}`` (κ [1/s]), from the space's
    regressor (its eigenvalues floored at 1e-3 of the largest)."""
    unknown = sorted(set(spec) - {"relative"})
    if unknown or "relative" not in spec:
        raise ValueError(f"a relative gain is {{'relative': κ}}, got {spec!r}")
    kappa = float(spec["relative"])
    if not (np.isfinite(kappa) and kappa > 0.0):
        raise ValueError(f"a relative gain needs κ > 0, got {spec['relative']!r}")
    n = q0.size
    zero = np.zeros(n)
    z0 = space.regressor(q0, zero, zero)
    H = np.column_stack([(space.regressor(q0, zero, e) - z0) @ theta0 for e in np.eye(n)])
    # A model whose H^_0 is not positive definite (e.g. a base-space fit of a
    # plant with rotor armature, which no space can carry: talos_arm) still
    # gets a positive-definite gain: eigenvalues floored at 1e-3 of the largest.
    eig, vec = np.linalg.eigh(0.5 * (H + H.T))
    eig = np.maximum(eig, 1e-3 * max(eig.max(), np.finfo(float).tiny))
    return kappa * (vec * eig) @ vec.T


def _trajectory(spec: dict[str, Any], dynamics, robot=None):
    kind = spec.get("type")
    if kind == "paper":
        return paper_trajectory()
    if kind == "excitation":
        options = {k: v for k, v in spec.items() if k != "type"}
        if "band" in options:
            options["band"] = tuple(options["band"])
        source = robot if robot is not None else getattr(dynamics, "robot", None)
        if source is None:
            raise ValueError("an excitation trajectory needs the robot's limits")
        return robot_excitation_trajectory(source, **options)
    if kind == "sines":
        args = {k: v for k, v in spec.items() if k != "type"}
        traj = SumOfSines(**args)
        if traj.n != dynamics.n:
            raise ValueError(f"the trajectory has {traj.n} joints, the robot {dynamics.n}")
        return traj
    raise ValueError(f"unknown trajectory type {kind!r}: paper, sines or excitation")


@dataclass
class BuiltScenario:
    """The objects of a scenario, ready to simulate."""

    scenario: Scenario
    robot: Any
    plant: Plant
    controller: Any
    trajectory: Any
    theta_true: np.ndarray
    sensor: Any = None
    events: list = field(default_factory=list)
    #: The plant's state at t = 0 (None: on the nominal motion).
    q0: np.ndarray | None = None
    dq0: np.ndarray | None = None

    def run(self, *, progress=None, fast: bool | None = None):
        s = self.scenario
        extra = {} if self.sensor is None else {"sensor": self.sensor}
        if self.events:
            extra["events"] = self.events
        result = simulate(
            self.plant,
            self.controller,
            self.trajectory,
            duration=s.duration,
            dt=s.dt,
            integrator=s.integrator,
            log_every=s.log_every,
            q0=self.q0,
            dq0=self.dq0,
            theta_true=self.theta_true,
            metadata={"scenario": s.to_dict(), "robot": self.robot.spec},
            progress=progress,
            fast=fast,
            **extra,
        )
        safeguard = getattr(self.controller, "safeguard", None)
        if safeguard is not None:
            result.metadata["safeguard"] = safeguard.diagnostics()
        return result


def _paper(name: str, controller: str, description: str, lugre: bool) -> Scenario:
    # The paper as written: no safeguard, from rest (SPEC section 6).
    return Scenario(
        name=name,
        description=description + "; starts at rest, q = dq = 0",
        model=copy.deepcopy(PAPER_MODEL),
        controller=controller,
        parameter_space="paper",
        disturbances=[dict(PAPER_LUGRE)] if lugre else [],
        safeguard=False,
        initial_state=copy.deepcopy(PAPER_INITIAL_STATE),
    )


def _arm(name: str, robot: str, description: str, *, lugre=None, duration=10.0) -> Scenario:
    return Scenario(
        name=name,
        description=description + "; starts on the nominal motion",
        robot={"name": robot},
        model={"mass_scale": 1.5},
        controller="modified-slotine-li-rfpt",
        gains=copy.deepcopy(ARM_GAINS),
        parameter_space="base",
        trajectory={"type": "excitation"},
        disturbances=[] if lugre is None else [copy.deepcopy(lugre)],
        duration=duration,
        log_every=10,
    )


#: The reference scenarios of SPEC section 6.
BUILTIN_SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        _paper(
            "paper-nominal",
            "modified-slotine-li",
            "Paper Fig. 1-2 upper: modified Slotine-Li, no disturbance",
            False,
        ),
        _paper(
            "paper-nominal-rfpt",
            "modified-slotine-li-rfpt",
            "Paper Fig. 1-2 lower: modified Slotine-Li + RFPT, no disturbance",
            False,
        ),
        _paper(
            "paper-lugre",
            "modified-slotine-li",
            "Paper Fig. 3-6 upper: modified Slotine-Li, LuGre friction at the cart",
            True,
        ),
        _paper(
            "paper-lugre-rfpt",
            "modified-slotine-li-rfpt",
            "Paper Fig. 3-7 lower: modified Slotine-Li + RFPT, LuGre friction at the cart",
            True,
        ),
        _arm(
            "ur5",
            "ur5",
            "UR5, modified Slotine-Li + RFPT, model with 1.5x masses and inertias, "
            "base parameters, default excitation",
        ),
        _arm(
            "ur5-lugre",
            "ur5",
            "UR5 as 'ur5' with LuGre friction at the elbow",
            lugre=UR5_LUGRE,
        ),
        _arm(
            "panda",
            "panda",
            "Panda (fingers locked), modified Slotine-Li + RFPT, model with 1.5x masses and "
            "inertias, base parameters, default excitation",
        ),
    )
}


def get_scenario(name: str) -> Scenario:
    """A built-in scenario by name (a copy)."""
    try:
        return BUILTIN_SCENARIOS[name].replace()
    except KeyError:
        raise ValueError(
            f"unknown scenario {name!r}: built-in scenarios are {', '.join(BUILTIN_SCENARIOS)}"
        ) from None


def run_scenario(name: str, *, progress=None, fast: bool | None = None, **overrides: Any):
    """Run a built-in scenario in one call (``fast``: see
    :func:`~adaptive_rfpt.simulation.simulate`).

    Example: ``run_scenario("paper-nominal-rfpt", duration=2.0)``.
    """
    return get_scenario(name).run(progress=progress, fast=fast, **overrides)
