"""The typed parts of a scenario: each reads its plain data once, checks it and
names the key of any problem (``my.toml: gains.K_D: must be > 0, got -1``).

Every spec has ``parse(value, where)`` (the plain data as read from TOML or
given in Python) and ``to_data()`` (the plain data back, as given, so a
scenario written out reads back identically). Checks that need the robot
(joint names, the number of joints, the parameter space's size) are made
when the scenario is built (:mod:`.builder`), with the same key paths.
"""

from __future__ import annotations

import copy
import dataclasses
import inspect
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..controllers import CONTROLLERS
from ..controllers.acceleration_estimate import DECLARATION as ESTIMATE_DECLARATION
from ..controllers.adaptive import DECLARATIONS as CONTROLLER_DECLARATIONS
from ..controllers.adaptive import TUNING_DECLARATIONS
from ..controllers.rfpt import DECLARATION as RFPT_DECLARATION
from ..controllers.rfpt import GAIN_SETTINGS as RFPT_GAIN_SETTINGS
from ..controllers.rfpt import MONITOR_SETTINGS
from ..controllers.safeguard import DECLARATION as SAFEGUARD_DECLARATION
from ..declarations import Component
from ..disturbances import LuGreFriction, ViscousCoulombFriction
from ..dynamics import JOINT_COLUMN_KINDS, SPACE_NAMES
from ..robots import BUNDLED
from ..robots.cart_beam_hamper import CartBeamHamperParameters
from ..robots.perturbation import PERTURBATION_KEYS
from ..simulation.events import (
    EVENT_TYPES,
    PAYLOAD,
    PAYLOAD_KEYS,
    payload_problem,
)
from ..simulation.sensors import DECLARATION as SENSOR_DECLARATION
from ..simulation.sensors import FAULT_DECLARATION, FAULT_KEYS, MAX_SEED
from ..trajectories import excitation_trajectory
from . import value_checks as v
from .value_checks import Where

#: The mutually exclusive kinds of the controller's model (``model``), besides ``theta``.
MODEL_KINDS = ("parameters", "urdf", "mass_scale", "perturbation")
#: Plant engines (``plant_engine``).
PLANT_ENGINES = ("pinocchio", "closed-form", "mujoco")
#: Parameter spaces (``parameter_space``; ``auto``: chosen by robot).
PARAMETER_SPACES = (*SPACE_NAMES, "auto")
#: Trajectory types (``trajectory.type``).
TRAJECTORY_TYPES = ("paper", "sines", "excitation", "fourier")
#: ``initial_state`` that starts the plant on the nominal motion.
REFERENCE_START = "reference"
#: cart_beam_hamper physical parameters (``robot.parameters``, ``model.parameters``).
PLANT_PARAMETERS = tuple(f.name for f in dataclasses.fields(CartBeamHamperParameters))
#: Disturbance types -> the friction class whose fields are their keys.
DISTURBANCE_TYPES = {"lugre": LuGreFriction, "viscous-coulomb": ViscousCoulombFriction}
#: Every gain some controller takes (scenarios share one gain table).
GAIN_NAMES = tuple(sorted(
    set().union(*(inspect.signature(f).parameters for f in CONTROLLERS.values()))
    - {"space", "theta", "theta0"}
))
#: The declared setting of each gain (docs/settings.md): its checks and default.
GAIN_SETTINGS = {key: c[key] for c in CONTROLLER_DECLARATIONS for key in c.keys
                 if key in GAIN_NAMES}


def controller_gain_settings(controller: str) -> dict:
    """:data:`GAIN_SETTINGS` as ``controller`` reads them: a key that two tuning laws
    declare (``history``) with the meaning and default of the controller's own law."""
    law = TUNING_DECLARATIONS.get(controller)
    own = {} if law is None else {key: law[key] for key in law.keys if key in GAIN_NAMES}
    return {**GAIN_SETTINGS, **own}

