"""Scenarios: a complete, serialisable description of one run, and the built-ins.

A :class:`Scenario` names the plant's robot, the controller's model, the
controller and its gains, the parameter space, the trajectory, the
disturbances and the integration settings; :meth:`Scenario.build` turns it
into objects and :meth:`Scenario.run` into a result. The four paper scenarios
of SPEC section 6 are in :data:`BUILTIN_SCENARIOS`.
"""

from __future__ import annotations

import copy
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from .controllers import CONTROLLERS, make_controller
from .disturbances import LuGreFriction, ViscousCoulombFriction
from .dynamics import CartBeamHamperDynamics, RigidBodyDynamics, make_parameter_space
from .robots import CartBeamHamperParameters, load_robot
from .robots.perturbation import perturbed
from .simulation import Plant, simulate
from .trajectories import SumOfSines, paper_trajectory

#: Gains of SPEC section 6 (common to the paper scenarios).
PAPER_GAINS = {"Lambda": 10.0, "alpha": 1.0, "K_D": 100.0, "K_c": -1e7, "B_c": 1.0, "A_c": 1e-8}
#: The paper's approximate model (SPEC section 2).
PAPER_MODEL = {"parameters": {"M": 60.0, "m": 20.0, "theta": 50.0, "L": 2.5, "g": 8.0}}
#: LuGre at the cart (model joint 0, paper axle 3) with the SPEC section 5 values.
PAPER_LUGRE = {"type": "lugre", "joints": ["cart"]}


@dataclass
class Scenario:
    """One run, described by plain data (TOML/JSON-able).

    ``robot``: ``{"name": ...}`` (bundled or example-robot-data name, or URDF
    path) with optional ``parameters`` (cart-beam-hamper ``M, m, theta, L, g``),
    ``gravity`` [m/s^2], ``lock_joints``. ``model``: the controller's model,
    one of ``{"parameters": {...}}`` (cart-beam-hamper values),
    ``{"urdf": path}``, ``{"mass_scale": f}`` (the plant's URDF with masses
    and inertias scaled by f), ``{"theta": [...]}`` (explicit Θ^_0), or ``{}``
    (the plant's own model). ``disturbances``: dicts with ``type`` =
    ``lugre`` or ``viscous-coulomb`` and ``joints`` (names or indices).
    ``plant_engine``: ``pinocchio`` or ``closed-form`` (cart-beam-hamper only).
    """

    name: str
    description: str = ""
    robot: dict[str, Any] = field(default_factory=lambda: {"name": "cart_beam_hamper"})
    model: dict[str, Any] = field(default_factory=dict)
    controller: str = "modified-slotine-li-rfpt"
    gains: dict[str, Any] = field(default_factory=lambda: dict(PAPER_GAINS))
    parameter_space: str = "paper"
    trajectory: dict[str, Any] = field(default_factory=lambda: {"type": "paper"})
    disturbances: list[dict[str, Any]] = field(default_factory=list)
    integrator: str = "euler"
    duration: float = 20.0
    dt: float = 1e-4
    log_every: int = 1
    plant_engine: str = "pinocchio"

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
        else:
            raise ValueError(
                f"unknown plant_engine {self.plant_engine!r}: pinocchio or closed-form"
            )
        model_dynamics = self._model_dynamics(robot, plant_dynamics)
        space = make_parameter_space(self.parameter_space, model_dynamics)
        if "theta" in self.model:
            theta0 = np.asarray(self.model["theta"], dtype=float)
            if theta0.shape != (space.dim,):
                raise ValueError(
                    f"model.theta has {theta0.size} values, the {self.parameter_space!r} space "
                    f"needs {space.dim}"
                )
        else:
            theta0 = space.true_parameters()
        theta_true = space.parameters_of(plant_dynamics)
        controller = make_controller(
            self.controller, space, theta0, **_controller_gains(self.controller, self.gains)
        )
        friction = [_disturbance(d, plant_dynamics.joint_names) for d in self.disturbances]
        plant = Plant(plant_dynamics, friction=friction)
        trajectory = _trajectory(self.trajectory, plant_dynamics)
        return BuiltScenario(self, robot, plant, controller, trajectory, theta_true)

    def _model_dynamics(self, robot, plant_dynamics):
        model = self.model
        keys = set(model) - {"theta"}
        if len(keys) > 1:
            raise ValueError(f"model takes one of parameters, urdf, mass_scale; got {sorted(keys)}")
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
        if "mass_scale" in model:
            if isinstance(plant_dynamics, CartBeamHamperDynamics):
                p = plant_dynamics.params
                f = float(model["mass_scale"])
                return CartBeamHamperDynamics(
                    CartBeamHamperParameters(M=p.M * f, m=p.m * f, theta=p.theta * f, L=p.L, g=p.g)
                )
            return RigidBodyDynamics(perturbed(robot, mass_scale=float(model["mass_scale"])))
        return plant_dynamics

    def run(self, *, progress=None, **overrides: Any):
        """Build and simulate; ``overrides`` change ``duration``, ``dt``, ``log_every``, ...

        Raises the simulation's ``DivergenceError`` with the partial result.
        """
        scenario = self.replace(**overrides) if overrides else self
        return scenario.build().run(progress=progress)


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


def _joint_index(joint, names: list[str]) -> int:
    if isinstance(joint, str):
        if joint not in names:
            raise ValueError(f"unknown joint {joint!r}: joints are {names}")
        return names.index(joint)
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


def _trajectory(spec: dict[str, Any], dynamics):
    kind = spec.get("type")
    if kind == "paper":
        return paper_trajectory()
    if kind == "sines":
        args = {k: v for k, v in spec.items() if k != "type"}
        traj = SumOfSines(**args)
        if traj.n != dynamics.n:
            raise ValueError(f"the trajectory has {traj.n} joints, the robot {dynamics.n}")
        return traj
    raise ValueError(f"unknown trajectory type {kind!r}: paper or sines")


@dataclass
class BuiltScenario:
    """The objects of a scenario, ready to simulate."""

    scenario: Scenario
    robot: Any
    plant: Plant
    controller: Any
    trajectory: Any
    theta_true: np.ndarray

    def run(self, *, progress=None):
        s = self.scenario
        return simulate(
            self.plant,
            self.controller,
            self.trajectory,
            duration=s.duration,
            dt=s.dt,
            integrator=s.integrator,
            log_every=s.log_every,
            theta_true=self.theta_true,
            metadata={"scenario": s.to_dict(), "robot": self.robot.spec},
            progress=progress,
        )


def _paper(name: str, controller: str, description: str, lugre: bool) -> Scenario:
    return Scenario(
        name=name,
        description=description,
        model=copy.deepcopy(PAPER_MODEL),
        controller=controller,
        disturbances=[dict(PAPER_LUGRE)] if lugre else [],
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


def run_scenario(name: str, *, progress=None, **overrides: Any):
    """Run a built-in scenario in one call.

    Example: ``run_scenario("paper-nominal-rfpt", duration=2.0)``.
    """
    return get_scenario(name).run(progress=progress, **overrides)
