"""The builder: a checked scenario (:class:`~.scenario.ScenarioSpec`) into the
plant, the controller's parameter space and controller, the trajectory, the
sensor and the events, ready to simulate.

What only the robot can tell (joint names and count, the parameter space's
size, whether a payload fits) is checked here and reported with the key path
of the scenario, as the other checks are.
"""

from __future__ import annotations

import contextlib
import copy
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..controllers import CONTROLLERS, CompositeTuning, make_controller
from ..controllers.safeguard import InertiaSafeguard
from ..controllers.tuning import NaturalTuning
from ..disturbances import LuGreFriction, scaled_lugre
from ..dynamics import (
    CartBeamHamperDynamics,
    ParameterSpace,
    RigidBodyDynamics,
    has_physical_blocks,
    joint_column_name,
    make_parameter_space,
)
from ..errors import InputError
from ..robots import CartBeamHamperParameters, load_robot
from ..robots.joint_index import joint_index
from ..robots.perturbation import perturbed_from_spec
from ..simulation import Plant, simulate
from ..simulation.diagnostics import physical_consistency, torque_prediction_error
from ..simulation.events import event_from_dict
from ..simulation.plant import effort_limits
from ..simulation.sensors import SensorModel
from ..simulation.urdf_friction import urdf_joint_friction
from ..trajectories import SumOfSines, paper_trajectory, robot_excitation_trajectory
from ..trajectory_limits import LIMIT_TOLERANCE, TrajectoryLimitWarning, warn_trajectory_limits
from . import specs as s
from .value_checks import ScenarioError, Where, budget_at


class FreeArmatureWarning(UserWarning):
    """A physically consistent space has free armature columns: the links stay
    physical, the armature estimates are not kept non-negative (docs/method.md §16)."""


#: Eigenvalues of H^_0 below this fraction of the largest are "not positive" for a
#: relative gain (they are floored, see :func:`relative_gain`).
RELATIVE_GAIN_ZERO = 1e-9
#: ... and floored to this fraction of the largest.
RELATIVE_GAIN_FLOOR = 1e-3


@contextlib.contextmanager
def reported_at(where: Where):
    """Turn a bad-value error of a lower layer (``ValueError``) into a
    :class:`ScenarioError` at ``where`` (the scenario's source and key)."""
    try:
        yield
    except ScenarioError:
        raise
    except (InputError, ValueError) as exc:
        raise where.error(str(exc)) from None


def controller_gains(controller: str, gains: dict[str, Any]) -> dict[str, Any]:
    """The subset of ``gains`` that ``controller`` takes (scenarios share one gain table)."""
    return s.GainsSpec(dict(gains)).for_controller(controller) if controller in CONTROLLERS \
        else {}


def build(scenario) -> BuiltScenario:
    """The objects of ``scenario`` (a :class:`~.scenario.Scenario`)."""
    spec = scenario.spec
    at = spec.where.at
    with reported_at(at("robot")):
        robot = load_robot(spec.robot.name, **spec.robot.load_options())
    plant_dynamics = _plant_dynamics(spec, robot)
    model_dynamics = _model_dynamics(spec, robot, plant_dynamics)
    # The controller's kinematics: the plant's own, unless the plant is MuJoCo
    # (the space needs a Pinocchio or closed-form model).
    if spec.plant_engine == "mujoco" and model_dynamics is plant_dynamics:
        model_dynamics = RigidBodyDynamics(robot)
    with reported_at(at("parameter_space")):
        space = make_parameter_space(spec.parameter_space.kind, model_dynamics,
                                     **spec.parameter_space.options())
    theta0 = _initial_estimate(spec, space, robot)
    names = list(plant_dynamics.joint_names)
    friction = []
    for i, d in enumerate(spec.disturbances):
        here = at("disturbances").at(i)
        joints = [_joint_index(j, names, here.at("joints")) for j in d.joints]
        with reported_at(here):
            if d.kind == "lugre":
                friction += lugre_models(joints, d.parameters, spec, robot, plant_dynamics)
            else:
                friction.append(s.DISTURBANCE_TYPES[d.kind](joints, **d.parameters))
    # The URDF's joint damping and friction, in the plant if asked for (§10).
    if spec.plant_engine != "closed-form":
        if spec.robot.urdf_friction:
            with reported_at(at("robot")):
                friction += urdf_joint_friction(robot, spec.dt)
        else:
            warn_urdf_friction_ignored(robot)
    # The plant's Θ: its inertias and armature, and its friction's parameters (§15).
    theta_true = space.parameters_of(plant_dynamics, friction_parameters(friction, names))
    budget_at(spec.where, spec.duration, spec.dt, spec.log_every, robot.n, space.dim)
    torque_limit = _torque_limit(spec, robot)
    # With saturation on, the default excitation respects the effort limits (§13).
    trajectory = _trajectory(spec, robot, plant_dynamics.n,
                             None if torque_limit is None else plant_dynamics)
    q0, dq0 = resolve_initial_state(spec.initial_state, robot, at("initial_state"))
    # A relative K_D is taken at the trajectory's start (docs/method.md §13).
    controller = _controller(spec, space, theta0, np.asarray(trajectory(0.0)[0], dtype=float))
    warn_free_armature(space, controller)
    plant = Plant(plant_dynamics, friction=friction, torque_limit=torque_limit)
    sensor = _sensor(spec, names)
    events = []
    for i, event in enumerate(spec.events):
        with reported_at(at("events").at(i)):
            made = event_from_dict(event.to_data())
            made.prepare(plant)  # a payload the plant cannot take fails here
        events.append(made)
    warn_trajectory_limits(trajectory, robot, spec.duration)
    return BuiltScenario(scenario, robot, plant, controller, trajectory, theta_true, sensor,
                         events, q0=q0, dq0=dq0)


