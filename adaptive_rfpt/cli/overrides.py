"""The scenario a command runs: a built-in name, a TOML file or a saved result,
changed by the command line.

There is one override mechanism: ``--set PATH=VALUE`` (a dotted scenario path
and a TOML value, the paths of sweep axes: :mod:`adaptive_rfpt.scenarios.paths`);
the friendly options are shorthands for paths (:data:`SHORTHANDS`).
``--robot`` is a preset: another robot than the scenario's also gets the
settings that fit any arm (the arm gains, the base space, the excitation).
"""

from __future__ import annotations

import argparse
import copy
import math
from pathlib import Path
from typing import Any

from .. import __version__
from .arguments import robot_argument
from .errors import CLIError

#: The scenario ``adaptive-rfpt run`` runs without an argument.
DEFAULT_SCENARIO = "paper-nominal-rfpt"
#: ``run`` options -> the scenario path (or paths) each one sets (``--set`` sets any path).
SHORTHANDS = {
    "controller": "controller",
    "duration": "duration",
    "dt": "dt",
    "integrator": "integrator",
    "log_every": "log_every",
    "space": "parameter_space.kind",
    "armature": "parameter_space.armature",
    "friction_columns": ("parameter_space.viscous", "parameter_space.coulomb"),
    "model_error": "model",
    "model_parameters": "model",
    "saturation": "saturation",
    "friction": "disturbances",
    "package_path": "robot.package_path",
    "fix_base": "robot.fix_base",
    "urdf_friction": "robot.urdf_friction",
}
#: Stands for the note of ``--robot``, made once the scenario is complete.
ROBOT_NOTE = "the note of --robot"
#: Scenario fields that belong to a robot (reset when ``--robot`` changes it).
ROBOT_FIELDS = ("model", "trajectory", "parameter_space", "disturbances", "plant_engine",
                "gains", "safeguard", "initial_state")
#: Shorthands of ``--friction`` types.
_FRICTION_TYPES = {"lugre": "lugre", "viscous": "viscous-coulomb",
                   "viscous-coulomb": "viscous-coulomb"}
#: Positional values of ``--friction`` after the joints, per type.
_FRICTION_POSITIONAL = {"lugre": (), "viscous-coulomb": ("viscous", "coulomb", "v_eps")}


def parse_friction(text: str) -> list[dict[str, Any]]:
    """One ``--friction`` value as scenario disturbances (a list: empty for ``none``).

    ``TYPE:JOINTS[:VALUE...][:KEY=VALUE,...]``: TYPE ``lugre`` or ``viscous``
    (``viscous-coulomb``), JOINTS comma-separated joint names or model indices;
    ``viscous`` takes the values ``b`` [N s/m or N m s/rad], then the Coulomb
    level and its smoothing velocity in order; ``KEY=VALUE`` sets any parameter
    of the friction model (``sigma0, sigma1, sigma2, Fc, Fs, vs`` for LuGre;
    ``viscous, coulomb, v_eps``) and LuGre's ``bristle=explicit`` (or ``exact``).
    """
    from ..scenarios.specs import disturbance_keys
    from ..scenarios.value_checks import suggest

    text = text.strip()
    if text.lower() == "none":
        return []
    parts = text.split(":")
    kind = _FRICTION_TYPES.get(parts[0].strip().lower())
    if kind is None:
        raise argparse.ArgumentTypeError(
            f"unknown friction type {parts[0]!r} in {text!r}: lugre or viscous "
            "(e.g. lugre:cart, viscous:0:2.5, none)")
    if len(parts) < 2 or not parts[1].strip():
        raise argparse.ArgumentTypeError(f"{text!r} names no joint: write {parts[0]}:JOINT")
    joints: list[Any] = []
    for j in parts[1].split(","):
        j = j.strip()
        if not j:
            raise argparse.ArgumentTypeError(f"empty joint name in {text!r}")
        joints.append(int(j) if j.isdigit() else j)
    spec: dict[str, Any] = {"type": kind, "joints": joints}
    allowed = disturbance_keys(kind) + (["bristle"] if kind == "lugre" else [])
    positional = list(_FRICTION_POSITIONAL[kind])
    for chunk in parts[2:]:
        for item in chunk.split(","):
            item = item.strip()
            if not item:
                continue
            if "=" in item:
                key, value = (s.strip() for s in item.split("=", 1))
                if key not in allowed:
                    close = suggest(key, allowed)
                    hint = f" (did you mean {close!r}?)" if close else ""
                    raise argparse.ArgumentTypeError(
                        f"unknown {kind} parameter {key!r}{hint} in {text!r}: "
                        f"{', '.join(allowed)}")
            else:
                if not positional:
                    raise argparse.ArgumentTypeError(
                        f"too many values in {text!r}: use KEY=VALUE with {', '.join(allowed)}")
                key, value = positional.pop(0), item
            if key == "bristle":
                spec[key] = value  # exact or explicit, checked with the scenario
                continue
            try:
                number = float(value)
            except ValueError:
                raise argparse.ArgumentTypeError(
                    f"{key} = {value!r} in {text!r} is not a number") from None
            if not math.isfinite(number) or number < 0:
                raise argparse.ArgumentTypeError(
                    f"{key} = {value} in {text!r} must be finite and >= 0")
            spec[key] = number
    return [spec]