#: Settings of the inertia safeguard (``safeguard``).
SAFEGUARD_KEYS = SAFEGUARD_DECLARATION.keys
#: Settings of the sensor (``sensor``: its own, the acceleration estimate's, its faults).
SENSOR_KEYS = (*SENSOR_DECLARATION.keys, *ESTIMATE_DECLARATION.keys, "faults")
#: Keys of the RFPT monitor.
MONITOR_KEYS = MONITOR_SETTINGS
#: Gains that are settings of the RFPT.
RFPT_GAINS = RFPT_GAIN_SETTINGS
#: Options of ``{"type": "excitation"}`` trajectories.
EXCITATION_KEYS = tuple(
    name for name, p in inspect.signature(excitation_trajectory).parameters.items()
    if p.kind is inspect.Parameter.KEYWORD_ONLY
)


def declared(component: Component, key: str, value: Any, where: Where) -> Any:
    """``value`` of the setting ``key`` of ``component``, checked by its declaration
    (the problem reported at ``where``)."""
    if value is None:  # TOML has no None; a Python scenario leaves the key out
        raise where.error("must not be None: leave the key out for its default")
    problem = component[key].problem(value)
    if problem is not None:
        raise where.error(problem)
    return value


def declared_number(component: Component, key: str, value: Any, where: Where) -> Any:
    """``value`` of the numeric setting ``key`` of ``component``: a number of a
    scenario's magnitude (:func:`.value_checks.number`, :func:`.value_checks.integer`),
    then checked by its declaration."""
    setting = component[key]
    if setting.dtype is np.int64 and setting.choices is None:
        low = -v.INTEGER_LIMIT if setting.low is None else int(setting.low)
        v.integer(value, where, low, None if setting.high is None else int(setting.high))
    elif setting.dtype is np.float64 and not (setting.infinite and value == math.inf):
        v.number(value, where, unit=f" [{setting.unit}]" if setting.unit else "")
    return declared(component, key, value, where)


def _joint_list(value: Any, where: Where) -> list:
    ok = isinstance(value, list) and value and all(
        isinstance(j, str) or (isinstance(j, int) and not isinstance(j, bool) and j >= 0)
        for j in value)
    if not ok:
        raise where.error("must be a non-empty array of joint names or indices (model order), "
                          f"got {v.describe_value(value)}")
    return list(value)


def _switch(value: Any, where: Where, keys: tuple[str, ...], off: str) -> dict | None:
    """A setting that is ``false`` (None: off) or a table of ``keys``."""
    if value is False:
        return None
    if not isinstance(value, dict):
        raise where.error(f"must be {off} or a table of settings ({', '.join(keys)}), got "
                          f"{v.describe_value(value)}")
    return v.table(value, where, keys)


def _urdf_path(value: str, where: Where) -> str:
    """An existing URDF file, resolved against the scenario file's folder."""
    path = Path(value).expanduser()
    if not path.is_absolute():
        path = Path(os.path.abspath(where.folder() / path))
    if not path.is_file():
        raise where.error(f"names the URDF file {value!r}, which was not found (looked for "
                          f"{path})")
    return str(path.resolve())


def _looks_like_path(name: str, where: Where) -> bool:
    return (name.lower().endswith((".urdf", ".xacro")) or "/" in name or os.sep in name
            or name.startswith("~") or (where.folder() / name).is_file())


def _example_robot_data_names() -> list[str] | None:
    try:
        from ..robots.loader import example_robot_data_names

        return example_robot_data_names()
    except Exception:  # noqa: BLE001 - example-robot-data unavailable: load_robot reports it
        return None


# -- the robot and the controller's model --------------------------------------------


