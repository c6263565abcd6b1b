"""Scenario files: the TOML emitter, the round trip of every built-in scenario,
relative URDF paths and the validation messages."""

from __future__ import annotations

import math
import shutil
import sys

import numpy as np
import pytest

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from adaptive_rfpt.robots import bundled_urdf_path
from adaptive_rfpt.scenarios import (
    BUILTIN_SCENARIOS,
    Scenario,
    ScenarioFileError,
    dumps_toml,
    get_scenario,
    load_scenario,
    loads_scenario,
    save_scenario,
    scenario_from_dict,
    scenario_to_toml,
)
from adaptive_rfpt.simulation import ARRAYS

# -- the emitter -------------------------------------------------------------------


def test_dumps_nested_tables_arrays_and_escapes():
    data = {
        "title": 'quote " backslash \\ newline \n tab \t bell \x07 unicode Θ é',
        "flag": False,
        "count": -3,
        "floats": [0.1 + 0.2, -0.0, 1e-300, 1e300, 5e-324, 123456789.123456789],
        "special": [math.inf, -math.inf],
        "mixed": [1, 2.5, "x", True, [1, [2, 3]]],
        "empty_array": [],
        "inline_in_array": [[{"i": 1}]],
        "odd key": {"dotted.key": 1, "": "empty key"},
        "outer": {
            "x": 1,
            "empty": {},
            "items": [{"a": 1, "sub": {"z": [[1, 2], [3.0]]}}, {}],
            "deep": {"deeper": {"v": "w"}},
        },
        "only_sub": {"child": {"leaf": True}},
    }
    text = dumps_toml(data)
    assert tomllib.loads(text) == data


def test_dumps_nan():
    value = tomllib.loads(dumps_toml({"x": math.nan}))["x"]
    assert math.isnan(value)


def test_floats_round_trip_exactly():
    rng = np.random.default_rng(7)
    values = list(rng.standard_normal(200) * 10.0 ** rng.integers(-20, 20, 200))
    values += [1e-4, 1e-8, -1e7, 2.0 ** -1074, 1.7976931348623157e308]
    back = tomllib.loads(dumps_toml({"v": values}))["v"]
    assert all(a == b and type(b) is float for a, b in zip(values, back, strict=True))


def test_numpy_values_are_plain_toml():
    data = {"a": np.arange(3), "b": np.float64(0.25), "c": np.array([[1.5, 2.0]])}
    assert tomllib.loads(dumps_toml(data)) == {"a": [0, 1, 2], "b": 0.25, "c": [[1.5, 2.0]]}


@pytest.mark.parametrize("bad, where", [
    ({"a": {"b": None}}, "a.b"),
    ({"a": object()}, "a"),
    ({1: 2}, "1"),
    ({"a": 2**70}, "a"),
])
def test_dumps_rejects_what_toml_cannot_express(bad, where):
    with pytest.raises(TypeError, match=where):
        dumps_toml(bad)


# -- round trip of scenarios -------------------------------------------------------


@pytest.mark.parametrize("name", sorted(BUILTIN_SCENARIOS))
def test_every_builtin_round_trips(name):
    scenario = get_scenario(name)
    text = scenario_to_toml(scenario)
    assert text.startswith("# adaptive-rfpt scenario")
    assert loads_scenario(text) == scenario


def test_sines_trajectory_and_gain_arrays_round_trip():
    s = get_scenario("paper-nominal-rfpt").replace(
        name="sines",
        trajectory={"type": "sines", "amplitudes": [[0.1, 0.2], [0.3, 0.0], [0.05, 0.01]],
                    "frequencies": [[1.0, 2.0], [0.5, 0.7], [1.3, 3.1]],
                    "offsets": [0.0, 0.1, -0.1]},
        gains={"Lambda": [10.0, 12.0, 8.0], "K_D": [[100.0, 0, 0], [0, 90.0, 0], [0, 0, 80.0]],
               "alpha": 1.0, "scaling": True},
        disturbances=[{"type": "viscous-coulomb", "joints": [1, "hamper"], "viscous": 0.5}],
        model={"mass_scale": 1.25, "theta": [1.0, 2.0, 3.0, 4.0, 5.0]},
        log_every=3,
    )
    assert loads_scenario(scenario_to_toml(s)) == s


def test_initial_state_round_trips_and_names_the_joints():
    s = get_scenario("paper-lugre-rfpt")
    text = scenario_to_toml(s)
    assert ("# the plant's state at t = 0: q [rad or m], dq [rad/s or m/s], model order: "
            "cart, beam, hamper\n[initial_state]\n") in text
    by_name = s.replace(initial_state={"q": {"beam": 0.1}, "dq": [0.0, 0.5, 0.0]})
    assert loads_scenario(scenario_to_toml(by_name)) == by_name
    reference = s.replace(initial_state="reference")
    text = scenario_to_toml(reference)
    assert 'initial_state = "reference"' in text and loads_scenario(text) == reference