def parse_joints(text: str,
                 words: tuple[str, ...] = ("all", "none")) -> str | list[str | int]:
    """A ``--friction-columns`` value (``--armature``: :func:`parse_armature_joints`):
    one of ``words`` or comma-separated joint names or model indices (checked when
    the scenario is built)."""
    text = text.strip()
    if text.lower() in words:
        return text.lower()
    if text.lower() == "auto":
        raise argparse.ArgumentTypeError(
            f"'auto' is for --armature only: give {', '.join(words)} or JOINT,JOINT,...")
    joints: list[str | int] = []
    for j in text.split(","):
        j = j.strip()
        if not j:
            raise argparse.ArgumentTypeError(f"empty joint name in {text!r}: write "
                                             "JOINT,JOINT,... (names or model indices)")
        joints.append(int(j) if j.isdigit() else j)
    return joints


def parse_armature_joints(text: str) -> str | list[str | int]:
    """A ``--armature`` value: ``auto``, ``all``, ``none`` or joints (:func:`parse_joints`)."""
    return parse_joints(text, ("auto", "all", "none"))


def parse_set(text: str) -> tuple[str, Any]:
    """A ``--set`` value: ``(path, value)``."""
    from ..scenarios.paths import PathError, parse_setting

    try:
        return parse_setting(text)
    except PathError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def resolve_scenario(arg: str | None):
    """``(scenario, where)`` for the ``run`` argument: a built-in name or a TOML file."""
    from ..scenarios import BUILTIN_SCENARIOS, get_scenario, load_scenario

    if arg is None:
        return get_scenario(DEFAULT_SCENARIO), f"built-in scenario {DEFAULT_SCENARIO!r}"
    path = Path(arg)
    if arg.lower().endswith(".toml") or path.is_file():
        return load_scenario(path), str(path)
    if arg in BUILTIN_SCENARIOS:
        return get_scenario(arg), f"built-in scenario {arg!r}"
    from ..scenarios.value_checks import suggest

    close = suggest(arg, BUILTIN_SCENARIOS)
    hint = f" (did you mean {close!r}?)" if close else ""
    raise CLIError(f"unknown scenario {arg!r}{hint}: give a .toml file or one of "
                   f"{', '.join(BUILTIN_SCENARIOS)} (see: adaptive-rfpt scenarios)")


def scenario_of_result(path_text: str):
    """``(scenario, where, notes)`` stored in a result file's metadata (``--from-result``)."""
    from ..scenarios import scenario_from_dict
    from ..simulation import SimulationResult

    result = SimulationResult.load(path_text)  # ResultFileError -> exit 2
    data = result.metadata.get("scenario")
    if not isinstance(data, dict):
        raise CLIError(f"{path_text} stores no scenario in its metadata (it was not written by "
                       "adaptive-rfpt run or Scenario.run): run its scenario file instead")
    notes = []
    version = result.metadata.get("version")
    if version != __version__:
        notes.append(f"adaptive-rfpt: warning: {path_text} was written by adaptive-rfpt "
                     f"{version}, this is {__version__}: the numbers may differ")
    where = f"the scenario of {path_text}"
    return scenario_from_dict(data, source=where), where, notes