@dataclass(frozen=True)
class RobotSpec:
    """The plant's robot: ``name`` (bundled or example-robot-data name, URDF or
    xacro path, or URDF string), optional ``parameters`` (cart_beam_hamper
    ``M, m, theta, L, g``), ``gravity`` [m/s^2], ``lock_joints``,
    ``package_path`` (mesh and ``$(find PKG)`` search folders, relative to the
    scenario file), ``fix_base`` (weld a floating base), ``root_pose``
    (``[x, y, z]`` or ``[x, y, z, roll, pitch, yaw]`` of the welded root) and
    ``urdf_friction`` (the plant applies the URDF's joint damping and friction;
    default false)."""

    name: str
    parameters: dict[str, Any] = field(default_factory=dict)
    gravity: float | None = None
    lock_joints: list[str] | None = None
    package_path: list[str] | None = None
    fix_base: bool = False
    root_pose: list[float] | None = None
    urdf_friction: bool = False

    KEYS = ("name", "parameters", "gravity", "lock_joints", "package_path", "fix_base",
            "root_pose", "urdf_friction")

    @classmethod
    def parse(cls, value: Any, where: Where) -> RobotSpec:
        data = v.table(value, where, cls.KEYS)
        name = cls.parse_name(v.require(data, "name", where, "give a bundled name "
                                        "(cart_beam_hamper), an example-robot-data name or a "
                                        "URDF path"), where.at("name"))
        parameters = {}
        if "parameters" in data:
            parameters = plant_parameters(data["parameters"], where.at("parameters"))
            if name != "cart_beam_hamper":
                raise where.at("parameters").error("apply only to robot.name = "
                                                   "'cart_beam_hamper'")
        gravity = None
        if "gravity" in data:
            gravity = v.number(data["gravity"], where.at("gravity"), unit=" [m/s^2]")
        lock = None
        if "lock_joints" in data:
            lock = _strings(data["lock_joints"], where.at("lock_joints"), "joint names")
        folders = None
        if "package_path" in data:
            folders = _folders(data["package_path"], where.at("package_path"))
        fix_base = _flag(data, "fix_base", where)
        urdf_friction = _flag(data, "urdf_friction", where)
        pose = None
        if "root_pose" in data:
            pose = data["root_pose"]
            if not fix_base:
                raise where.at("root_pose").error("applies only with fix_base = true")
            if (not isinstance(pose, list) or len(pose) not in (3, 6) or not all(
                    isinstance(x, (int, float)) and not isinstance(x, bool)
                    and math.isfinite(x) for x in pose)):
                raise where.at("root_pose").error(
                    "must be [x, y, z] or [x, y, z, roll, pitch, yaw] (finite numbers, m and "
                    f"rad), got {v.describe_value(pose)}")
            pose = [float(x) for x in pose]
        return cls(name, parameters, gravity, lock, folders, fix_base, pose, urdf_friction)

    @staticmethod
    def parse_name(value: Any, where: Where) -> str:
        name = v.string(value, where)
        if name in BUNDLED or name.lstrip().startswith("<"):
            return name
        if _looks_like_path(name, where):
            return _urdf_path(name, where)
        names = _example_robot_data_names()
        if names is not None and name not in names:
            close = v.suggest(name, [*BUNDLED, *names])
            hint = f" (did you mean {close!r}?)" if close else ""
            raise where.error(f"is {name!r}{hint}: not a bundled or example-robot-data robot "
                              "nor a URDF file (list them with: adaptive-rfpt robots)")
        return name

    def load_options(self, *, with_parameters: bool = True) -> dict[str, Any]:
        """Keyword arguments of :func:`~adaptive_rfpt.robots.load_robot` besides the name."""
        options: dict[str, Any] = {}
        if self.gravity is not None:
            options["gravity"] = self.gravity
        if self.lock_joints is not None:
            options["lock_joints"] = list(self.lock_joints)
        if self.package_path is not None:
            options["package_path"] = list(self.package_path)
        if self.fix_base:
            options["fix_base"] = True
        if self.root_pose is not None:
            options["root_pose"] = list(self.root_pose)
        if with_parameters:
            options.update(self.parameters)
        return options

    def to_data(self) -> dict[str, Any]:
        data: dict[str, Any] = {"name": self.name}
        if self.parameters:
            data["parameters"] = dict(self.parameters)
        if self.gravity is not None:
            data["gravity"] = self.gravity
        if self.lock_joints is not None:
            data["lock_joints"] = list(self.lock_joints)
        if self.package_path is not None:
            data["package_path"] = list(self.package_path)
        if self.fix_base:
            data["fix_base"] = True
        if self.root_pose is not None:
            data["root_pose"] = list(self.root_pose)
        if self.urdf_friction:
            data["urdf_friction"] = True
        return data


def _flag(data: dict[str, Any], key: str, where: Where) -> bool:
    value = data.get(key, False)
    if not isinstance(value, bool):
        raise where.at(key).error(f"must be true or false, got {v.describe_value(value)}")
    return value


def _strings(value: Any, where: Where, what: str) -> list[str]:
    if not isinstance(value, list) or not all(isinstance(j, str) for j in value):
        raise where.error(f"must be an array of {what}, got {v.describe_value(value)}")
    return list(value)