class JointFrictionWarning(UserWarning):
    """The robot's URDF gives joint damping or friction that the plant leaves out."""


#: URDF friction left out is worth a warning at a joint where it reaches this fraction
#: of the joint's effort limit (at its velocity limit, 1 rad/s or m/s where none is given).
NOTABLE_FRICTION = 0.01


def warn_urdf_friction_ignored(robot) -> None:
    """Say that the URDF's joint damping and friction are not applied, at the joints
    where they matter: ``damping · v_max + friction`` at least :data:`NOTABLE_FRICTION`
    of the effort limit (any amount where no effort limit is given). A panda's
    0.003 N m s/rad against 87 N m is no warning; talos_arm's 1 N m against 1 N m is."""
    damping, friction = np.asarray(robot.joint_damping), np.asarray(robot.joint_friction)
    speed = np.where(robot.velocity_limits > 0.0, robot.velocity_limits, 1.0)
    effort = np.asarray(robot.effort_limits)
    torque = damping * speed + friction
    given = (torque > 0.0) & ((effort <= 0.0) | (torque >= NOTABLE_FRICTION * effort))
    names = [robot.joint_names[j] for j in np.flatnonzero(given)]
    if not names:
        return
    shown = ", ".join(names[:4]) + (", ..." if len(names) > 4 else "")
    warnings.warn(
        f"{robot.name}'s URDF gives joint damping or friction at {len(names)} joints "
        f"({shown}); the plant leaves them out: set robot.urdf_friction = true (--set "
        "robot.urdf_friction=true) to apply them as viscous and Coulomb friction",
        JointFrictionWarning, stacklevel=3)


def lugre_models(joints: list[int], parameters: dict[str, Any], spec, robot,
                 dynamics) -> list[LuGreFriction]:
    """The plant's LuGre friction of one scenario entry (docs/method.md §10).

    The bristle update is exact over the run's ``dt`` unless the entry says
    ``bristle = "explicit"`` (the paper's scenarios). On the paper's plant the
    values not given are the paper's; on another robot they are scaled to each
    joint (:func:`~adaptive_rfpt.disturbances.scaled_lugre`: its effort limit,
    its ``(H⁻¹)_jj`` at the neutral configuration, ``dt``), one model per joint.
    """
    values = dict(parameters)
    step = 0.0 if values.pop("bristle", s.BRISTLE_EXACT) == s.BRISTLE_EXPLICIT else spec.dt
    if spec.robot.name == "cart_beam_hamper":
        return [LuGreFriction(joints, step=step, **values)]
    mobility = np.diag(np.linalg.inv(np.asarray(dynamics.inertia(robot.neutral()),
                                                dtype=float)))
    effort = np.asarray(robot.effort_limits, dtype=float)
    return [scaled_lugre(j, float(effort[j]), float(mobility[j]), spec.dt, values, step)
            for j in joints]


