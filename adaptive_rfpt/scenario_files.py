"""Scenario files: a :class:`~adaptive_rfpt.scenarios.Scenario` as TOML, validated.

A scenario file maps 1:1 onto the fields of :class:`Scenario`::

    name = "my-run"                       # default: the file's name without .toml
    description = "UR5 with a 50 % heavier model"
    controller = "modified-slotine-li-rfpt"
    parameter_space = "base"              # full, split-gravity, base, base-split-gravity,
                                          # paper, auto (paper for cart_beam_hamper, else base)
    integrator = "euler"                  # euler, semi-implicit-euler, rk4
    duration = 5.0                        # [s]
    dt = 1e-4                             # [s]
    log_every = 10                        # one logged row every N control cycles
    plant_engine = "pinocchio"            # or closed-form (cart_beam_hamper), mujoco
    sensor = false                        # or a [sensor] table (q_noise, delay, faults ...)
    saturation = "auto"                   # torque limits of the URDF: true, false, auto
                                          # (on except for cart_beam_hamper)
    rfpt_monitor = { fallback = "none" }  # or false; window, growth, fallback none/reset/off
    initial_state = "reference"           # start on the nominal motion, or a table:
                                          # [initial_state] q = [...], dq = [...]

    [robot]
    name = "ur5"                          # bundled name, example-robot-data name or URDF path
    gravity = 9.81                        # optional [m/s^2]; also parameters, lock_joints

    [model]                               # the controller's model; empty: the plant's own
    mass_scale = 1.5                      # or urdf = "wrong.urdf", [model.parameters] (the
                                          # cart_beam_hamper's M, m, theta, L, g),
                                          # [model.perturbation], theta = [...]
    [gains]
    Lambda = 10.0                         # every gain any controller takes
    K_D = 100.0                           # or [gains.K_D] relative = 10.0 (times H^_0)

    [trajectory]
    type = "excitation"                   # or "paper", or "sines" with amplitudes,
                                          # frequencies, phases, offsets (one row per joint)
    [safeguard]                           # or safeguard = false
    relative = 0.1

    [[disturbances]]                      # any number of these
    type = "lugre"                        # or "viscous-coulomb"
    joints = ["elbow_joint"]              # names or model indices
    Fc = 3.0

    [[events]]                            # plant events, any number
    type = "payload"                      # the end link gains a payload at `time`
    time = 2.0                            # [s]
    mass = 2.0                            # [kg]; optional com [m], inertia, joint

Relative URDF paths (``robot.name``, ``model.urdf``) are resolved against the
folder of the TOML file. :func:`load_scenario` validates everything it can
without building the robot and raises :class:`ScenarioFileError` with a message
that names the file and the key. :func:`scenario_to_toml` writes any scenario,
and reading it back gives the identical scenario (floats are written with
``repr``, which round-trips exactly).

A ``[sensor]`` table takes measurement faults as ``[[sensor.faults]]`` tables
with ``type`` (``drop``, ``freeze`` or ``nan``), ``start`` [s], ``cycles``
and optional ``joints`` (names or model indices; default all), e.g.
``faults = [{type = "nan", start = 1.0, cycles = 20, joints = ["elbow_joint"]}]``.

TOML has no writer in the standard library; :func:`dumps_toml` is a small
emitter for plain data (tables, arrays of tables, arrays, strings, booleans,
integers and floats).
"""

from __future__ import annotations

import dataclasses
import difflib
import inspect
import math
import os
import re
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

from . import scenarios as _scenarios
from .controllers import CONTROLLERS
from .controllers.rfpt import FALLBACKS
from .controllers.safeguard import InertiaSafeguard
from .disturbances import LuGreFriction, ViscousCoulombFriction
from .dynamics import SPACE_NAMES
from .errors import InputError
from .robots import BUNDLED
from .robots.cart_beam_hamper import CartBeamHamperParameters
from .robots.perturbation import PERTURBATION_KEYS
from .scenarios import MODEL_KINDS, Scenario
from .simulation import INTEGRATORS
from .simulation.events import EVENT_TYPES
from .simulation.sensors import FAULT_KEYS, FAULT_TYPES, SensorModel
from .trajectories import excitation_trajectory

__all__ = [
    "DISTURBANCE_TYPES",
    "GAIN_NAMES",
    "PLANT_ENGINES",
    "TRAJECTORY_TYPES",
    "ScenarioFileError",
    "dumps_toml",
    "load_scenario",
    "loads_scenario",
    "save_scenario",
    "scenario_from_dict",
    "scenario_to_toml",
]