def _folders(value: Any, where: Where) -> list[str]:
    """Existing folders (absolute; a relative one is relative to the scenario file)."""
    if isinstance(value, str):
        value = [value]
    folders = []
    for k, text in enumerate(_strings(value, where, "folder paths")):
        path = Path(text).expanduser()
        if not path.is_absolute():
            path = where.folder() / path
        if not path.is_dir():
            raise where.at(k).error(f"names the folder {text!r}, which was not found (looked "
                                    f"for {path})")
        folders.append(str(path.resolve()))
    return folders


def plant_parameters(value: Any, where: Where) -> dict[str, Any]:
    """cart_beam_hamper parameters: positive numbers among ``M, m, theta, L, g``."""
    data = v.table(value, where, PLANT_PARAMETERS)
    return {k: v.number(x, where.at(k), positive=True) for k, x in data.items()}


@dataclass(frozen=True)
class ModelSpec:
    """The controller's model: ``kind`` one of :data:`MODEL_KINDS` with its
    ``value``, or None (the plant's own model); ``theta``: an explicit Θ^_0.
    ``parameters`` is a table of cart_beam_hamper parameters, or the path of
    an identified ``parameters.toml`` (``adaptive-rfpt identify``): its
    estimate starts the controller (a warm start)."""

    kind: str | None = None
    value: Any = None
    theta: list | None = None

    KEYS = (*MODEL_KINDS, "theta")

    @classmethod
    def parse(cls, value: Any, where: Where) -> ModelSpec:
        data = v.table(value, where, cls.KEYS)
        kinds = [k for k in MODEL_KINDS if k in data]
        if len(kinds) > 1:
            raise where.error(f"takes one of {', '.join(MODEL_KINDS)}; got {', '.join(kinds)}")
        theta = v.vector(data["theta"], where.at("theta")) if "theta" in data else None
        if not kinds:
            return cls(theta=theta)
        kind = kinds[0]
        here = where.at(kind)
        item = data[kind]
        if kind == "parameters" and isinstance(item, str):  # an identified estimate
            path = Path(item).expanduser()
            if not path.is_absolute():
                path = Path(os.path.abspath(where.folder() / path))
            if not path.is_file():
                raise here.error(f"names the parameters file {item!r}, which was not found "
                                 f"(looked for {path})")
            if theta is not None:
                raise where.error("takes parameters = FILE or theta, not both")
            item = str(path)
        elif kind == "parameters":
            item = plant_parameters(item, here)
        elif kind == "urdf":
            item = _urdf_path(v.string(item, here), here)
        elif kind == "mass_scale":
            item = v.number(item, here, positive=True)
        else:
            item = perturbation(item, here)
        return cls(kind, item, theta)

    def to_data(self) -> dict[str, Any]:
        data: dict[str, Any] = {}
        if self.kind is not None:
            data[self.kind] = self.value
        if self.theta is not None:
            data["theta"] = list(self.theta)
        return data


def perturbation(value: Any, where: Where) -> dict[str, Any]:
    """Settings of :func:`~adaptive_rfpt.robots.perturbation.perturbed`."""
    data = v.table(value, where, PERTURBATION_KEYS)
    for key, item in data.items():
        here = where.at(key)
        if key == "seed":
            v.integer(item, here, 0, MAX_SEED)
        elif key == "com_shift" and isinstance(item, dict):
            for link, shift in item.items():
                v.vector(shift, here.at(link), length=3)
        elif key == "com_shift":
            v.vector(item, here, length=3)
        elif key == "mass_range":
            low, high = v.vector(item, here, length=2, positive=True)
            if low > high:
                raise here.error(f"must be [low, high] with low <= high, got {item}")
        else:
            v.number(item, here, positive=key == "mass_scale", nonnegative=True)
    return data


# -- the controller ------------------------------------------------------------------


