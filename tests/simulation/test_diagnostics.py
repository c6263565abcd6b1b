"""The torque-prediction error of a run's estimate (simulation/diagnostics.py)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from adaptive_rfpt.dynamics.parameter_spaces import random_states
from adaptive_rfpt.scenarios import get_scenario
from adaptive_rfpt.simulation.diagnostics import (
    PREDICTION_ROWS,
    PREDICTION_STATES,
    prediction_regressor,
    torque_prediction_error,
)


@pytest.fixture(scope="module")
def ur5_run():
    built = get_scenario("ur5").replace(duration=0.05, log_every=10).build()
    return built, built.run()


def test_the_start_of_a_scaled_model_predicts_half_too_much(ur5_run):
    built, result = ur5_run
    report = torque_prediction_error(result, built.controller.space, times=[0.0])
    # mass_scale 1.5 scales every base parameter by 1.5: the torque is 1.5x the truth
    np.testing.assert_allclose(report["error"], [0.5], rtol=1e-9)


def test_the_error_is_that_of_the_plants_own_torque(ur5_run):
    built, result = ur5_run
    space = built.controller.space
    report = torque_prediction_error(result, space, times=[result.t[-1]])
    states = random_states(space.dynamics, PREDICTION_STATES, seed=report["seed"])
    true = np.concatenate([built.plant.dynamics.inverse_dynamics(*s) for s in states])
    predicted = np.concatenate([space.regressor(*s) @ result.theta_hat[-1] for s in states])
    expected = np.linalg.norm(predicted - true) / np.linalg.norm(true)
    np.testing.assert_allclose(report["error"], [expected], rtol=1e-6)
    assert 0.3 < expected < 0.5  # it learns, slowly


def test_the_true_estimate_predicts_exactly_and_unknown_truth_gives_none(ur5_run):
    built, result = ur5_run
    space = built.controller.space
    exact = dataclasses.replace(result, theta_hat=np.tile(result.theta_true,
                                                          (len(result.t), 1)))
    W = prediction_regressor(space, 20, seed=3)
    report = torque_prediction_error(exact, space, regressor=W)
    np.testing.assert_allclose(report["error"], 0.0, atol=1e-14)
    unknown = dataclasses.replace(result, metadata={})
    assert torque_prediction_error(unknown, space) is None


def test_a_built_run_carries_it_at_a_few_dozen_rows(ur5_run):
    _, result = ur5_run
    data = result.metadata["torque_prediction"]
    assert len(data["t"]) == min(PREDICTION_ROWS, len(result.t)) == len(data["error"])
    assert data["t"][-1] == result.t[-1] and data["states"] == PREDICTION_STATES
    assert np.all(np.diff(data["error"]) < 0)  # the estimate improves over 50 ms