def test_initial_state_sets_the_start():
    s = get_scenario("paper-nominal").replace(
        duration=0.01, initial_state={"q": {"beam": 0.1}, "dq": [0.2, 0.0, 0.0]})
    r = s.run()
    np.testing.assert_array_equal(r.q[0], [0.0, 0.1, 0.0])
    np.testing.assert_array_equal(r.dq[0], [0.2, 0.0, 0.0])
    assert r.metadata["initial_state"] == {"q": [0.0, 0.1, 0.0], "dq": [0.2, 0.0, 0.0],
                                           "source": "given"}
    on_reference = s.replace(initial_state="reference").run()
    qN, dqN, _ = on_reference.qN[0], on_reference.dqN[0], None
    np.testing.assert_array_equal(on_reference.q[0], qN)
    np.testing.assert_array_equal(on_reference.dq[0], dqN)
    assert on_reference.metadata["initial_state"]["source"] == "reference"


def test_toml_run_reproduces_builtin_exactly(tmp_path):
    """A built-in scenario written to TOML and read back gives bit-identical arrays."""
    builtin = get_scenario("paper-lugre-rfpt")
    path = save_scenario(builtin, tmp_path / "lugre.toml")
    from_file = load_scenario(path)
    a = builtin.run(duration=0.05)
    b = from_file.run(duration=0.05)
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert a.metadata["scenario"] == b.metadata["scenario"]


def test_name_defaults_to_the_file_name(tmp_path):
    path = tmp_path / "my-run.toml"
    path.write_text("duration = 1.5\n")
    s = load_scenario(path)
    assert s.name == "my-run" and s.duration == 1.5
    # everything else keeps the Scenario defaults
    assert s.controller == Scenario(name="x").controller


def test_relative_urdf_paths_resolve_against_the_file(tmp_path, monkeypatch):
    folder = tmp_path / "scenarios"
    (folder / "urdf").mkdir(parents=True)
    shutil.copy(bundled_urdf_path("cart_beam_hamper"), folder / "urdf" / "plant.urdf")
    shutil.copy(bundled_urdf_path("cart_beam_hamper"), folder / "urdf" / "model.urdf")
    (folder / "s.toml").write_text(
        'parameter_space = "base"\ndisturbances = []\n'
        '[robot]\nname = "urdf/plant.urdf"\n[model]\nurdf = "urdf/model.urdf"\n'
    )
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    s = load_scenario("../scenarios/s.toml")
    assert s.robot["name"] == str((folder / "urdf" / "plant.urdf").resolve())
    assert s.model["urdf"] == str((folder / "urdf" / "model.urdf").resolve())
    result = s.replace(trajectory={"type": "paper"}).run(duration=0.01)
    assert result.status == "completed" and len(result.t) == 100


# -- validation --------------------------------------------------------------------

