"""The scenario schema: one typed tree, checked once, that round-trips; the
builder's relative gain; dotted paths and ``--set`` values."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from adaptive_rfpt.scenarios import (
    BUILTIN_SCENARIOS,
    FIELDS,
    Scenario,
    ScenarioError,
    ScenarioSpec,
    get_scenario,
    relative_gain,
    safe_name,
)
from adaptive_rfpt.scenarios.paths import PathError, parse_setting, set_path


def test_the_typed_spec_has_every_field_of_the_scenario():
    assert set(ScenarioSpec.__dataclass_fields__) - {"where"} >= set(FIELDS) - {"gains"}
    assert list(get_scenario("ur5").spec.to_data()) == list(FIELDS)


@pytest.mark.parametrize("name", sorted(BUILTIN_SCENARIOS))
def test_plain_data_round_trips_through_the_spec(name):
    scenario = get_scenario(name)
    assert Scenario.from_dict(scenario.to_dict()) == scenario
    assert scenario.spec.to_data() == scenario.to_dict()
    assert scenario.replace(duration=1.0).duration == 1.0 and scenario.duration != 1.0


def test_a_scenario_is_checked_when_it_is_made():
    with pytest.raises(ScenarioError, match=r"^scenario 'x': gains\.K_D: must be > 0 "
                       r"\[N m s/rad or N s/m\], got -1$"):
        Scenario(name="x", gains={"K_D": -1})
    with pytest.raises(ScenarioError, match="my.toml: controller: is 'pid'"):
        Scenario.from_dict({"name": "x", "controller": "pid"}, source="my.toml")
    with pytest.raises(dataclasses.FrozenInstanceError):
        get_scenario("ur5").duration = 1.0  # changes go through replace()


def test_switches_and_shorthands_are_normalised():
    s = Scenario(name="x", safeguard=True, sensor=None, rfpt_monitor=None, events=None,
                 initial_state=None, parameter_space={"kind": "full"})
    assert s.safeguard == {"relative": 0.1, "every": 10} and s.sensor is False
    assert s.rfpt_monitor == {} and s.events == [] and s.initial_state == "reference"
    assert s.parameter_space == "full"  # the table form of a space (room for options)
    assert Scenario(name="y", robot={"name": "ur5"}).parameter_space == "base"


def test_names_are_folder_names():
    assert safe_name("my run (2).toml") == "my-run-2-.toml"
    assert safe_name("../../etc/passwd") == "etc-passwd"
    for bad in ("../x", "/abs", ".hidden", "a/b", ""):
        with pytest.raises(ScenarioError, match="name"):
            Scenario(name=bad)


class _QuadraticSpace:
    """A stand-in space whose model inertia is the matrix ``H`` (Z ddq = H ddq)."""

    def __init__(self, H):
        self.H = np.asarray(H, dtype=float)

    def regressor(self, q, dq, ddq):
        return np.diag(self.H @ ddq)  # Z @ ones = H ddq


def test_relative_gain_keeps_a_positive_definite_but_badly_conditioned_inertia():
    H = np.array([[1e-6, 0.0], [0.0, 1.0]])  # tiny finger link next to an arm joint
    K = relative_gain(200.0, _QuadraticSpace(H), np.ones(2), np.zeros(2))
    np.testing.assert_allclose(K, 200.0 * H, rtol=1e-12, atol=1e-18)


def test_relative_gain_floors_only_eigenvalues_that_are_not_positive():
    H = np.array([[-0.5, 0.0], [0.0, 2.0]])
    K = relative_gain(10.0, _QuadraticSpace(H), np.ones(2), np.zeros(2))
    np.testing.assert_allclose(K, 10.0 * np.diag([2e-3, 2.0]), rtol=1e-12)
    near_zero = relative_gain(1.0, _QuadraticSpace(np.diag([1e-12, 1.0])), np.ones(2),
                              np.zeros(2))
    np.testing.assert_allclose(np.diag(near_zero), [1e-3, 1.0], rtol=1e-12)


@pytest.mark.parametrize("text, expected", [
    ("gains.Lambda=5", ("gains.Lambda", 5)),
    ("dt = 2e-4", ("dt", 2e-4)),
    ("initial_state.q=[0, 0.1, 0]", ("initial_state.q", [0, 0.1, 0])),
    ("gains.K_D={ relative = 200.0 }", ("gains.K_D", {"relative": 200.0})),
    ("controller=slotine-li", ("controller", "slotine-li")),
    ('description="a b"', ("description", "a b")),
    ("saturation=false", ("saturation", False)),
    ("gains.K_c=-inf", ("gains.K_c", -math.inf)),
])
def test_set_values_are_toml(text, expected):
    assert parse_setting(text) == expected


@pytest.mark.parametrize("text, message", [
    ("gains.Lambda", "is not PATH=VALUE"),
    ("gain.Lambda=5", "did you mean 'gains'"),
    ("gains..Lambda=5", "empty component"),
    ("gains.Lambda=[1,", "not a TOML value"),
])
def test_bad_settings(text, message):
    with pytest.raises(PathError, match=message):
        parse_setting(text)


def test_setting_a_model_kind_replaces_the_others():
    data = get_scenario("paper-nominal").to_dict()
    set_path(data, "model.mass_scale", 1.2)
    assert data["model"] == {"mass_scale": 1.2}
    set_path(data, "initial_state.q", [0.0, 0.1, 0.0])
    assert Scenario.from_dict(data).initial_state["q"] == [0.0, 0.1, 0.0]


def test_physical_adaptation_in_scenarios():
    """The natural controllers choose the log-cholesky space for ``auto``; the
    log-cholesky space takes no safeguard; a mass_range perturbation is checked."""
    natural = Scenario(name="x", robot={"name": "ur5"}, controller="natural-slotine-li",
                       gains={"gamma": 2.0}, trajectory={"type": "excitation"})
    assert natural.parameter_space == "log-cholesky"
    built = natural.build()
    assert built.controller.safeguard is None and natural.safeguard  # on, but not added
    assert built.controller.tuning.gamma == 2.0
    lc = get_scenario("ur5").replace(parameter_space="log-cholesky").build()
    assert lc.controller.safeguard is None
    assert get_scenario("ur5").build().controller.safeguard is not None
    with pytest.raises(ScenarioError, match=r"gains\.gamma: must be > 0"):
        Scenario(name="x", controller="natural-slotine-li", gains={"gamma": 0.0})
    with pytest.raises(ScenarioError, match="mass_range: must be 2 numbers"):
        Scenario(name="x", model={"perturbation": {"mass_range": [1.0], "seed": 1}})
    with pytest.raises(ScenarioError, match="low <= high"):
        Scenario(name="x", model={"perturbation": {"mass_range": [2.0, 1.0], "seed": 1}})
