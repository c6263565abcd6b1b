"""A scenario: a complete, serialisable description of one run, checked once.

:class:`Scenario` holds plain data (TOML/JSON-able, what ``to_dict`` returns
and ``replace`` changes); constructing one checks it through
:class:`ScenarioSpec`, the typed tree of :mod:`.specs` that :mod:`.builder`
turns into objects. The keys and what each takes are in ``docs/method.md``
§12-§13 and in the module docstring of :mod:`.toml_io`.
"""

from __future__ import annotations

import copy
import math
import re
from dataclasses import InitVar, asdict, dataclass, field
from typing import Any

from ..controllers.rfpt import DECLARATION as RFPT_DECLARATION
from ..controllers.safeguard import DECLARATION as SAFEGUARD_DECLARATION
from ..simulation.events import MAX_EVENTS, event_cycle
from ..simulation.loop_settings import LOG, LOOP
from ..simulation.plant import SATURATION
from ..simulation.run_length import end_problem, run_cycles, step_problem
from ..simulation.sensors import fault_cycle
from . import specs as s
from . import value_checks as v
from .value_checks import Where, budget_at

#: Parameter spaces chosen by ``parameter_space = "auto"``, by robot name ...
AUTO_SPACE = {"cart_beam_hamper": "paper"}
#: ... and for every other robot.
AUTO_SPACE_DEFAULT = "base"
#: The safeguard of new scenarios (``Scenario.safeguard``; False: off), see
#: :class:`~adaptive_rfpt.controllers.safeguard.InertiaSafeguard`.
DEFAULT_SAFEGUARD = {key: SAFEGUARD_DECLARATION.default(key) for key in ("relative", "every")}
#: Gains of the paper (docs/method.md §13; common to the paper scenarios). The RFPT's
#: are its declaration's defaults (controllers/rfpt.py), which are the paper's.
PAPER_GAINS = {"Lambda": 10.0, "alpha": 1.0, "K_D": 100.0,
               **{k: RFPT_DECLARATION.default(k) for k in s.RFPT_GAINS}}
#: A scenario name: letters, digits and ``._+-``, not starting with a dot
#: (it names the output folder ``runs/NAME``).
NAME_PATTERN = re.compile(r"[A-Za-z0-9_][A-Za-z0-9._+-]{0,99}")


def safe_name(text: str, default: str = "scenario") -> str:
    """``text`` made a valid scenario name (other characters become ``-``)."""
    name = re.sub(r"[^A-Za-z0-9._+-]+", "-", str(text)).lstrip(".-")[:100]
    return name if NAME_PATTERN.fullmatch(name) else default