CASES = {
    "unknown top key": ('durration = 3\n', ["durration: unknown key", "did you mean 'duration'"]),
    "unknown key no match": ('zzz = 3\n', ["zzz: unknown key", "the keys are", "duration"]),
    "unknown nested key": ('[gains]\nKc = 1.0\n', ["gains.Kc:", "did you mean 'gains.K_c'"]),
    "unknown robot key": ('[robot]\nname = "cart_beam_hamper"\ngravty = 3.0\n',
                          ["robot.gravty:", "did you mean 'robot.gravity'"]),
    "wrong type": ('duration = "5"\n', ["duration:", "must be a number", "string '5'"]),
    "wrong table type": ('robot = "ur5"\n', ["robot:", "must be a table"]),
    "dt zero": ('dt = 0.0\n', ["dt:", "> 0"]),
    "dt negative": ('dt = -1e-4\n', ["dt:", "> 0"]),
    "duration zero": ('duration = 0\n', ["duration:", "> 0"]),
    "dt longer than duration": ('duration = 1.0\ndt = 2.0\n', ["dt:", "longer than the duration"]),
    "log_every zero": ('log_every = 0\n', ["log_every:", ">= 1"]),
    "log_every float": ('log_every = 2.5\n', ["log_every:", "whole number"]),
    "nan": ('dt = nan\n', ["dt:", "finite"]),
    "inf": ('duration = inf\n', ["duration:", "finite"]),
    "nan gain": ('[gains]\nK_c = nan\n', ["gains.K_c:", "finite"]),
    "negative Lambda": ('[gains]\nLambda = -1.0\n', ["gains.Lambda:", "> 0"]),
    "bool gain": ('[gains]\nscaling = 1\n', ["gains.scaling:", "true or false"]),
    "missing robot file": ('[robot]\nname = "nothere.urdf"\n', ["robot.name:", "nothere.urdf",
                                                                 "not found"]),
    "missing model file": ('[model]\nurdf = "wrong.urdf"\n', ["model.urdf:", "not found"]),
    "unknown robot name": ('[robot]\nname = "ur55"\n', ["robot.name:", "did you mean 'ur5'"]),
    "missing robot name": ('[robot]\ngravity = 9.81\n', ["robot.name:", "missing"]),
    "unknown controller": ('controller = "slotine"\n', [
        "controller:", "did you mean 'slotine-li'", "computed-torque, rfpt, slotine-li, "
        "modified-slotine-li, modified-slotine-li-rfpt"]),
    "unknown space": ('parameter_space = "basic"\n', [
        "parameter_space:", "full, split-gravity, base, base-split-gravity, paper"]),
    "unknown integrator": ('integrator = "rk45"\n', [
        "integrator:", "euler, semi-implicit-euler, rk4"]),
    "unknown plant engine": ('plant_engine = "bullet"\n', ["plant_engine:", "pinocchio"]),
    "safeguard type": ('safeguard = "on"\n', ["safeguard:", "true, false or a table"]),
    "safeguard key": ('[safeguard]\nrelativ = 0.1\n', ["safeguard.relativ:",
                                                        "did you mean 'safeguard.relative'"]),
    "sensor key": ('[sensor]\nnoise = 0.1\n', ["sensor.noise:", "q_noise"]),
    "excitation key": ('[trajectory]\ntype = "excitation"\namplitud = 0.3\n',
                       ["trajectory.amplitud:", "did you mean 'trajectory.amplitude'"]),
    "relative gain": ('[gains.K_D]\nrel = 10.0\n', ["gains.K_D.rel:"]),
    "relative gain value": ('[gains.K_D]\nrelative = -1.0\n', ["gains.K_D.relative:", "> 0"]),
    "perturbation key": ('[model.perturbation]\nmass = 1.5\n', ["model.perturbation.mass:",
                                                                "mass_scale"]),
    "unknown trajectory": ('[trajectory]\ntype = "circle"\n',
                           ["trajectory.type:", "paper, sines"]),
    "sines without frequencies": ('[trajectory]\ntype = "sines"\namplitudes = [[0.1]]\n',
                                  ["trajectory.frequencies:", "missing"]),
    "non-numeric amplitude": ('[trajectory]\ntype = "sines"\namplitudes = [["a"]]\n'
                              'frequencies = [[1.0]]\n', ["trajectory.amplitudes[0][0]:"]),
    "unknown disturbance": ('[[disturbances]]\ntype = "coulomb"\njoints = [0]\n',
                            ["disturbances[0].type:", "lugre, viscous-coulomb"]),
    "disturbance without joints": ('[[disturbances]]\ntype = "lugre"\n',
                                   ["disturbances[0].joints:", "is missing"]),
    "disturbance bad key": ('[[disturbances]]\ntype = "lugre"\njoints = ["cart"]\nsigma = 1.0\n',
                            ["disturbances[0].sigma:", "did you mean"]),
    "disturbance negative": ('[[disturbances]]\ntype = "lugre"\njoints = ["cart"]\nFc = -1.0\n',
                             ["disturbances[0].Fc:", ">= 0"]),
    "two model kinds": ('[model]\nmass_scale = 1.2\n[model.parameters]\nM = 1.0\n',
                        ["model:", "one of parameters, urdf, mass_scale"]),
    "bad mass scale": ('[model]\nmass_scale = 0.0\n', ["model.mass_scale:", "> 0"]),
    "plant parameter typo": ('[model.parameters]\nMM = 1.0\n', ["model.parameters.MM:"]),
    "parameters on another robot": ('[robot]\nname = "ur5"\n[robot.parameters]\nM = 1.0\n',
                                    ["robot.parameters:", "cart_beam_hamper"]),
    "invalid toml": ('duration = = 3\n', ["invalid TOML"]),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_validation_messages_name_file_and_key(case, tmp_path):
    text, expected = CASES[case]
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ScenarioFileError) as info:
        load_scenario(path)
    message = str(info.value)
    assert str(path) in message
    for fragment in expected:
        assert fragment in message, (fragment, message)


def test_missing_file():
    with pytest.raises(ScenarioFileError, match="not found"):
        load_scenario("/nonexistent/dir/s.toml")


def test_scenario_from_dict_names_its_source():
    with pytest.raises(ScenarioFileError, match="^command line: dt: must be > 0"):
        scenario_from_dict({"dt": -1.0}, source="command line")
    assert isinstance(ScenarioFileError("x"), ValueError)


def test_module_docstring_example_is_a_valid_scenario():
    import adaptive_rfpt.scenarios.toml_io as module

    block = module.__doc__.split("::\n\n", 1)[1].split("\n\nRelative", 1)[0]
    s = loads_scenario("\n".join(line[4:] for line in block.splitlines()), source="docstring")
    assert (s.name, s.robot["name"], s.model, s.trajectory) == (
        "my-run", "ur5", {"mass_scale": 1.5}, {"type": "excitation"})
    assert s.disturbances == [{"type": "lugre", "joints": ["elbow_joint"], "Fc": 3.0}]