@dataclass(frozen=True)
class GainsSpec:
    """The gain table (shared by every controller; each takes the gains it knows):
    scalars, per-joint vectors, matrices, switches, or ``{relative = κ}`` for
    ``κ [1/s] · H^_0`` (see :mod:`.builder`)."""

    values: dict[str, Any]

    KEYS = GAIN_NAMES

    @classmethod
    def parse(cls, value: Any, where: Where) -> GainsSpec:
        data = v.table(value, where, cls.KEYS)
        for key, item in data.items():
            here = where.at(key)
            setting = GAIN_SETTINGS[key]
            if isinstance(item, dict) and key == "K_D":
                relative = v.table(item, here, ("relative",))
                v.number(v.require(relative, "relative", here, "a gain as a table is "
                                   "{relative = κ} (κ [1/s] times the model's inertia matrix)"),
                         here.at("relative"), positive=True)
            elif isinstance(item, list) and setting.array:
                v.matrix(item, here)
            else:
                if setting.kind == "number":
                    v.number(item, here)  # the scenario's magnitude limit
                problem = setting.problem(item)
                if problem is not None:
                    raise here.error(problem)
        return cls(data)

    def for_controller(self, controller: str) -> dict[str, Any]:
        """The gains ``controller`` takes."""
        accepted = set(inspect.signature(CONTROLLERS[controller]).parameters)
        return {k: x for k, x in self.values.items() if k in accepted}

    def to_data(self) -> dict[str, Any]:
        return dict(self.values)


@dataclass(frozen=True)
class ControllerSpec:
    """A controller of :data:`~adaptive_rfpt.controllers.CONTROLLERS` and its gains."""

    name: str
    gains: GainsSpec

    @classmethod
    def parse(cls, name: Any, gains: Any, where: Where) -> ControllerSpec:
        return cls(v.choice(name, where.at("controller"), CONTROLLERS),
                   GainsSpec.parse(gains, where.at("gains")))


@dataclass(frozen=True)
class ParameterSpaceSpec:
    """The controller's parameter space: ``kind`` (:data:`PARAMETER_SPACES`) and its
    per-joint columns (docs/method.md §15), written as a name or as a table::

        parameter_space = "base"
        parameter_space = { kind = "base", armature = "auto", viscous = ["cart"],
                            coulomb = ["cart"], offset = "none", coulomb_scale = 1e-3 }

    ``armature``, ``viscous``, ``coulomb``, ``offset``: ``"all"``, ``"none"`` or
    an array of joint names (or model indices); ``armature = "auto"`` (the
    default): the joints whose URDF has rotor armature. ``coulomb_scale``
    [rad/s or m/s]: the Coulomb columns' smooth sign ``tanh(dq / scale)``.
    Joint names are checked when the scenario is built.
    """

    kind: str
    columns: dict[str, Any] = field(default_factory=dict)

    KEYS = ("kind", *JOINT_COLUMN_KINDS, "coulomb_scale")

    @classmethod
    def parse(cls, value: Any, where: Where) -> ParameterSpaceSpec:
        if not isinstance(value, dict):
            return cls(v.choice(value, where, PARAMETER_SPACES))
        data = v.table(value, where, cls.KEYS)
        kind = v.required_choice(data, "kind", where, PARAMETER_SPACES)
        columns: dict[str, Any] = {}
        for key in cls.KEYS[1:]:
            if key not in data:
                continue
            here, item = where.at(key), data[key]
            if key == "coulomb_scale":
                v.number(item, here, positive=True, unit=" [rad/s or m/s]")
            else:
                cls._selection(item, here, key)
            columns[key] = copy.deepcopy(item)
        return cls(kind, columns)

    @staticmethod
    def _selection(value: Any, where: Where, kind: str) -> None:
        words = ("auto", "all", "none") if kind == "armature" else ("all", "none")
        if isinstance(value, str):
            if value not in words:  # most likely one joint's name without the brackets
                raise where.error(
                    f"is {value!r}: give {', '.join(repr(w) for w in words)} or an array of "
                    f"joint names or model indices, e.g. {kind} = [{value!r}]")
        elif not isinstance(value, list):
            raise where.error(f"must be {', '.join(repr(w) for w in words)} or an array of "
                              f"joint names, got {v.describe_value(value)}")
        elif value:
            _joint_list(value, where)

    def options(self) -> dict[str, Any]:
        """Keyword arguments of :func:`~adaptive_rfpt.dynamics.make_parameter_space`."""
        return copy.deepcopy(self.columns)

    def to_data(self) -> str | dict[str, Any]:
        return self.kind if not self.columns else {"kind": self.kind, **self.options()}