def friction_parameters(models, joint_names: list[str]) -> dict[str, float]:
    """The friction parameters of the plant's friction models by joint column name
    (docs/method.md §15): viscous-Coulomb ``F_v = b``, ``F_c = Fc`` exactly;
    LuGre its steady-sliding equivalents ``F_v = σ2``, ``F_c = Fc`` (at constant
    speed ``dz = 0``, so ``F = G(v) sign(v) + σ2 v``, which is
    ``Fc sign(v) + σ2 v`` once ``|v| ≫ vs``). Models on one joint add up."""
    values: dict[str, float] = {}
    for model in models:
        if isinstance(model, LuGreFriction):
            viscous, coulomb = model.sigma2, model.Fc
        else:
            viscous, coulomb = model.viscous, model.coulomb
        for j in model.joints:
            for kind, value in (("viscous", viscous), ("coulomb", coulomb)):
                name = joint_column_name(joint_names[j], kind)
                values[name] = values.get(name, 0.0) + float(value)
    return values


def _plant_dynamics(spec, robot):
    if spec.plant_engine == "closed-form":
        return CartBeamHamperDynamics(CartBeamHamperParameters(**spec.robot.parameters))
    if spec.plant_engine == "mujoco":
        from ..dynamics.mujoco_dynamics import MuJoCoDynamics

        with reported_at(spec.where.at("plant_engine")):
            return MuJoCoDynamics(robot)
    return RigidBodyDynamics(robot)


def _model_dynamics(spec, robot, plant_dynamics):
    model = spec.model
    where = spec.where.at("model")
    if model.kind is None:
        return plant_dynamics
    here = where.at(model.kind)
    if model.kind == "parameters" and isinstance(model.value, str):
        return plant_dynamics  # the kinematics; the estimate comes from the file
    if model.kind == "parameters":
        params = CartBeamHamperParameters(**model.value)
        if isinstance(plant_dynamics, CartBeamHamperDynamics):
            return CartBeamHamperDynamics(params)
        with reported_at(here):
            return RigidBodyDynamics(load_robot(spec.robot.name, **model.value))
    if model.kind == "urdf":
        with reported_at(here):
            return RigidBodyDynamics(load_robot(
                model.value, **spec.robot.load_options(with_parameters=False)))
    perturbation = model.value if model.kind == "perturbation" else {"mass_scale": model.value}
    if isinstance(plant_dynamics, CartBeamHamperDynamics):
        if set(perturbation) - {"mass_scale"}:
            raise here.error("the closed-form plant takes only mass_scale as a perturbation; "
                             "use plant_engine = 'pinocchio' for the others")
        p = plant_dynamics.params
        f = float(perturbation.get("mass_scale", 1.0))
        return CartBeamHamperDynamics(
            CartBeamHamperParameters(M=p.M * f, m=p.m * f, theta=p.theta * f, L=p.L, g=p.g))
    with reported_at(here):
        return RigidBodyDynamics(perturbed_from_spec(robot, perturbation))


def _initial_estimate(spec, space, robot) -> np.ndarray:
    if spec.model.kind == "parameters" and isinstance(spec.model.value, str):
        from ..identification.warm_start import initial_estimate

        with reported_at(spec.where.at("model").at("parameters")):
            return initial_estimate(spec.model.value, robot, space)
    theta = spec.model.theta
    if theta is None:
        return space.true_parameters()
    if len(theta) != space.dim:
        names = ", ".join(space.names[:5]) + (", ..." if space.dim > 5 else "")
        raise spec.where.at("model").at("theta").error(
            f"has {len(theta)} values, the {spec.parameter_space.kind!r} space needs "
            f"{space.dim} ({names}): give {space.dim} values or leave model.theta out (the "
            "model's own parameters)")
    return np.asarray(theta, dtype=float)


def _controller(spec, space, theta0, q_start):
    gains = spec.controller.gains.for_controller(spec.controller.name)
    where = spec.where.at("gains")
    if isinstance(gains.get("K_D"), dict):
        gains["K_D"] = relative_gain(gains["K_D"]["relative"], space, theta0, q_start)
    with reported_at(where):
        controller = make_controller(spec.controller.name, space, theta0, **gains)
    # The log-cholesky space and the natural law keep every link physical, so H^ ≻ 0
    # by itself: no safeguard for them (docs/method.md §16). The composite law's
    # least-squares step is no gradient step: a backtracked step leaves Θ^ off what P
    # has learnt and the next steps undo it with P's large gains (docs/method.md §18).
    if spec.safeguard.settings is not None and getattr(controller, "tuning", None) is not None \
            and not physical_adaptation(space, controller) \
            and not isinstance(controller.tuning, CompositeTuning):
        with reported_at(spec.where.at("safeguard")):
            controller.safeguard = InertiaSafeguard(**spec.safeguard.settings)
    if getattr(controller, "rfpt", None) is not None:
        with reported_at(spec.where.at("rfpt_monitor")):
            monitor = spec.rfpt_monitor.settings
            controller.rfpt = controller.rfpt.with_monitor(
                **(monitor if monitor is not None else {"window": None}))
    return controller