@dataclass(frozen=True)
class ScenarioSpec:
    """The checked, typed form of a scenario (see :mod:`.specs` for each part)."""

    where: Where
    name: str
    description: str
    robot: s.RobotSpec
    model: s.ModelSpec
    controller: s.ControllerSpec
    parameter_space: s.ParameterSpaceSpec
    trajectory: s.TrajectorySpec
    disturbances: tuple[s.DisturbanceSpec, ...]
    integrator: str
    duration: float
    dt: float
    log_every: int
    plant_engine: str
    safeguard: s.SafeguardSpec
    sensor: s.SensorSpec
    saturation: bool | str
    events: tuple[s.EventSpec, ...]
    rfpt_monitor: s.RfptMonitorSpec
    initial_state: s.InitialStateSpec

    @classmethod
    def parse(cls, data: dict[str, Any], where: Where) -> ScenarioSpec:
        """Check every key of ``data`` (all :class:`Scenario` fields present)."""
        at = where.at
        name = v.string(data["name"], at("name"))
        if not NAME_PATTERN.fullmatch(name):
            raise at("name").error(f"is {name!r}: a name may hold letters, digits and . _ + - "
                                   "(at most 100, not starting with a dot or a dash); it names "
                                   f"the output folder runs/NAME (e.g. {safe_name(name)!r})")
        spec = cls(
            where=where,
            name=name,
            description=v.string(data["description"], at("description"), nonempty=False),
            robot=s.RobotSpec.parse(data["robot"], at("robot")),
            model=s.ModelSpec.parse(data["model"], at("model")),
            controller=s.ControllerSpec.parse(data["controller"], data["gains"], where),
            parameter_space=s.ParameterSpaceSpec.parse(data["parameter_space"],
                                                       at("parameter_space")),
            trajectory=s.TrajectorySpec.parse(data["trajectory"], at("trajectory")),
            disturbances=s.list_of(s.DisturbanceSpec, data["disturbances"], at("disturbances"),
                                   "disturbances"),
            integrator=s.declared(LOOP, "integrator", data["integrator"], at("integrator")),
            duration=s.declared(LOOP, "duration", v.number(
                data["duration"], at("duration"), positive=True, unit=" [s]",
                limit=math.inf), at("duration")),  # the run budget gives the limit
            dt=s.declared_number(LOOP, "dt", data["dt"], at("dt")),
            log_every=s.declared_number(LOG, "log_every", data["log_every"], at("log_every")),
            plant_engine=v.choice(data["plant_engine"], at("plant_engine"), s.PLANT_ENGINES),
            safeguard=s.SafeguardSpec.parse(data["safeguard"], at("safeguard")),
            sensor=s.SensorSpec.parse(data["sensor"], at("sensor")),
            saturation=s.declared(SATURATION, "saturation", data["saturation"],
                                  at("saturation")),
            events=s.list_of(s.EventSpec, data["events"], at("events"), "events",
                             limit=MAX_EVENTS),
            rfpt_monitor=s.RfptMonitorSpec.parse(data["rfpt_monitor"], at("rfpt_monitor")),
            initial_state=s.InitialStateSpec.parse(data["initial_state"], at("initial_state")),
        )
        spec._check_together()
        return spec

    def _check_together(self) -> None:
        """The rules that tie several keys together."""
        at = self.where.at
        problem = step_problem(self.dt, self.duration)
        if problem is not None:
            raise at("dt").error(problem)
        budget = budget_at(self.where, self.duration, self.dt, self.log_every)
        cycles = run_cycles(self.duration, self.dt)
        for i, event in enumerate(self.events):
            problem = end_problem(event_cycle(event, self.dt), event.time, cycles, self.dt)
            if problem is not None:
                raise at("events").at(i).at("time").error(problem)
        for i, fault in enumerate(self.sensor.faults):
            problem = end_problem(fault_cycle(fault.start, self.dt), fault.start, cycles,
                                  self.dt)
            if problem is not None:
                raise at("sensor").at("faults").at(i).at("start").error(problem)
        if self.sensor.delay > budget.cycles:
            raise at("sensor").at("delay").error(
                f"{self.sensor.delay} cycles is longer than the run ({budget.cycles:.0f} "
                "cycles): the controller would never see a measurement")
        if self.plant_engine == "closed-form" and self.robot.name != "cart_beam_hamper":
            raise at("plant_engine").error("'closed-form' is available only for robot.name = "
                                           "'cart_beam_hamper'")

    def to_data(self) -> dict[str, Any]:
        """The plain data (what :meth:`Scenario.to_dict` returns)."""
        return {
            "name": self.name,
            "description": self.description,
            "robot": self.robot.to_data(),
            "model": self.model.to_data(),
            "controller": self.controller.name,
            "gains": self.controller.gains.to_data(),
            "parameter_space": self.parameter_space.to_data(),
            "trajectory": self.trajectory.to_data(),
            "disturbances": [d.to_data() for d in self.disturbances],
            "integrator": self.integrator,
            "duration": self.duration,
            "dt": self.dt,
            "log_every": self.log_every,
            "plant_engine": self.plant_engine,
            "safeguard": self.safeguard.to_data(),
            "sensor": self.sensor.to_data(),
            "saturation": self.saturation,
            "events": [e.to_data() for e in self.events],
            "rfpt_monitor": self.rfpt_monitor.to_data(),
            "initial_state": self.initial_state.to_data(),
        }