#: Plant engines of :attr:`Scenario.plant_engine`.
PLANT_ENGINES = tuple(getattr(_scenarios, "PLANT_ENGINES", ("pinocchio", "closed-form")))
#: Parameter spaces of :attr:`Scenario.parameter_space` (``auto``: by robot).
PARAMETER_SPACES = (*SPACE_NAMES, "auto")
#: Trajectory types of :attr:`Scenario.trajectory`.
TRAJECTORY_TYPES = ("paper", "sines", "excitation")
#: Options of ``{"type": "excitation"}`` trajectories.
_EXCITATION_KEYS = tuple(
    name for name, p in inspect.signature(excitation_trajectory).parameters.items()
    if p.kind is inspect.Parameter.KEYWORD_ONLY
)
#: Settings of :attr:`Scenario.safeguard` and :attr:`Scenario.sensor` tables.
_SAFEGUARD_KEYS = tuple(inspect.signature(InertiaSafeguard).parameters)
_SENSOR_KEYS = tuple(f.name for f in dataclasses.fields(SensorModel) if not f.name.startswith("_"))
#: Keys of a payload event and of the RFPT monitor table.
_PAYLOAD_KEYS = ("type", "time", "mass", "com", "inertia", "joint")
_MONITOR_KEYS = ("window", "growth", "fallback")
#: Disturbance types -> the friction class whose fields are their keys.
DISTURBANCE_TYPES = {"lugre": LuGreFriction, "viscous-coulomb": ViscousCoulombFriction}
#: Every gain some controller takes (scenarios share one gain table).
GAIN_NAMES = tuple(sorted(
    set().union(*(inspect.signature(f).parameters for f in CONTROLLERS.values()))
    - {"space", "theta", "theta0"}
))
#: Gains that must be positive when given as a scalar.
_POSITIVE_GAINS = {"Lambda", "K_D", "alpha", "Gamma"}
#: Gains that are switches.
_BOOLEAN_GAINS = {"scaling"}
#: cart_beam_hamper physical parameters (``robot.parameters``, ``model.parameters``).
_PLANT_PARAMETERS = tuple(f.name for f in dataclasses.fields(CartBeamHamperParameters))


class ScenarioFileError(InputError):
    """A scenario file (or scenario data) is invalid; the message names the file and key."""


# -- reading ------------------------------------------------------------------------


def load_scenario(path: str | os.PathLike) -> Scenario:
    """Read and validate a scenario TOML file.

    Relative URDF paths in it are resolved against the file's folder.
    """
    path = Path(path)
    text = read_toml_text(path, "scenario", ScenarioFileError)
    return loads_scenario(text, source=str(path), base_dir=path.parent, default_name=path.stem)