def physical_adaptation(space: ParameterSpace, controller: object) -> bool:
    """Whether the controller's tuning keeps every link physical (the log-cholesky
    space, or the natural law): the inertia safeguard is not added for it."""
    return has_physical_blocks(space) or isinstance(
        getattr(controller, "tuning", None), NaturalTuning)


def warn_free_armature(space: ParameterSpace, controller: object) -> list[str]:
    """Warn (:class:`FreeArmatureWarning`, once) when a tuned controller runs in a
    physically consistent space with armature columns: they are free columns, so
    an armature estimate may go negative and ``H^(q)`` lose definiteness although
    every link stays physical. Returns the armature columns' names."""
    if not has_physical_blocks(space) or getattr(controller, "tuning", None) is None:
        return []
    names = list(space.dynamics.joint_names)
    armature = [joint_column_name(names[j], kind) for j, kind, _ in space.joint_columns
                if kind == "armature"]
    if armature:
        warnings.warn(
            f"the {len(armature)} armature columns ({', '.join(armature[:3])}"
            f"{', ...' if len(armature) > 3 else ''}) of the physically consistent space are "
            "free columns: every link's estimate stays a physical body, but an armature "
            "estimate may go negative (see metadata['physical_consistency']['min_eig_H_hat']); "
            "leave armature out of parameter_space (armature = 'none') to keep H^ > 0 by "
            "construction", FreeArmatureWarning, stacklevel=3)
    return armature


def _torque_limit(spec, robot):
    """The effort limits the plant saturates at (None: off)."""
    if spec.saturation is False or (
            spec.saturation == "auto" and spec.robot.name == "cart_beam_hamper"):
        return None
    return effort_limits(robot)


def _sensor(spec, names: list[str]):
    if spec.sensor.settings is None:
        return None
    where = spec.where.at("sensor")
    faults = []
    for i, fault in enumerate(spec.sensor.faults):
        data = fault.to_data()
        if fault.joints is not None:
            here = where.at("faults").at(i).at("joints")
            data["joints"] = [_joint_index(j, names, here) for j in fault.joints]
        faults.append(data)
    with reported_at(where):
        return SensorModel(**spec.sensor.settings, faults=faults)


def _joint_index(joint, names: list[str], where: Where) -> int:
    with reported_at(where):
        return joint_index(joint, names)


def _trajectory(spec, robot, n: int, dynamics=None):
    trajectory = spec.trajectory
    where = spec.where.at("trajectory")
    if trajectory.kind == "paper":
        if n != 3:
            raise where.error(f"the paper's trajectory moves 3 joints, the robot has {n}: use "
                              "type = 'excitation' or 'sines'")
        return paper_trajectory()
    options = copy.deepcopy(trajectory.options)
    if trajectory.kind == "fourier":
        from ..identification.excitation import read_excitation

        with reported_at(where.at("file")):
            return read_excitation(options["file"], robot.joint_names)
    if trajectory.kind == "excitation":
        if "band" in options:
            options["band"] = tuple(options["band"])
        with reported_at(where):
            return robot_excitation_trajectory(robot, dynamics, **options)
    with reported_at(where):
        sines = SumOfSines(**options)
    if sines.n != n:
        raise where.at("amplitudes").error(f"has {sines.n} rows (joints), the robot has {n} "
                                           f"joints: give one row per joint")
    return sines