@dataclass(frozen=True)
class Scenario:
    """One run, described by plain data (TOML/JSON-able), checked on construction.

    Fields (the keys of a scenario file, see :mod:`.toml_io`): ``name`` (names
    the output folder), ``description``, ``robot`` (``{"name": ...}`` plus
    ``parameters``, ``gravity``, ``lock_joints``), ``model`` (the controller's
    model: one of ``parameters``, ``urdf``, ``mass_scale``, ``perturbation``,
    plus an optional ``theta``; ``{}``: the plant's own), ``controller`` and
    ``gains`` (``K_D`` may be ``{"relative": κ}``: ``κ [1/s] · H^_0``),
    ``parameter_space`` (a name, ``auto``: ``paper`` for the cart-beam-hamper,
    ``base`` otherwise, ``log-cholesky`` for the natural controllers; or a table
    ``{kind = NAME, armature = ..., viscous = [...], coulomb = [...], offset =
    [...], coulomb_scale = ...}`` with per-joint columns, see
    :class:`~.specs.ParameterSpaceSpec`), ``trajectory``,
    ``disturbances``, ``integrator``, ``duration`` and ``dt`` [s], ``log_every``,
    ``plant_engine``, ``safeguard`` (settings or ``False``; ``True``:
    :data:`DEFAULT_SAFEGUARD`), ``sensor`` (settings or
    ``False``), ``saturation`` (``True``, ``False``, ``"auto"``), ``events``,
    ``rfpt_monitor`` (settings or ``False``) and ``initial_state``
    (``"reference"``: on the nominal motion, or ``{"q": ..., "dq": ...}``).
    ``None`` for a switch means off. An invalid value raises
    :class:`~adaptive_rfpt.scenarios.value_checks.ScenarioError` naming its key.
    """

    name: str
    description: str = ""
    robot: dict[str, Any] = field(default_factory=lambda: {"name": "cart_beam_hamper"})
    model: dict[str, Any] = field(default_factory=dict)
    controller: str = "modified-slotine-li-rfpt"
    gains: dict[str, Any] = field(default_factory=lambda: dict(PAPER_GAINS))
    parameter_space: str | dict[str, Any] = "auto"
    trajectory: dict[str, Any] = field(default_factory=lambda: {"type": "paper"})
    disturbances: list[dict[str, Any]] = field(default_factory=list)
    integrator: str = LOOP.default("integrator")
    duration: float = LOOP.default("duration")
    dt: float = LOOP.default("dt")
    log_every: int = LOG.default("log_every")
    plant_engine: str = "pinocchio"
    safeguard: dict[str, Any] | bool = field(default_factory=lambda: dict(DEFAULT_SAFEGUARD))
    sensor: dict[str, Any] | bool = False
    saturation: bool | str = SATURATION.default("saturation")
    events: list[dict[str, Any]] = field(default_factory=list)
    rfpt_monitor: dict[str, Any] | bool = field(default_factory=dict)
    initial_state: dict[str, Any] | str = s.REFERENCE_START
    where: InitVar[Where | None] = None

    def __post_init__(self, where: Where | None) -> None:
        data = _normalised(self._fields())
        if where is None:
            where = Where(f"scenario {data['name']!r}")
        spec = ScenarioSpec.parse(data, where)
        for key, value in spec.to_data().items():
            object.__setattr__(self, key, value)
        object.__setattr__(self, "_spec", spec)

    def _fields(self) -> dict[str, Any]:
        return {key: getattr(self, key) for key in FIELDS}

    @property
    def spec(self) -> ScenarioSpec:
        """The checked, typed form (what :meth:`build` uses)."""
        return self._spec

    @property
    def source(self) -> str:
        """Where the scenario came from (a file, ``command line``, ...), as messages name it."""
        return self._spec.where.source

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form (the scenario's settings in a result's metadata)."""
        return copy.deepcopy(asdict(self))

    @classmethod
    def from_dict(cls, data: dict[str, Any], *, source: str | None = None,
                  base_dir=None) -> Scenario:
        """The scenario of plain data (as :meth:`to_dict` or a TOML file gives it);
        messages name ``source``; relative URDF paths are taken against ``base_dir``."""
        where = Where(source, "", base_dir) if source is not None or base_dir is not None \
            else None
        data = v.table(data, where or Where("scenario"), FIELDS)
        if "name" not in data:
            raise (where or Where("scenario")).at("name").error("is missing")
        return cls(**copy.deepcopy(data), where=where)

    def replace(self, **changes: Any) -> Scenario:
        """A copy with some fields changed (checked again); NumPy arrays and scalars
        are taken as the lists and numbers they hold."""
        data = self.to_dict()
        data.update(copy.deepcopy(_without_numpy(changes)))
        return Scenario.from_dict(data)

    def build(self):
        """Make the plant, the controller's parameter space and controller, and the
        trajectory (:class:`~adaptive_rfpt.scenarios.builder.BuiltScenario`)."""
        from .builder import build

        return build(self)

    def run(self, *, progress=None, **overrides: Any):
        """Build and simulate; ``overrides`` change ``duration``, ``dt``, ``log_every``, ...

        Raises the simulation's ``DivergenceError`` with the partial result.
        """
        scenario = self.replace(**overrides) if overrides else self
        return scenario.build().run(progress=progress)


def _without_numpy(value: Any) -> Any:
    """``value`` with NumPy arrays and scalars (anything with ``tolist``) turned
    into Python lists and numbers, inside dicts, lists and tuples too."""
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):
        return value.tolist()
    if isinstance(value, dict):
        return {key: _without_numpy(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return type(value)(_without_numpy(item) for item in value)
    return value


#: The fields of a scenario, in file order.
FIELDS = tuple(f for f in Scenario.__dataclass_fields__ if f != "where")


def _normalised(data: dict[str, Any]) -> dict[str, Any]:
    """Shorthands resolved: ``parameter_space = "auto"``, ``None``/``True`` switches."""
    data = copy.deepcopy(data)
    space = data["parameter_space"]
    if space == "auto" or (isinstance(space, dict) and space.get("kind") == "auto"):
        robot = data["robot"]
        name = str(robot.get("name", "")) if isinstance(robot, dict) else ""
        kind = AUTO_SPACE.get(name, AUTO_SPACE_DEFAULT)
        if str(data["controller"]).startswith("natural"):  # its only space (method.md §16)
            kind = "log-cholesky"
        data["parameter_space"] = {**space, "kind": kind} if isinstance(space, dict) else kind
    defaults = {"safeguard": (False, dict(DEFAULT_SAFEGUARD)), "sensor": (False, {}),
                "rfpt_monitor": ({}, {})}
    for key, (off, on) in defaults.items():
        if data[key] is None:
            data[key] = off
        elif data[key] is True:
            data[key] = on
    if data["events"] is None:
        data["events"] = []
    if data["initial_state"] is None:
        data["initial_state"] = s.REFERENCE_START
    return data