def read_toml_text(path: Path, what: str, error: type[Exception]) -> str:
    """The UTF-8 text of a TOML file; ``error`` (naming ``what`` file) when it
    is missing or unreadable."""
    if not path.is_file():
        raise error(f"{what} file not found: {path}")
    try:
        return path.read_bytes().decode("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise error(f"cannot read {what} file {path}: {exc}") from None


def parse_toml(text: str, source: str, error: type[Exception]) -> dict[str, Any]:
    """Parsed TOML; ``error`` naming ``source`` on a syntax error."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{source}: invalid TOML: {exc}") from None


def loads_scenario(
    text: str,
    *,
    source: str = "<string>",
    base_dir: str | os.PathLike | None = None,
    default_name: str = "scenario",
) -> Scenario:
    """Parse and validate scenario TOML text (``source`` names it in messages)."""
    data = parse_toml(text, source, ScenarioFileError)
    return scenario_from_dict(data, source=source, base_dir=base_dir, default_name=default_name)


def scenario_from_dict(
    data: Mapping[str, Any],
    *,
    source: str = "scenario",
    base_dir: str | os.PathLike | None = None,
    default_name: str = "scenario",
) -> Scenario:
    """Validate plain scenario data (as read from TOML) and make the :class:`Scenario`.

    Raises :class:`ScenarioFileError` naming ``source`` and the offending key.
    URDF paths are resolved against ``base_dir`` (default: the working directory).
    """
    v = _Validator(source, Path(base_dir) if base_dir is not None else Path.cwd())
    return v.scenario(data, default_name)


class TomlReader:
    """Checks of plain TOML data whose errors (``error``) name ``source`` and
    the offending key; relative paths are taken against ``base_dir``."""

    error: type[Exception] = ScenarioFileError

    def __init__(self, source: str, base_dir: Path):
        self.source = source
        self.base_dir = base_dir

    # -- messages --
    def fail(self, key: str, message: str) -> Exception:
        where = f"{self.source}: " if self.source else ""
        return self.error(f"{where}'{key}' {message}" if key else f"{where}{message}")

    def unknown_keys(self, table: Mapping[str, Any], allowed, prefix: str) -> None:
        allowed = list(allowed)
        for key in table:
            if key not in allowed:
                full = f"{prefix}{key}"
                close = _suggest(str(key), allowed)
                hint = (f" (did you mean '{prefix}{close}'?)" if close
                        else f"; the keys{' of ' + prefix[:-1] if prefix else ''} are "
                             f"{', '.join(allowed)}")
                raise self.fail("", f"unknown key '{full}'{hint}")

    # -- value checks --
    def table(self, value, key: str) -> dict[str, Any]:
        if not isinstance(value, Mapping):
            raise self.fail(key, f"must be a table, got {describe_value(value)}")
        return dict(value)

    def integer(self, value, key: str, minimum: int) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(key, f"must be a whole number >= {minimum}, "
                                 f"got {describe_value(value)}")
        if value < minimum:
            raise self.fail(key, f"must be >= {minimum}, got {value}")
        return value


class _Validator(TomlReader):
    """The scenario's keys and values (see :func:`scenario_from_dict`)."""

    def string(self, value, key: str) -> str:
        if not isinstance(value, str):
            raise self.fail(key, f"must be a string, got {describe_value(value)}")
        return value

    def number(self, value, key: str, *, positive=False, nonnegative=False, unit="") -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(key, f"must be a number{unit}, got {describe_value(value)}")
        x = float(value)
        if not math.isfinite(x):
            raise self.fail(key, f"must be finite, got {value!r}")
        if positive and x <= 0.0:
            raise self.fail(key, f"must be > 0{unit}, got {value!r}")
        if nonnegative and x < 0.0:
            raise self.fail(key, f"must be >= 0{unit}, got {value!r}")
        return x

    def numbers(self, value, key: str, *, depth: int = 1) -> list:
        """An array (or array of arrays with depth 2) of finite numbers; numbers stay as given."""
        if not isinstance(value, list):
            raise self.fail(key, f"must be an array of numbers, got {describe_value(value)}")
        out = []
        for i, item in enumerate(value):
            if isinstance(item, list) and depth > 1:
                out.append(self.numbers(item, f"{key}[{i}]", depth=depth - 1))
            else:
                self.number(item, f"{key}[{i}]")
                out.append(item)
        return out

    def choice(self, value, key: str, choices) -> str:
        value = self.string(value, key)
        if value not in choices:
            close = _suggest(value, list(choices))
            hint = f" (did you mean {close!r}?)" if close else ""
            raise self.fail(key, f"is {value!r}{hint}: choose one of {', '.join(choices)}")
        return value

    def path(self, value: str, key: str) -> str:
        p = Path(value).expanduser()
        if not p.is_absolute():
            p = Path(os.path.abspath(self.base_dir / p))
        if not p.is_file():
            raise self.fail(key, f"names the URDF file {value!r}, which was not found "
                                 f"(looked for {p})")
        return str(p.resolve())

    # -- sections --
    def scenario(self, data, default_name: str) -> Scenario:
        data = self.table(data, "")
        fields = [f.name for f in dataclasses.fields(Scenario)]
        self.unknown_keys(data, fields, "")
        out: dict[str, Any] = {}
        out["name"] = self.string(data.get("name", default_name), "name")
        if not out["name"].strip():
            raise self.fail("name", "must not be empty")
        checks = {
            "description": lambda v: self.string(v, "description"),
            "robot": self.robot,
            "model": self.model,
            "controller": lambda v: self.choice(v, "controller", list(CONTROLLERS)),
            "gains": self.gains,
            "parameter_space": lambda v: self.choice(v, "parameter_space", PARAMETER_SPACES),
            "trajectory": self.trajectory,
            "disturbances": self.disturbances,
            "integrator": lambda v: self.choice(v, "integrator", list(INTEGRATORS)),
            "duration": lambda v: self.number(v, "duration", positive=True, unit=" [s]"),
            "dt": lambda v: self.number(v, "dt", positive=True, unit=" [s]"),
            "log_every": self.log_every,
            "plant_engine": lambda v: self.choice(v, "plant_engine", PLANT_ENGINES),
            "safeguard": lambda v: self.switch(v, "safeguard", _SAFEGUARD_KEYS),
            "sensor": self.sensor,
            "saturation": self.saturation,
            "events": self.events,
            "rfpt_monitor": self.rfpt_monitor,
            "initial_state": self.initial_state,
        }
        for key, value in data.items():
            if key == "name":
                continue
            # Fields without a check here (added to Scenario later) pass through.
            out[key] = checks[key](value) if key in checks else value
        scenario = Scenario(**out)
        if scenario.dt > scenario.duration:
            raise self.fail("dt", f"= {scenario.dt} s is longer than the duration "
                                  f"{scenario.duration} s")
        for i, event in enumerate(getattr(scenario, "events", None) or []):
            if event["time"] >= scenario.duration:
                raise self.fail(f"events[{i}].time", f"= {event['time']} s is not before the end "
                                                     f"of the run (duration {scenario.duration} "
                                                     "s): the event would never happen")
        sensor = scenario.sensor if isinstance(scenario.sensor, Mapping) else {}
        for i, fault in enumerate(sensor.get("faults", [])):
            if fault.get("start", 0.0) >= scenario.duration:
                raise self.fail(f"sensor.faults[{i}].start",
                                f"= {fault['start']} s is not before the end of the run "
                                f"(duration {scenario.duration} s)")
        if scenario.plant_engine == "closed-form" and scenario.robot.get("name") != \
                "cart_beam_hamper":
            raise self.fail("plant_engine", "'closed-form' is available only for "
                                            "robot.name = 'cart_beam_hamper'")
        return scenario

    def settings(self, value, key: str, allowed) -> dict[str, Any]:
        """A table of numerical settings (numbers or arrays of numbers) with known keys."""
        table = self.table(value, key)
        self.unknown_keys(table, allowed, key + ".")
        for name, item in table.items():
            if isinstance(item, list):
                self.numbers(item, f"{key}.{name}", depth=2)
            else:
                self.number(item, f"{key}.{name}")
        return table

    def switch(self, value, key: str, allowed) -> dict[str, Any] | bool:
        """``true``/``false`` or a table of settings."""
        if isinstance(value, bool):
            return value
        if not isinstance(value, Mapping):
            raise self.fail(key, f"must be true, false or a table of settings "
                                 f"({', '.join(allowed)}), got {describe_value(value)}")
        return self.settings(value, key, allowed)

    def joint_list(self, value, key: str) -> list:
        if (not isinstance(value, list) or not value
                or not all(isinstance(j, str) or (isinstance(j, int) and not isinstance(j, bool)
                                                  and j >= 0) for j in value)):
            raise self.fail(key, "must be a non-empty array of joint names or indices "
                                 f"(model order), got {describe_value(value)}")
        return list(value)

    def sensor(self, value) -> dict[str, Any] | bool:
        """``sensor``: a switch or a settings table, whose ``faults`` are an array of tables."""
        if isinstance(value, Mapping) and "faults" in value:
            table = dict(value)
            faults = table.pop("faults")
            out = self.switch(table, "sensor", _SENSOR_KEYS)
            if not isinstance(faults, list):
                raise self.fail("sensor.faults", "must be an array of tables ([[sensor.faults]]), "
                                                 f"got {describe_value(faults)}")
            out["faults"] = [self.fault(f, f"sensor.faults[{i}]") for i, f in enumerate(faults)]
            return out
        return self.switch(value, "sensor", _SENSOR_KEYS)

    def fault(self, value, key: str) -> dict[str, Any]:
        table = self.table(value, key)
        self.unknown_keys(table, FAULT_KEYS, key + ".")
        if "type" not in table:
            raise self.fail(f"{key}.type", f"is missing: choose one of {', '.join(FAULT_TYPES)}")
        out: dict[str, Any] = {"type": self.choice(table["type"], f"{key}.type", FAULT_TYPES)}
        if "start" not in table:
            raise self.fail(f"{key}.start", "is missing: the time the fault begins [s]")
        out["start"] = table["start"]
        self.number(table["start"], f"{key}.start", nonnegative=True, unit=" [s]")
        out["cycles"] = self.integer(table.get("cycles", 1), f"{key}.cycles", minimum=1)
        if "joints" in table:
            out["joints"] = self.joint_list(table["joints"], f"{key}.joints")
        return out

    def saturation(self, value) -> bool | str:
        if isinstance(value, bool) or value == "auto":
            return value
        raise self.fail("saturation", "must be true, false or \"auto\" (the URDF's effort "
                                      f"limits; auto: on except for cart_beam_hamper), got "
                                      f"{describe_value(value)}")

    def events(self, value) -> list[dict[str, Any]]:
        if not isinstance(value, list):
            raise self.fail("events", f"must be an array of tables ([[events]]), got "
                                      f"{describe_value(value)}")
        return [self.event(item, f"events[{i}]") for i, item in enumerate(value)]

    def event(self, value, key: str) -> dict[str, Any]:
        table = self.table(value, key)
        if "type" not in table:
            raise self.fail(f"{key}.type", f"is missing: choose one of {', '.join(EVENT_TYPES)}")
        self.choice(table["type"], f"{key}.type", EVENT_TYPES)
        self.unknown_keys(table, _PAYLOAD_KEYS, key + ".")
        for name in ("time", "mass"):
            if name not in table:
                raise self.fail(f"{key}.{name}", "is missing (a payload event needs time [s] "
                                                 "and mass [kg])")
        out: dict[str, Any] = {"type": "payload"}
        out["time"] = table["time"]
        self.number(table["time"], f"{key}.time", nonnegative=True, unit=" [s]")
        out["mass"] = table["mass"]
        if self.number(table["mass"], f"{key}.mass", unit=" [kg]") == 0.0:
            raise self.fail(f"{key}.mass", "must not be 0 (a payload's mass [kg]; negative "
                                           "removes mass)")
        if "com" in table:
            com = self.numbers(table["com"], f"{key}.com")
            if len(com) != 3:
                raise self.fail(f"{key}.com", f"must be 3 numbers [m], got {len(com)}")
            out["com"] = com
        if "inertia" in table:
            inertia = self.numbers(table["inertia"], f"{key}.inertia", depth=2)
            flat = not any(isinstance(row, list) for row in inertia)
            square = all(isinstance(row, list) and len(row) == 3 for row in inertia)
            if len(inertia) != 3 or not (flat or square):
                raise self.fail(f"{key}.inertia", "must be 3 principal moments or a 3 x 3 "
                                                  "matrix [kg m^2]")
            out["inertia"] = inertia
        if "joint" in table:
            out["joint"] = self.string(table["joint"], f"{key}.joint")
        return out

    def rfpt_monitor(self, value) -> dict[str, Any] | bool:
        if isinstance(value, bool):
            return value
        table = self.table(value, "rfpt_monitor")
        self.unknown_keys(table, _MONITOR_KEYS, "rfpt_monitor.")
        out: dict[str, Any] = {}
        if "window" in table:
            out["window"] = self.integer(table["window"], "rfpt_monitor.window", minimum=2)
        if "growth" in table:
            if self.number(table["growth"], "rfpt_monitor.growth") <= 1.0:
                raise self.fail("rfpt_monitor.growth", f"must be a factor > 1, got "
                                                       f"{table['growth']!r}")
            out["growth"] = table["growth"]
        if "fallback" in table:
            out["fallback"] = self.choice(table["fallback"], "rfpt_monitor.fallback", FALLBACKS)
        return out

    def initial_state(self, value) -> dict[str, Any] | str:
        """``"reference"`` or ``{q, dq}``, each an array (model order) or a table by
        joint name; lengths and names are checked when the robot is built."""
        if value == _scenarios.REFERENCE_START:
            return value
        if not isinstance(value, Mapping):
            raise self.fail("initial_state", f"must be \"{_scenarios.REFERENCE_START}\" (start "
                                             "on the nominal motion) or a table with q and dq, "
                                             f"got {describe_value(value)}")
        table = self.table(value, "initial_state")
        self.unknown_keys(table, ("q", "dq"), "initial_state.")
        if "q" not in table:
            raise self.fail("initial_state.q", "is missing: the joint positions at t = 0 (model "
                                               "order, or a table by joint name)")
        out: dict[str, Any] = {}
        for key in ("q", "dq"):
            if key not in table:
                continue
            full = f"initial_state.{key}"
            item = table[key]
            if isinstance(item, Mapping):
                for name, x in item.items():
                    self.number(x, f"{full}.{name}")
                out[key] = dict(item)
            else:
                out[key] = self.numbers(item, full)
        return out

    def log_every(self, value) -> int:
        return self.integer(value, "log_every", 1)

    def plant_parameters(self, value, key: str) -> dict[str, float]:
        table = self.table(value, key)
        self.unknown_keys(table, _PLANT_PARAMETERS, key + ".")
        return {k: self.number(v, f"{key}.{k}", positive=True) for k, v in table.items()}

    def robot(self, value) -> dict[str, Any]:
        table = self.table(value, "robot")
        self.unknown_keys(table, ("name", "parameters", "gravity", "lock_joints"), "robot.")
        if "name" not in table:
            raise self.fail("robot.name", "is missing: give a bundled name (cart_beam_hamper), "
                                          "an example-robot-data name or a URDF path")
        out: dict[str, Any] = {}
        for key, item in table.items():
            if key == "name":
                out["name"] = self.robot_name(item)
            elif key == "parameters":
                out["parameters"] = self.plant_parameters(item, "robot.parameters")
            elif key == "gravity":
                out["gravity"] = self.number(item, "robot.gravity", unit=" [m/s^2]")
            elif key == "lock_joints":
                if not isinstance(item, list) or not all(isinstance(j, str) for j in item):
                    raise self.fail("robot.lock_joints",
                                    f"must be an array of joint names, got {describe_value(item)}")
                out["lock_joints"] = list(item)
        if "parameters" in out and out["name"] != "cart_beam_hamper":
            raise self.fail("robot.parameters", "apply only to robot.name = 'cart_beam_hamper'")
        return out

    def robot_name(self, value) -> str:
        name = self.string(value, "robot.name")
        if not name.strip():
            raise self.fail("robot.name", "must not be empty")
        if name in BUNDLED or name.lstrip().startswith("<"):
            return name
        if _looks_like_path(name, self.base_dir):
            return self.path(name, "robot.name")
        names = _example_robot_data_names()
        if names is not None and name not in names:
            close = _suggest(name, list(BUNDLED) + names)
            hint = f" (did you mean {close!r}?)" if close else ""
            raise self.fail("robot.name", f"is {name!r}{hint}: not a bundled or "
                                          "example-robot-data robot nor a URDF file "
                                          "(list them with: adaptive-rfpt robots)")
        return name

    def model(self, value) -> dict[str, Any]:
        table = self.table(value, "model")
        self.unknown_keys(table, (*MODEL_KINDS, "theta"), "model.")
        kinds = [k for k in MODEL_KINDS if k in table]
        if len(kinds) > 1:
            raise self.fail("model", f"takes one of {', '.join(MODEL_KINDS)}; got "
                                     f"{', '.join(kinds)}")
        out: dict[str, Any] = {}
        for key, item in table.items():
            if key == "parameters":
                out[key] = self.plant_parameters(item, "model.parameters")
            elif key == "urdf":
                out[key] = self.path(self.string(item, "model.urdf"), "model.urdf")
            elif key == "mass_scale":
                out[key] = self.number(item, "model.mass_scale", positive=True)
            elif key == "perturbation":
                out[key] = self.settings(item, "model.perturbation", PERTURBATION_KEYS)
            elif key == "theta":
                out[key] = self.numbers(item, "model.theta")
        return out

    def gains(self, value) -> dict[str, Any]:
        table = self.table(value, "gains")
        self.unknown_keys(table, GAIN_NAMES, "gains.")
        out: dict[str, Any] = {}
        for key, item in table.items():
            full = f"gains.{key}"
            if key in _BOOLEAN_GAINS:
                if not isinstance(item, bool):
                    raise self.fail(full, f"must be true or false, got {describe_value(item)}")
                out[key] = item
            elif isinstance(item, Mapping):
                # {"relative": κ}: κ [1/s] times the initial model's inertia matrix
                table = self.table(item, full)
                self.unknown_keys(table, ("relative",), full + ".")
                if "relative" not in table:
                    raise self.fail(full, "as a table is {relative = κ} (κ [1/s] times the "
                                          "model's inertia matrix)")
                self.number(table["relative"], full + ".relative", positive=True)
                out[key] = table
            elif isinstance(item, list):
                out[key] = self.numbers(item, full, depth=2)
            else:
                positive = key in _POSITIVE_GAINS
                self.number(item, full, positive=positive)
                out[key] = item
        return out

    def trajectory(self, value) -> dict[str, Any]:
        table = self.table(value, "trajectory")
        if "type" not in table:
            raise self.fail("trajectory.type", f"is missing: choose one of "
                                               f"{', '.join(TRAJECTORY_TYPES)}")
        kind = self.choice(table["type"], "trajectory.type", TRAJECTORY_TYPES)
        if kind == "paper":
            self.unknown_keys(table, ("type",), "trajectory.")
            return {"type": "paper"}
        if kind == "excitation":
            options = {k: v for k, v in table.items() if k != "type"}
            return {"type": "excitation", **self.settings(options, "trajectory", _EXCITATION_KEYS)}
        keys = ("type", "amplitudes", "frequencies", "phases", "offsets")
        self.unknown_keys(table, keys, "trajectory.")
        for key in ("amplitudes", "frequencies"):
            if key not in table:
                raise self.fail(f"trajectory.{key}", "is missing (sines need amplitudes and "
                                                     "frequencies, one row per joint)")
        out: dict[str, Any] = {"type": "sines"}
        for key in keys[1:]:
            if key in table:
                out[key] = self.numbers(table[key], f"trajectory.{key}", depth=2)
        return out

    def disturbances(self, value) -> list[dict[str, Any]]:
        if not isinstance(value, list):
            raise self.fail("disturbances", f"must be an array of tables ([[disturbances]]), "
                                            f"got {describe_value(value)}")
        return [self.disturbance(item, f"disturbances[{i}]") for i, item in enumerate(value)]

    def disturbance(self, value, key: str) -> dict[str, Any]:
        table = self.table(value, key)
        if "type" not in table:
            raise self.fail(f"{key}.type", f"is missing: choose one of "
                                           f"{', '.join(DISTURBANCE_TYPES)}")
        kind = self.choice(table["type"], f"{key}.type", list(DISTURBANCE_TYPES))
        params = [f.name for f in dataclasses.fields(DISTURBANCE_TYPES[kind]) if f.name != "joints"]
        self.unknown_keys(table, ("type", "joints", *params), f"{key}.")
        joints = table.get("joints")
        if (not isinstance(joints, list) or not joints
                or not all(isinstance(j, str) or (isinstance(j, int) and not isinstance(j, bool)
                                                  and j >= 0) for j in joints)):
            raise self.fail(f"{key}.joints", "must be a non-empty array of joint names or "
                                             f"indices (model order), got {describe_value(joints)}")
        out: dict[str, Any] = {"type": kind, "joints": list(joints)}
        for name in params:
            if name in table:
                self.number(table[name], f"{key}.{name}", nonnegative=True)
                out[name] = table[name]
        return out


def _suggest(word: str, candidates: list[str]) -> str | None:
    """The candidate ``word`` was probably meant to be: a case-insensitive match,
    else the closest by :func:`difflib.get_close_matches`."""
    lower = {c.lower(): c for c in candidates}
    if word.lower() in lower:
        return lower[word.lower()]
    close = difflib.get_close_matches(word.lower(), list(lower), n=1, cutoff=0.6)
    return lower[close[0]] if close else None


def _looks_like_path(name: str, base_dir: Path) -> bool:
    return (name.lower().endswith(".urdf") or "/" in name or os.sep in name
            or name.startswith("~") or (base_dir / name).is_file())


def _example_robot_data_names() -> list[str] | None:
    try:
        from .robots.loader import example_robot_data_names

        return example_robot_data_names()
    except Exception:  # example-robot-data unavailable: let load_robot report it
        return None


def describe_value(value) -> str:
    """How a TOML value reads in a message: "the string 'x'", "a table", ..."""
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, str):
        return f"the string {value!r}"
    if isinstance(value, (int, float)):
        return f"the number {value!r}"
    if isinstance(value, list):
        return "an array"
    if isinstance(value, Mapping):
        return "a table"
    return type(value).__name__


