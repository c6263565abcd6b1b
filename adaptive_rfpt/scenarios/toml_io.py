"""Scenario files: a :class:`~adaptive_rfpt.scenarios.Scenario` as TOML.

A scenario file maps 1:1 onto the fields of :class:`Scenario`::

    name = "my-run"                       # default: the file's name without .toml
    description = "UR5 with a 50 % heavier model"
    controller = "modified-slotine-li-rfpt"
    parameter_space = "base"              # full, split-gravity, base, base-split-gravity,
                                          # paper, auto (paper for cart_beam_hamper, else base);
                                          # or a table with joint columns (docs/method.md §15):
                                          # { kind = "base", armature = "auto", viscous =
                                          # ["elbow_joint"], coulomb = "all", offset = "none",
                                          # coulomb_scale = 1e-3 }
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
    # hold_after = 1.0                    # excite until 1 s, then hold still (C2 stop)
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
folder of the TOML file. A ``[sensor]`` table takes measurement faults as
``[[sensor.faults]]`` tables with ``type`` (``drop``, ``freeze`` or ``nan``),
``start`` [s], ``cycles`` and optional ``joints`` (names or model indices;
default all). Files are read with ``tomllib`` (``tomli`` before Python 3.11)
and written with ``tomli-w``: every built-in scenario reads back identically.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import tomli_w

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

from ..atomic import write_atomic
from ..controllers.acceleration_estimate import DECLARATION as ESTIMATE_DECLARATION
from ..controllers.rfpt import DECLARATION as RFPT_DECLARATION
from ..controllers.safeguard import DECLARATION as SAFEGUARD_DECLARATION
from ..declarations import shown_value
from ..simulation.events import PAYLOAD
from ..simulation.loop_settings import LOG, LOOP
from ..simulation.sensors import DECLARATION as SENSOR_DECLARATION
from ..simulation.sensors import FAULT_DECLARATION
from .scenario import Scenario, safe_name
from .specs import GAIN_SETTINGS, MONITOR_KEYS, controller_gain_settings
from .value_checks import ScenarioError, Where

__all__ = ["MAX_DEPTH", "MAX_TOML_BYTES", "dumps_toml", "load_scenario", "loads_scenario",
           "parse_toml", "plain", "read_toml_text", "save_scenario", "scenario_from_dict",
           "scenario_to_toml"]

#: Deepest nesting of tables and arrays a scenario or sweep file may have.
MAX_DEPTH = 32
#: The largest scenario or sweep file read [bytes].
MAX_TOML_BYTES = 16 * 2**20


def read_toml_text(path: Path, what: str, error: type[ScenarioError] = ScenarioError) -> str:
    """The UTF-8 text of a TOML file; ``error`` (naming ``what`` file) when it is
    missing or unreadable."""
    try:
        regular = path.is_file()
        if not regular and path.exists():
            raise error(f"{path} is not a file: give the path of a {what} file (.toml)")
    except (OSError, RuntimeError) as exc:  # a loop of symbolic links, a name too long
        raise error(f"cannot read {what} file {path}: {exc}") from None
    if not regular:
        raise error(f"{what} file not found: {path}")
    try:
        with open(path, "rb") as handle:  # no more than the limit, whatever the file says
            raw = handle.read(MAX_TOML_BYTES + 1)
        if len(raw) > MAX_TOML_BYTES:
            raise error(f"{what} file {path} has more than {MAX_TOML_BYTES} bytes (the limit, "
                        f"{MAX_TOML_BYTES // 2**20} MiB)")
        return raw.decode("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise error(f"cannot read {what} file {path}: {exc}") from None


def parse_toml(text: str, source: str, error: type[ScenarioError] = ScenarioError
               ) -> dict[str, Any]:
    """Parsed TOML; ``error`` naming ``source`` on a syntax error or nesting deeper
    than :data:`MAX_DEPTH`."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{source}: invalid TOML: {exc}") from None
    except RecursionError:
        raise error(f"{source}: invalid TOML: nested too deeply (a scenario or sweep file "
                    f"nests at most {MAX_DEPTH} levels)") from None
    path = _too_deep(data)
    if path is not None:
        raise error(f"{source}: {path}: nested more than {MAX_DEPTH} levels deep (a scenario "
                    "or sweep file needs a few)")
    return data


def _too_deep(data: Any) -> str | None:
    """The key path of a value nested deeper than :data:`MAX_DEPTH`, or None."""
    stack = [(data, "", 0)]
    while stack:
        node, path, depth = stack.pop()
        if depth > MAX_DEPTH:
            return path or "the top level"
        if isinstance(node, Mapping):
            stack += [(x, f"{path}.{k}" if path else str(k), depth + 1) for k, x in node.items()]
        elif isinstance(node, list):
            stack += [(x, f"{path}[{i}]", depth + 1) for i, x in enumerate(node)]
    return None


def load_scenario(path: str | os.PathLike) -> Scenario:
    """Read and check a scenario TOML file (relative URDF paths: against its folder)."""
    if not isinstance(path, (str, os.PathLike)):
        raise ScenarioError(f"load_scenario needs the path of a scenario file, got "
                            f"{type(path).__name__}")
    path = Path(path)
    text = read_toml_text(path, "scenario")
    return loads_scenario(text, source=str(path), base_dir=path.parent,
                          default_name=safe_name(path.stem))


def loads_scenario(text: str, *, source: str = "<string>",
                   base_dir: str | os.PathLike | None = None,
                   default_name: str = "scenario") -> Scenario:
    """Parse and check scenario TOML text (``source`` names it in messages)."""
    return scenario_from_dict(parse_toml(text, source), source=source, base_dir=base_dir,
                              default_name=default_name)