@dataclass(frozen=True)
class SwitchSpec:
    """A part that is off (``settings`` None, written ``false``) or a table of settings."""

    settings: dict[str, Any] | None

    def to_data(self) -> dict[str, Any] | bool:
        return False if self.settings is None else dict(self.settings)


@dataclass(frozen=True)
class SafeguardSpec(SwitchSpec):
    """The inertia safeguard's settings, or None: off."""

    @classmethod
    def parse(cls, value: Any, where: Where) -> SafeguardSpec:
        data = _switch(value, where, SAFEGUARD_KEYS, "true, false")
        for key, item in (data or {}).items():
            declared_number(SAFEGUARD_DECLARATION, key, item, where.at(key))
        return cls(data)


@dataclass(frozen=True)
class RfptMonitorSpec(SwitchSpec):
    """The RFPT's convergence monitor (``window``, ``growth``, ``fallback``), or off."""

    @classmethod
    def parse(cls, value: Any, where: Where) -> RfptMonitorSpec:
        data = _switch(value, where, MONITOR_KEYS, "false")
        if data is None:
            return cls(None)
        for key, item in data.items():
            declared(RFPT_DECLARATION, key, item, where.at(key))
        return cls(data)


# -- the motion ----------------------------------------------------------------------


@dataclass(frozen=True)
class TrajectorySpec:
    """The nominal motion: ``kind`` ``paper``, ``sines`` (amplitudes, frequencies
    [rad/s], phases [rad]: one row per joint, one shape; offsets: one per joint),
    ``excitation`` (the robot's default excitation, with its options; both
    take ``hold_after`` [s]: still at the pose reached from then on) or
    ``fourier`` (``file``: a trajectory file of ``adaptive-rfpt excite``, resolved
    against the scenario file's folder)."""

    kind: str
    options: dict[str, Any] = field(default_factory=dict)

    SINE_KEYS = ("type", "amplitudes", "frequencies", "phases", "offsets", "hold_after")
    KEYS = tuple(dict.fromkeys((*SINE_KEYS, *EXCITATION_KEYS)))

    @classmethod
    def parse(cls, value: Any, where: Where) -> TrajectorySpec:
        data = v.table(value, where)
        kind = v.required_choice(data, "type", where, TRAJECTORY_TYPES)
        options = {k: x for k, x in data.items() if k != "type"}
        if kind == "paper":
            v.table(data, where, ("type",))
        elif kind == "excitation":
            v.table(data, where, ("type", *EXCITATION_KEYS))
            cls._excitation(options, where)
        elif kind == "fourier":
            v.table(data, where, ("type", "file"))
            here = where.at("file")
            path = Path(v.string(v.require(data, "file", where, "give the file that "
                                           "adaptive-rfpt excite wrote"), here)).expanduser()
            if not path.is_absolute():
                path = Path(os.path.abspath(where.folder() / path))
            if not path.is_file():
                raise here.error(f"names the trajectory file {data['file']!r}, which was not "
                                 f"found (looked for {path})")
            options["file"] = str(path)
        else:
            v.table(data, where, cls.SINE_KEYS)
            cls._sines(options, where)
        return cls(kind, options)

    @staticmethod
    def _sines(options: dict[str, Any], where: Where) -> None:
        for key in ("amplitudes", "frequencies"):
            v.require(options, key, where, "sines need amplitudes and frequencies, one row "
                      "per joint")
        shape = v.shape_of(v.matrix(options["amplitudes"], where.at("amplitudes")))
        for key in ("frequencies", "phases"):
            if key in options:
                other = v.shape_of(v.matrix(options[key], where.at(key)))
                if other != shape:
                    raise where.at(key).error(f"has shape {other}, amplitudes {shape}: give "
                                              "one entry per amplitude (rows: joints)")
        if "offsets" in options:
            v.vector(options["offsets"], where.at("offsets"),
                     length=shape[0] if len(shape) == 2 else 1)
        if "hold_after" in options:
            v.number(options["hold_after"], where.at("hold_after"), nonnegative=True,
                     unit=" [s]")

    @staticmethod
    def _excitation(options: dict[str, Any], where: Where) -> None:
        for key, item in options.items():
            here = where.at(key)
            if key == "sines":
                v.integer(item, here, 1, 1000)
            elif key == "phase_seed":
                v.integer(item, here, 0, MAX_SEED)
            elif key == "band":
                band = v.vector(item, here, length=2, positive=True)
                if not band[0] < band[1]:
                    raise here.error(f"must be [low, high] with low < high [rad/s], got {band}")
            elif key == "home":
                v.vector(item, here)
            elif key == "hold_after":
                v.number(item, here, nonnegative=True, unit=" [s]")
            else:
                v.number(item, here, positive=key == "amplitude", nonnegative=True)

    def to_data(self) -> dict[str, Any]:
        return {"type": self.kind, **self.options}


