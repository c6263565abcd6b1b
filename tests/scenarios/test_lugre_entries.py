"""A scenario's LuGre entry: the bristle update it asks for, and values scaled to the joint
on a robot other than the paper's plant (docs/method.md §10)."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_rfpt.cli.overrides import parse_friction
from adaptive_rfpt.disturbances import LuGreFriction, scaled_lugre
from adaptive_rfpt.dynamics import RigidBodyDynamics
from adaptive_rfpt.scenarios import Scenario, ScenarioError, get_scenario, robot_scenario
from adaptive_rfpt.scenarios.builtin import UR5_LUGRE

SO101 = {"name": "so101", "fix_base": True}


def _lugre(built) -> list[LuGreFriction]:
    return [f for f in built.plant.friction if isinstance(f, LuGreFriction)]


@pytest.mark.parametrize("name", ["paper-lugre", "paper-lugre-rfpt", "paper-lugre-friction"])
def test_the_paper_scenarios_keep_the_papers_values_and_explicit_update(name):
    (model,) = _lugre(get_scenario(name).build())
    assert model == LuGreFriction([0])  # the paper's values, step 0: explicit


def test_another_robot_gets_the_exact_update_and_keeps_given_values():
    (model,) = _lugre(get_scenario("ur5-lugre").build())
    assert model.step == 1e-4
    assert (model.sigma0, model.sigma1, model.Fc) == (UR5_LUGRE["sigma0"],
                                                       UR5_LUGRE["sigma1"], UR5_LUGRE["Fc"])
    cart = Scenario(name="cart", disturbances=parse_friction("lugre:cart"), duration=0.01)
    assert _lugre(cart.build())[0].step == 1e-4  # not a paper scenario: exact


def test_so101_with_lugre_defaults_is_scaled_to_the_joint_and_tracks():
    # adaptive-rfpt run --robot so101 --fix-base --friction lugre:shoulder_lift,elbow_flex
    scenario = robot_scenario("so101", duration=0.05).replace(
        robot=SO101, disturbances=parse_friction("lugre:shoulder_lift,elbow_flex"))
    built = scenario.build()
    models = _lugre(built)
    robot = built.robot
    mobility = np.diag(np.linalg.inv(RigidBodyDynamics(robot).inertia(robot.neutral())))
    for model, j in zip(models, (1, 2), strict=True):
        expected = scaled_lugre(j, robot.effort_limits[j], mobility[j], 1e-4, step=1e-4)
        assert model == expected
        np.testing.assert_allclose(model.Fc, 0.02 * robot.effort_limits[j], rtol=1e-12)
    result = built.run()  # the paper's values diverge here within 0.4 ms
    assert result.status == "completed"
    assert np.max(result.max_abs_error(0.01)) < 1e-2


def test_the_bristle_update_is_a_checked_choice():
    assert parse_friction("lugre:cart:bristle=explicit,Fc=5") == [
        {"type": "lugre", "joints": ["cart"], "bristle": "explicit", "Fc": 5.0}]
    with pytest.raises(ScenarioError, match="bristle.*'implicit'.*exact, explicit"):
        Scenario(name="bad", disturbances=[{"type": "lugre", "joints": ["cart"],
                                            "bristle": "implicit"}]).build()
    with pytest.raises(ScenarioError, match="step"):
        Scenario(name="bad", disturbances=[{"type": "lugre", "joints": ["cart"],
                                            "step": 1e-4}]).build()