# -- writing ------------------------------------------------------------------------


def scenario_to_toml(scenario: Scenario, *, header: bool = True) -> str:
    """TOML text of ``scenario``; :func:`loads_scenario` reads it back identically.

    Fields that are ``None`` where the dataclass default is ``None`` too are left
    out (TOML has no null; reading the file back restores the default)."""
    data = scenario.to_dict()
    for f in dataclasses.fields(Scenario):
        if data.get(f.name, 0) is None and f.default is None:
            del data[f.name]
    text = dumps_toml(data)
    if isinstance(scenario.initial_state, Mapping) and "\n[initial_state]\n" in text:
        names = _joint_names(scenario.robot)
        comment = ("# the plant's state at t = 0: q [rad or m], dq [rad/s or m/s]"
                   + (f", model order: {', '.join(names)}" if names else ", model order"))
        text = text.replace("\n[initial_state]\n", f"\n{comment}\n[initial_state]\n", 1)
    if not header:
        return text
    lines = [f"# adaptive-rfpt scenario {scenario.name!r}"]
    if scenario.description:
        lines.append(f"# {scenario.description}")
    lines += ["# Run it with: adaptive-rfpt run THIS_FILE.toml", ""]
    return "\n".join(lines) + "\n" + text


def _joint_names(robot_spec: Mapping[str, Any]) -> list[str] | None:
    """The joint names (model order) of a scenario's robot, or None if it cannot be loaded."""
    from .robots.cart_beam_hamper import JOINT_NAMES

    if robot_spec.get("name") == "cart_beam_hamper" and not robot_spec.get("lock_joints"):
        return list(JOINT_NAMES)
    try:
        from .robots import load_robot

        return list(load_robot(robot_spec["name"], **_scenarios._robot_options(
            {k: v for k, v in robot_spec.items() if k != "name"})).joint_names)
    except Exception:  # the comment is a courtesy; the file is valid without it
        return None