def resolve_initial_state(spec: s.InitialStateSpec, robot, where: Where | None = None
                          ) -> tuple[np.ndarray | None, np.ndarray | None]:
    """``(q_0, dq_0)`` of an initial state, each shape (n,) in model order, or
    ``(None, None)`` on the nominal motion (the simulation then starts on
    ``qN(0), dqN(0)``); a wrong length or an unknown joint names its key, a
    ``q_0`` outside the joint limits warns."""
    if not isinstance(spec, s.InitialStateSpec):
        spec = s.InitialStateSpec.parse(spec, where or Where("initial_state"))
    where = where or Where("", "initial_state")
    if spec.reference:
        return None, None
    names = list(robot.joint_names)
    q0 = _joint_vector(spec.q, names, where.at("q"))
    dq0 = _joint_vector(spec.dq if spec.dq is not None else [0.0] * len(names), names,
                        where.at("dq"))
    warn_initial_limits(q0, robot)
    return q0, dq0


def _joint_vector(value, names: list[str], where: Where) -> np.ndarray:
    """One value per joint from an array (model order) or a table by joint name."""
    n = len(names)
    if isinstance(value, dict):
        out = np.zeros(n)
        for name, x in value.items():
            if name not in names:
                raise where.error(f"names the joint {name!r}, which the robot does not have: "
                                  f"its joints are {', '.join(names)}")
            out[names.index(name)] = float(x)
        return out
    if len(value) != n:
        raise where.error(f"has {len(value)} values but the robot has {n} joints (model "
                          f"order: {', '.join(names)})")
    return np.array(value, dtype=float)


def warn_initial_limits(q0: np.ndarray, robot) -> list[str]:
    """Warn (:class:`~adaptive_rfpt.trajectory_limits.TrajectoryLimitWarning`) for the joints whose
    ``q_0`` lies outside their position limits (the plant has no joint stops)."""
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


def relative_gain(kappa: float, space, theta0: np.ndarray, q0: np.ndarray) -> np.ndarray:
    """``κ H^_0(q0)`` [N m s or N s] for a gain ``{"relative": κ}`` (κ [1/s]), with
    ``H^_0`` from the space's regressor at the estimate ``theta0``.

    A model whose ``H^_0`` is not positive definite (e.g. a base-space fit of a
    plant with rotor armature, which no space carries) still gets a positive
    definite gain: eigenvalues below :data:`RELATIVE_GAIN_ZERO` of the largest
    are raised to :data:`RELATIVE_GAIN_FLOOR` of it. A positive definite but
    badly conditioned ``H^_0`` (tiny finger links next to an arm) is kept as
    it is, so ``K_D / H`` stays ``κ`` on every joint.
    """
    n = q0.size
    zero = np.zeros(n)
    z0 = space.regressor(q0, zero, zero)
    H = np.column_stack([(space.regressor(q0, zero, e) - z0) @ theta0 for e in np.eye(n)])
    eig, vec = np.linalg.eigh(0.5 * (H + H.T))
    largest = max(float(eig.max()), np.finfo(float).tiny)
    eig = np.where(eig > RELATIVE_GAIN_ZERO * largest, eig, RELATIVE_GAIN_FLOOR * largest)
    return float(kappa) * (vec * eig) @ vec.T


@dataclass
class BuiltScenario:
    """The objects of a scenario, ready to simulate."""

    scenario: Any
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

    def run(self, *, progress=None):
        s_ = self.scenario
        extra: dict[str, Any] = {} if self.sensor is None else {"sensor": self.sensor}
        if self.events:
            extra["events"] = self.events
        result = simulate(
            self.plant,
            self.controller,
            self.trajectory,
            duration=s_.duration,
            dt=s_.dt,
            integrator=s_.integrator,
            log_every=s_.log_every,
            q0=self.q0,
            dq0=self.dq0,
            theta_true=self.theta_true,
            metadata={"scenario": s_.to_dict(), "robot": self.robot.spec},
            progress=progress,
            **extra,
        )
        safeguard = getattr(self.controller, "safeguard", None)
        if safeguard is not None:
            result.metadata["safeguard"] = safeguard.diagnostics()
        tuning = getattr(self.controller, "tuning", None)
        key = getattr(tuning, "summary_key", None)
        if key is not None:  # the composite law's gain and memory (§18), the geometric
            result.metadata[key] = tuning.summary()  # law's memory (§8)
        # λ_min of H^ and of each link's J^ at up to 200 logged rows (docs/method.md §16).
        result.metadata["physical_consistency"] = physical_consistency(
            result, self.controller.space, self.controller)
        # What Θ^ predicts on 200 seeded random states, at 41 logged rows.
        prediction = torque_prediction_error(result, self.controller.space)
        if prediction is not None:
            result.metadata["torque_prediction"] = prediction
        return result