@dataclass(frozen=True)
class InitialStateSpec:
    """The plant's state at t = 0: on the nominal motion (``q`` None), or ``q``
    and ``dq`` as arrays (model order) or tables by joint name (lengths and
    names are checked against the robot when it is built)."""

    q: list | dict | None = None
    dq: list | dict | None = None

    @classmethod
    def parse(cls, value: Any, where: Where) -> InitialStateSpec:
        if value == REFERENCE_START:
            return cls()
        if not isinstance(value, dict):
            raise where.error(f'must be "{REFERENCE_START}" (start on the nominal motion) or '
                              f"a table with q and dq, got {v.describe_value(value)}")
        data = v.table(value, where, ("q", "dq"))
        v.require(data, "q", where, "the joint positions at t = 0 (model order, or a table by "
                  "joint name)")
        out = {}
        for key, item in data.items():
            here = where.at(key)
            if isinstance(item, dict):
                out[key] = {name: v.number(x, here.at(name)) for name, x in item.items()}
            else:
                out[key] = v.vector(item, here)
        return cls(out["q"], out.get("dq"))

    @property
    def reference(self) -> bool:
        return self.q is None

    def to_data(self) -> dict[str, Any] | str:
        if self.q is None:
            return REFERENCE_START
        data: dict[str, Any] = {"q": self.q}
        if self.dq is not None:
            data["dq"] = self.dq
        return data


# -- the plant -----------------------------------------------------------------------


#: A LuGre entry's ``bristle`` update (docs/method.md §10): exact over the run's
#: step (default), or the paper's explicit Euler step.
BRISTLE_EXACT, BRISTLE_EXPLICIT = "exact", "explicit"
BRISTLE_UPDATES = (BRISTLE_EXACT, BRISTLE_EXPLICIT)


def disturbance_keys(kind: str) -> list[str]:
    """The numeric scenario keys of a friction ``kind`` (its model's fields but
    ``joints`` and the run's ``step``)."""
    return [f.name for f in dataclasses.fields(DISTURBANCE_TYPES[kind])
            if f.name not in ("joints", "step")]


@dataclass(frozen=True)
class DisturbanceSpec:
    """Friction at some joints: ``kind`` of :data:`DISTURBANCE_TYPES`, ``joints``
    (names or model indices) and the friction model's parameters (>= 0)."""

    kind: str
    joints: list
    parameters: dict[str, Any]

    @classmethod
    def parse(cls, value: Any, where: Where) -> DisturbanceSpec:
        data = v.table(value, where)
        kind = v.required_choice(data, "type", where, DISTURBANCE_TYPES)
        names = disturbance_keys(kind)
        choices = ("bristle",) if kind == "lugre" else ()
        v.table(data, where, ("type", "joints", *names, *choices))
        joints = _joint_list(v.require(data, "joints", where, "the joints it acts at (names or "
                                       "model indices)"), where.at("joints"))
        parameters: dict[str, Any] = {k: v.number(data[k], where.at(k), nonnegative=True)
                                      for k in names if k in data}
        if "bristle" in data:
            parameters["bristle"] = v.choice(data["bristle"], where.at("bristle"),
                                             BRISTLE_UPDATES)
        return cls(kind, joints, parameters)

    def to_data(self) -> dict[str, Any]:
        return {"type": self.kind, "joints": list(self.joints), **self.parameters}