def _robot_preset(scenario, name: str, args) -> list[tuple[str, Any]]:
    """The settings ``--robot NAME`` makes."""
    from ..scenarios import get_scenario, robot_settings, safe_name

    settings: list[tuple[str, Any]] = [("robot", {"name": name})]
    if name == "cart_beam_hamper":
        base = get_scenario(DEFAULT_SCENARIO).to_dict()
        settings += [(key, base[key]) for key in ROBOT_FIELDS]
    else:
        from ..robots import load_robot
        from ..robots.loader import example_robot_data_names

        known = (name.lstrip().startswith("<") or Path(name).is_file()
                 or (not Path(name).is_absolute() and name in example_robot_data_names()))
        if not known:
            load_robot(name)  # the loader's message: an unknown name, a missing file
        # The settings of the built-in arm scenarios (scenarios.robot_settings).
        settings += list(robot_settings().items())
    stem = safe_name(Path(name).name.removesuffix(".xacro").removesuffix(".urdf"), "robot")
    controller = args.controller or scenario.controller
    settings += [("name", f"{stem}-{controller}"),
                 ("description", f"{scenario.name} settings on {stem}")]
    return settings


def _robot_note(before, scenario, args) -> str:
    """The note of ``--robot``: what the preset chose, for the robot as the run loads
    it (its locked joints, fixed base, ... applied: a load error shows here, early)."""
    from ..robots import load_robot

    spec = scenario.spec.robot
    robot = load_robot(spec.name, **spec.load_options())
    reset = [text for option, text in (
        ("model_error", "the plant's own model"),
        ("space", "the base parameter space" + (
            "" if getattr(args, "armature", None) is not None else
            " (with rotor-armature columns where the URDF has armature)")),
        ("friction", "no disturbance")) if getattr(args, option, None) is None
        and not (option == "model_error" and getattr(args, "model_parameters", None))]
    named = getattr(args, "scenario", None) is not None or getattr(args, "from_result", None)
    return (f"note: robot {robot.name} ({robot.n} joints): using "
            + ", ".join([*reset, "the arm gains (K_D relative to the inertia), the "
                         "inertia safeguard and the default excitation trajectory, "
                         "starting on it"])
            + (f" (the settings of {before.name!r} are for {before.robot.get('name')})"
               if named else ""))


def command_line_settings(scenario, args) -> tuple[list[tuple[str, Any, str]], list[str]]:
    """``(path, value, option)`` for each change the options make, in order:
    ``--robot``'s preset, the shorthands, then every ``--set``."""
    settings: list[tuple[str, Any, str]] = []
    notes: list[str] = []
    robot = getattr(args, "robot", None)
    if robot is not None:
        name = robot_argument(robot)
        if name != scenario.robot.get("name"):
            preset = _robot_preset(scenario, name, args)
            settings += [(path, value, f"--robot {robot}") for path, value in preset]
            if name != "cart_beam_hamper":
                notes.append(ROBOT_NOTE)
    for option, path in SHORTHANDS.items():
        value = getattr(args, option, None)
        if value is None:
            continue
        if option == "model_error":
            value = {"mass_scale": value}
        elif option == "model_parameters":
            value = {"parameters": str(Path(value).expanduser().resolve())}
        elif option == "friction":
            value = [d for specs in value for d in specs]
        elif option == "package_path":
            value = [str(Path(p).expanduser().resolve()) for p in value]
        flag = "--" + option.replace("_", "-")
        for one in (path,) if isinstance(path, str) else path:
            settings.append((one, value, flag))
    for path, value in getattr(args, "set", None) or []:
        settings.append((path, value, f"--set {path}"))
    return settings, notes


def apply_command_line(scenario, where: str, args):
    """The scenario with the options applied and checked, its source, and notes to print."""
    from ..scenarios import scenario_from_dict
    from ..scenarios.paths import PathError, set_path

    settings, notes = command_line_settings(scenario, args)
    if not settings:
        return scenario, where, notes
    data = scenario.to_dict()
    for path, value, option in settings:
        try:
            set_path(data, path, copy.deepcopy(value), cosmetic=True)
        except PathError as exc:
            raise CLIError(f"{option}: {exc}") from None
    source = f"{where} with the command-line options"
    changed = scenario_from_dict(data, source=source)
    notes = [_robot_note(scenario, changed, args) if line is ROBOT_NOTE else line
             for line in notes]
    return changed, source, notes