def scenario_from_dict(data: Mapping[str, Any], *, source: str = "scenario",
                       base_dir: str | os.PathLike | None = None,
                       default_name: str = "scenario") -> Scenario:
    """The :class:`Scenario` of plain data (as read from TOML): every key checked,
    errors naming ``source`` and the key; URDF paths against ``base_dir``."""
    if not isinstance(data, Mapping):
        raise Where(source).error("must be a table of scenario settings")
    data = {"name": default_name, **data}
    return Scenario.from_dict(data, source=source,
                              base_dir=Path(base_dir) if base_dir is not None else None)


# -- writing ------------------------------------------------------------------------


def plain(value: Any, path: str = "") -> Any:
    """``value`` with NumPy scalars and arrays turned into Python numbers and lists
    (what TOML can hold); ``TypeError`` naming the key for ``None``, an integer
    beyond 64 bits or another type."""
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):  # numpy
        value = value.tolist()
    if isinstance(value, Mapping):
        out = {}
        for key, item in value.items():
            if not isinstance(key, str):
                raise TypeError(f"TOML keys are strings; {path or 'the top level'} has the key "
                                f"{key!r}")
            out[key] = plain(item, f"{path}.{key}" if path else key)
        return out
    if isinstance(value, (list, tuple)):
        return [plain(item, f"{path}[{i}]") for i, item in enumerate(value)]
    if isinstance(value, bool) or isinstance(value, str):
        return value
    if isinstance(value, int):
        if not -(2**63) <= value < 2**63:
            raise TypeError(f"{path} = {value} does not fit a TOML (64-bit) integer")
        return value
    if isinstance(value, float):
        return value
    if value is None:
        raise TypeError(f"{path} is None, which TOML cannot express (leave the key out)")
    raise TypeError(f"{path} has a {type(value).__name__}, which TOML cannot express")


def dumps_toml(data: Mapping[str, Any]) -> str:
    """TOML text of plain data (:func:`plain`, then ``tomli_w``): floats are
    written so that they read back exactly, ``inf``/``nan`` as TOML allows."""
    if not isinstance(data, Mapping):
        raise TypeError(f"TOML needs a mapping at the top level, not {type(data).__name__}")
    return tomli_w.dumps(plain(data))


def _declared(*components) -> dict:
    return {key: c[key] for c in components for key in c.keys}


#: The declared settings of each table of a scenario file ("": the top level).
SETTING_TABLES = {
    "": _declared(LOOP, LOG),
    "gains": GAIN_SETTINGS,
    "rfpt_monitor": {k: RFPT_DECLARATION[k] for k in MONITOR_KEYS},
    "safeguard": _declared(SAFEGUARD_DECLARATION),
    "sensor": _declared(SENSOR_DECLARATION, ESTIMATE_DECLARATION),
    "sensor.faults": _declared(FAULT_DECLARATION),
    "events": _declared(PAYLOAD),
}


def setting_comments(text: str, controller: str | None = None) -> str:
    """``text`` (TOML of a scenario) with a comment after each declared setting
    (:data:`SETTING_TABLES`): its meaning, unit and default, from the component's
    declaration (docs/settings.md); the gains as ``controller`` reads them."""
    tables = dict(SETTING_TABLES)
    if controller is not None:
        tables["gains"] = controller_gain_settings(controller)
    settings: dict = tables[""]
    lines = text.split("\n")
    for i, line in enumerate(lines):
        if line.startswith("["):
            settings = tables.get(line.strip("[] "), {})
            continue
        key = line.split("=", 1)[0].strip()
        if "=" in line and key in settings:
            s = settings[key]
            unit = f" [{s.unit}]" if s.unit else ""
            default = "required" if s.required else f"default {shown_value(s.default)}"
            lines[i] = f"{line}  # {s.doc}{unit}; {default}"
    return "\n".join(lines)


def scenario_to_toml(scenario: Scenario, *, header: bool = True) -> str:
    """TOML text of ``scenario``; :func:`loads_scenario` reads it back identically.
    A table ``initial_state`` gets a comment naming the joints in model order, each
    gain and monitor setting one with its meaning (:func:`setting_comments`)."""
    text = setting_comments(dumps_toml(scenario.to_dict()), scenario.controller)
    if isinstance(scenario.initial_state, Mapping):
        names = _joint_names(scenario)
        comment = ("# the plant's state at t = 0: q [rad or m], dq [rad/s or m/s]"
                   + (f", model order: {', '.join(names)}" if names else ", model order"))
        lines = text.split("\n")
        for i, line in enumerate(lines):
            if line.startswith("[initial_state"):
                lines.insert(i, comment)
                break
        text = "\n".join(lines)
    if not header:
        return text
    lines = [f"# adaptive-rfpt scenario {scenario.name!r}"]
    if scenario.description:
        lines.append(f"# {scenario.description}")
    lines += ["# Run it with: adaptive-rfpt run THIS_FILE.toml", ""]
    return "\n".join(lines) + "\n" + text


def _joint_names(scenario: Scenario) -> list[str] | None:
    """The joint names (model order) of a scenario's robot, or None if it cannot be loaded."""
    from ..robots.cart_beam_hamper import JOINT_NAMES

    robot = scenario.spec.robot
    if robot.name == "cart_beam_hamper" and not robot.lock_joints:
        return list(JOINT_NAMES)
    try:
        from ..robots import load_robot

        return list(load_robot(robot.name, **robot.load_options()).joint_names)
    except Exception:  # noqa: BLE001 - the comment is a courtesy; the file is valid without it
        return None


def save_scenario(scenario: Scenario, path: str | os.PathLike) -> Path:
    """Write ``scenario`` as a TOML file (atomically)."""
    return write_atomic(Path(path), scenario_to_toml(scenario))