@dataclass(frozen=True)
class FaultSpec:
    """One measurement fault: ``kind`` (drop, freeze, nan), ``start`` [s],
    ``cycles`` and optional ``joints``."""

    kind: str
    start: float
    cycles: int = 1
    joints: list | None = None

    @classmethod
    def parse(cls, value: Any, where: Where) -> FaultSpec:
        data = v.table(value, where, FAULT_KEYS)
        for key in FAULT_DECLARATION.required:
            v.require(data, key, where, FAULT_DECLARATION[key].doc)
        kind = declared(FAULT_DECLARATION, "type", data["type"], where.at("type"))
        start = declared_number(FAULT_DECLARATION, "start", data["start"], where.at("start"))
        cycles = declared_number(FAULT_DECLARATION, "cycles",
                                 data.get("cycles", FAULT_DECLARATION.default("cycles")),
                                 where.at("cycles"))
        # joints by name or model index: the names become indices when the scenario is built
        joints = _joint_list(data["joints"], where.at("joints")) if "joints" in data else None
        return cls(kind, start, cycles, joints)

    def to_data(self) -> dict[str, Any]:
        data: dict[str, Any] = {"type": self.kind, "start": self.start, "cycles": self.cycles}
        if self.joints is not None:
            data["joints"] = list(self.joints)
        return data


@dataclass(frozen=True)
class SensorSpec:
    """The sensor model's settings and faults, or None (off: the controller sees the
    true state and ``ddq``)."""

    settings: dict[str, Any] | None
    faults: tuple[FaultSpec, ...] = ()

    @classmethod
    def parse(cls, value: Any, where: Where) -> SensorSpec:
        data = _switch(value, where, SENSOR_KEYS, "true, false")
        if data is None:
            return cls(None)
        settings = {}
        for key, item in data.items():
            if key == "faults":
                continue
            owner = ESTIMATE_DECLARATION if key in ESTIMATE_DECLARATION.keys \
                else SENSOR_DECLARATION
            settings[key] = declared_number(owner, key, item, where.at(key))
        faults: tuple[FaultSpec, ...] = ()
        if "faults" in data:
            items = data["faults"]
            if not isinstance(items, list):
                raise where.at("faults").error("must be an array of tables ([[sensor.faults]]), "
                                               f"got {v.describe_value(items)}")
            faults = tuple(FaultSpec.parse(f, where.at("faults").at(i))
                           for i, f in enumerate(items))
        return cls(settings, faults)

    @property
    def delay(self) -> int:
        return 0 if self.settings is None else int(self.settings.get("delay", 0))

    def to_data(self) -> dict[str, Any] | bool:
        if self.settings is None:
            return False
        data = dict(self.settings)
        if self.faults:
            data["faults"] = [f.to_data() for f in self.faults]
        return data


@dataclass(frozen=True)
class EventSpec:
    """A plant event: a payload of ``mass`` [kg] (negative removes mass) at ``time``
    [s], with optional ``com`` [m], ``inertia`` (3 moments or 3 x 3 [kg m^2]) and
    ``joint`` (default: the end link)."""

    data: dict[str, Any]

    @classmethod
    def parse(cls, value: Any, where: Where) -> EventSpec:
        data = v.table(value, where)
        v.required_choice(data, "type", where, EVENT_TYPES)
        v.table(data, where, ("type", *PAYLOAD_KEYS))
        for key in PAYLOAD.required:
            v.require(data, key, where, PAYLOAD[key].doc)
        for key in PAYLOAD.keys:
            declared_number(PAYLOAD, key, data[key], where.at(key))
        if "com" in data:
            v.vector(data["com"], where.at("com"))
        if "inertia" in data:
            v.matrix(data["inertia"], where.at("inertia"))
        for key in ("com", "inertia", "joint"):  # the payload's own rules
            problem = payload_problem(key, data[key]) if key in data else None
            if problem is not None:
                raise where.at(key).error(problem)
        return cls(data)

    @property
    def time(self) -> float:
        return float(self.data["time"])

    def to_data(self) -> dict[str, Any]:
        return dict(self.data)


def list_of(spec, value: Any, where: Where, table_name: str, limit: int | None = None
            ) -> tuple:
    """An array of tables (at most ``limit``, counted before any is read), each read
    by ``spec.parse``."""
    if not isinstance(value, list):
        raise where.error(f"must be an array of tables ([[{table_name}]]), got "
                          f"{v.describe_value(value)}")
    if limit is not None and len(value) > limit:
        raise where.error(f"has {len(value)} tables; the limit is {limit} {table_name}")
    return tuple(spec.parse(item, where.at(i)) for i, item in enumerate(value))