def save_scenario(scenario: Scenario, path: str | os.PathLike) -> Path:
    """Write ``scenario`` as a TOML file (atomically)."""
    from .atomic import write_atomic

    return write_atomic(Path(path), scenario_to_toml(scenario))


_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")
_ESCAPES = {"\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r", '"': '\\"',
            "\\": "\\\\"}


def dumps_toml(data: Mapping[str, Any]) -> str:
    """TOML text of plain data: nested mappings become tables, non-empty lists of
    mappings arrays of tables; values are strings, booleans, integers, floats
    (written with ``repr``: exact round trip; ``inf``/``nan`` as TOML allows),
    lists (arrays, nested as needed) and numpy scalars/arrays. ``None`` and other
    types raise ``TypeError`` naming the key."""
    if not isinstance(data, Mapping):
        raise TypeError(f"TOML needs a mapping at the top level, not {type(data).__name__}")
    lines: list[str] = []
    _emit_table(lines, data, (), array_element=False)
    while lines and not lines[0]:
        lines.pop(0)
    return "\n".join(lines) + "\n"


def _is_table(value) -> bool:
    return isinstance(value, Mapping)


def _is_table_array(value) -> bool:
    return (isinstance(value, (list, tuple)) and len(value) > 0
            and all(isinstance(v, Mapping) for v in value))


