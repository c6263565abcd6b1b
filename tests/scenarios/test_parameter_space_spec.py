"""Scenarios' parameter spaces with joint columns (docs/method.md §15): the schema,
the true values (the plant's armature and friction) and the initial estimate."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_rfpt.disturbances import LuGreFriction, ViscousCoulombFriction
from adaptive_rfpt.scenarios import ARM_GAINS, Scenario, ScenarioError, get_scenario
from adaptive_rfpt.scenarios.builder import friction_parameters
from adaptive_rfpt.scenarios.paths import set_path

CART_FRICTION = {"kind": "paper", "viscous": ["cart"], "coulomb": ["cart"]}


def test_a_space_is_a_name_or_a_table():
    assert Scenario(name="x", parameter_space="base").parameter_space == "base"
    assert Scenario(name="x", parameter_space={"kind": "base"}).parameter_space == "base"
    table = {"kind": "base", "armature": "all", "viscous": ["cart", 1], "coulomb": "none",
             "offset": [], "coulomb_scale": 0.01}
    s = Scenario(name="x", parameter_space=table)
    assert s.parameter_space == table
    assert Scenario.from_dict(s.to_dict()) == s
    # auto inside a table is chosen by robot, as the name is
    auto = Scenario(name="y", robot={"name": "ur5"}, parameter_space={"kind": "auto",
                                                                      "viscous": "all"})
    assert auto.parameter_space == {"kind": "base", "viscous": "all"}


@pytest.mark.parametrize("space, message", [
    ({"kind": "base", "viscous": "auto"}, r"parameter_space\.viscous: is 'auto'"),
    ({"kind": "base", "armature": "some"}, r"parameter_space\.armature: is 'some'"),
    ({"kind": "base", "coulomb": 3}, r"parameter_space\.coulomb: must be 'all', 'none' or an "
                                     "array of joint names"),
    ({"kind": "base", "offset": [1.5]}, r"parameter_space\.offset: must be a non-empty array"),
    ({"kind": "base", "coulomb_scale": 0}, r"parameter_space\.coulomb_scale: must be > 0"),
    ({"kind": "base", "friction": "all"}, r"parameter_space\.friction: unknown key; the keys "
                                         "of parameter_space are kind, armature, viscous"),
    ({"viscous": "all"}, r"parameter_space\.kind: is missing: one of full, split-gravity"),
])
def test_bad_space_tables_name_their_key(space, message):
    with pytest.raises(ScenarioError, match=message):
        Scenario(name="x", parameter_space=space)


def test_an_unknown_joint_is_reported_when_built():
    with pytest.raises(ScenarioError, match=r"parameter_space: .*unknown joint 'wheel'"):
        get_scenario("paper-lugre").replace(
            parameter_space={"kind": "paper", "viscous": ["wheel"]}).build()


def test_a_setting_turns_a_space_name_into_a_table():
    data = get_scenario("paper-lugre").to_dict()
    set_path(data, "parameter_space.viscous", ["cart"])
    assert data["parameter_space"] == {"kind": "paper", "viscous": ["cart"]}
    set_path(data, "parameter_space.kind", "paper")
    assert Scenario.from_dict(data).parameter_space == {"kind": "paper", "viscous": ["cart"]}


def test_true_values_hold_the_lugre_equivalents_and_the_estimate_starts_at_zero():
    built = get_scenario("paper-lugre").replace(parameter_space=CART_FRICTION).build()
    space = built.controller.space
    assert space.names[-2:] == ["cart.F_v", "cart.F_c"]
    np.testing.assert_allclose(built.theta_true, [20.0, 60.0, 20.0, 40.0, 200.0, 0.4, 10.0],
                               rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(built.controller.theta0[:5], [50.0, 175.0, 50.0, 80.0, 400.0],
                               rtol=1e-10)
    np.testing.assert_array_equal(built.controller.theta0[5:], 0.0)


def test_true_values_of_viscous_coulomb_friction_are_exact():
    scenario = get_scenario("paper-nominal").replace(
        parameter_space=CART_FRICTION,
        disturbances=[{"type": "viscous-coulomb", "joints": ["cart"], "viscous": 2.0,
                       "coulomb": 3.0}],
        model={"theta": [50.0, 175.0, 50.0, 80.0, 400.0, 1.0, 1.0]})
    built = scenario.build()
    np.testing.assert_allclose(built.theta_true[5:], [2.0, 3.0], rtol=1e-12)
    np.testing.assert_array_equal(built.controller.theta0[5:], [1.0, 1.0])
    with pytest.raises(ScenarioError, match=r"model\.theta: has 5 values, the 'paper' space "
                                            "needs 7"):
        scenario.replace(model={"theta": [50.0, 175.0, 50.0, 80.0, 400.0]}).build()


def test_friction_models_on_one_joint_add_up():
    models = [LuGreFriction([0], sigma2=0.4, Fc=10.0), ViscousCoulombFriction([0, 2], 1.0, 2.0)]
    assert friction_parameters(models, ["cart", "beam", "hamper"]) == {
        "cart.F_v": 1.4, "cart.F_c": 12.0, "hamper.F_v": 1.0, "hamper.F_c": 2.0}


def test_the_model_s_armature_is_scaled_like_its_masses():
    """talos_arm: the plant's armature 0.1 on six joints is in Θ (default: armature
    columns where the URDF has armature); the 1.5x model starts at 0.15."""
    built = Scenario(name="t", robot={"name": "talos_arm"}, model={"mass_scale": 1.5},
                     gains=dict(ARM_GAINS), trajectory={"type": "excitation"}, duration=0.01,
                     parameter_space="full").build()
    space = built.controller.space
    assert space.names[-6:] == [f"arm_left_{i}_joint.I_a" for i in range(2, 8)]
    np.testing.assert_array_equal(built.theta_true[-6:], 0.1)
    np.testing.assert_allclose(built.controller.theta0[-6:], 0.15, rtol=1e-15)
    np.testing.assert_allclose(built.controller.theta0[:-6], 1.5 * built.theta_true[:-6],
                               rtol=1e-14, atol=1e-15)
