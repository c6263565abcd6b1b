"""Scenarios: a complete, serialisable description of one run, and the built-ins.

- :mod:`.scenario` — :class:`Scenario` (plain data, checked once on
  construction through the typed :class:`ScenarioSpec`);
- :mod:`.specs` and :mod:`.values` — the typed parts and the checks, whose
  errors name the source and the key (``my.toml: gains.K_D: must be > 0, got -1``);
- :mod:`.builder` — :meth:`Scenario.build`: the plant, controller, trajectory ...;
- :mod:`.builtin` — the paper's four scenarios and the arm scenarios;
- :mod:`.toml_io` — scenario files (TOML) read and written;
- :mod:`.paths` — dotted paths (``gains.Lambda``) for sweeps and ``run --set``.
"""

from .builder import BuiltScenario, controller_gains, relative_gain, resolve_initial_state
from .builder import warn_initial_limits as warn_initial_limits
from .builtin import (
    ARM_GAINS,
    BUILTIN_SCENARIOS,
    PAPER_INITIAL_STATE,
    PAPER_LUGRE,
    PAPER_MODEL,
    UR5_LUGRE,
    UnknownScenarioError,
    get_scenario,
    robot_scenario,
    robot_settings,
    run_scenario,
)
from .scenario import (
    AUTO_SPACE,
    AUTO_SPACE_DEFAULT,
    DEFAULT_SAFEGUARD,
    FIELDS,
    PAPER_GAINS,
    Scenario,
    ScenarioSpec,
    safe_name,
)
from .specs import (
    DISTURBANCE_TYPES,
    GAIN_NAMES,
    MODEL_KINDS,
    PARAMETER_SPACES,
    PLANT_ENGINES,
    REFERENCE_START,
    TRAJECTORY_TYPES,
)
from .toml_io import (
    dumps_toml,
    load_scenario,
    loads_scenario,
    save_scenario,
    scenario_from_dict,
    scenario_to_toml,
)
from .value_checks import ScenarioError, ScenarioFileError, Where

__all__ = [
    "ARM_GAINS",
    "AUTO_SPACE",
    "AUTO_SPACE_DEFAULT",
    "BUILTIN_SCENARIOS",
    "DEFAULT_SAFEGUARD",
    "DISTURBANCE_TYPES",
    "FIELDS",
    "GAIN_NAMES",
    "MODEL_KINDS",
    "PAPER_GAINS",
    "PAPER_INITIAL_STATE",
    "PAPER_LUGRE",
    "PAPER_MODEL",
    "PARAMETER_SPACES",
    "PLANT_ENGINES",
    "REFERENCE_START",
    "TRAJECTORY_TYPES",
    "UR5_LUGRE",
    "BuiltScenario",
    "Scenario",
    "ScenarioError",
    "ScenarioFileError",
    "ScenarioSpec",
    "UnknownScenarioError",
    "Where",
    "controller_gains",
    "dumps_toml",
    "get_scenario",
    "load_scenario",
    "loads_scenario",
    "relative_gain",
    "resolve_initial_state",
    "robot_scenario",
    "robot_settings",
    "run_scenario",
    "safe_name",
    "save_scenario",
    "scenario_from_dict",
    "scenario_to_toml",
    "warn_initial_limits",
]