def _emit_table(lines: list[str], table: Mapping, path: tuple[str, ...], *,
                array_element: bool) -> None:
    for key in table:
        if not isinstance(key, str):
            raise TypeError(f"TOML keys are strings; {_dotted(path) or 'the top level'} has "
                            f"the key {key!r}")
    plain = [(k, v) for k, v in table.items() if not _is_table(v) and not _is_table_array(v)]
    tables = [(k, v) for k, v in table.items() if _is_table(v)]
    arrays = [(k, v) for k, v in table.items() if _is_table_array(v)]
    if array_element:
        lines += ["", f"[[{_dotted(path)}]]"]
    elif path and (plain or not (tables or arrays)):
        # A table that holds only sub-tables needs no header of its own.
        lines += ["", f"[{_dotted(path)}]"]
    for key, value in plain:
        lines.append(f"{_key(key)} = {_value(value, (*path, key))}")
    for key, value in tables:
        _emit_table(lines, value, (*path, key), array_element=False)
    for key, value in arrays:
        for item in value:
            _emit_table(lines, item, (*path, key), array_element=True)


def _dotted(path: tuple[str, ...]) -> str:
    return ".".join(_key(k) for k in path)


def _key(key: str) -> str:
    return key if _BARE_KEY.fullmatch(key) else _string(key)


def _string(text: str) -> str:
    out = []
    for ch in text:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _value(value, path: tuple[str, ...]) -> str:
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):  # numpy
        value = value.tolist()
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        if not -(2**63) <= value < 2**63:
            raise TypeError(f"{_dotted(path)} = {value} does not fit a TOML (64-bit) integer")
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return _string(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_value(v, (*path, str(i))) for i, v in enumerate(value)) + "]"
    if isinstance(value, Mapping):
        items = ", ".join(f"{_key(k)} = {_value(v, (*path, k))}" for k, v in value.items())
        return "{ " + items + " }" if items else "{}"
    if value is None:
        raise TypeError(f"{_dotted(path)} is None, which TOML cannot express (leave the key out)")
    raise TypeError(f"{_dotted(path)} has a {type(value).__name__}, which TOML cannot express")
