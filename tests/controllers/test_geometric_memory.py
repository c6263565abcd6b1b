"""The Gram-Schmidt law's memory of data (docs/method.md §8): the projection of the
stack, its settings, its state in the result's metadata, and what it does on the ur5."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adaptive_rfpt.controllers import GainError, GeometricTuning
from adaptive_rfpt.controllers.tuning import memory_offer, memory_rows, memory_step
from adaptive_rfpt.scenarios import Scenario, ScenarioError, get_scenario
from adaptive_rfpt.scenarios.toml_io import scenario_to_toml

MODIFIED = "modified-slotine-li-rfpt"


def _law_with_samples(rng, samples, *, n=2, dim=5, **settings):
    """A geometric law with a memory, the samples ``(Z_j, Q_j = Z_j Θ)`` offered (one per
    cycle: select_every = 1); returns the law, Θ, Θ^ and the stacked rows."""
    law = GeometricTuning(epsilon=1e-14, history=4, select_every=1, **settings)
    theta_true = rng.uniform(1.0, 10.0, dim)
    theta = theta_true * rng.uniform(0.5, 2.0, dim)
    law.reset(theta, n)
    rows = []
    for _ in range(samples):
        Z = rng.standard_normal((n, dim))
        assert memory_offer(law.settings, law.kernel_data, Z, Z @ theta_true)
        rows.append(Z)
    return law, theta_true, theta, np.vstack(rows)


def _project(law, theta, dt):
    """The memory's projection of the law's rows into ``parameters['rate']`` (from 0)."""
    law.parameters["rate"] = 0.0
    memory_rows(law.settings, law.kernel_data)
    memory_step(law.settings, law.kernel_data, theta, dt)


@pytest.mark.parametrize("scaling", [False, True])
def test_a_full_stack_is_projected_exactly_at_the_step_of_its_period(rng, scaling):
    """Three samples of two rows in five parameters: the projection of the stack is
    Θ − Θ^ itself, taken at (1 − exp(−α h)) / δt, h = select_every δt (with scaling too:
    an exact solution does not depend on the coordinates)."""
    law, theta_true, theta, _ = _law_with_samples(rng, 3, alpha=20.0, scaling=scaling)
    dt = 1e-3
    _project(law, theta, dt)
    factor = -math.expm1(-20.0 * dt) / dt
    np.testing.assert_allclose(law.parameters["rate"], factor * (theta_true - theta),
                               rtol=1e-8, atol=1e-10)
    summary = law.summary()
    assert summary["count"] == 3 and summary["stack_kept"] == 3
    assert summary["stack_full_rank"] and summary["memory_steps"] == 1


def test_a_stack_short_of_full_rank_projects_on_its_span(rng):
    law, theta_true, theta, rows = _law_with_samples(rng, 2, alpha=1e6)
    dt = 1e-4
    _project(law, theta, dt)  # α h = 100: the full step
    projector = np.linalg.pinv(rows) @ rows
    np.testing.assert_allclose(dt * law.parameters["rate"], projector @ (theta_true - theta),
                               rtol=1e-8, atol=1e-10)
    assert not law.summary()["stack_full_rank"]


def test_a_sample_that_is_not_finite_is_not_kept(rng):
    law, theta_true, theta, _ = _law_with_samples(rng, 3, alpha=1.0)
    A = law.memory["A"].copy()
    Z = rng.standard_normal((2, 5))
    Z[1, 3] = np.nan
    assert memory_offer(law.settings, law.kernel_data, Z, Z[:, 0])  # due: the step runs
    np.testing.assert_array_equal(law.memory["A"], A)
    summary = law.summary()
    assert summary["refused"] == 1 and summary["count"] == 3 and summary["stack_full_rank"]
    _project(law, theta, 1e-3)
    assert np.all(np.isfinite(law.parameters["rate"]))


def test_without_a_memory_nothing_is_offered_or_counted(rng):
    law = GeometricTuning()
    law.reset(np.ones(5), 2)
    Z = rng.standard_normal((2, 5))
    assert not memory_offer(law.settings, law.kernel_data, Z, np.ones(2))
    assert law.memory["state"][0]["cycle"] == 0 and law.summary_key is None
    with_memory = GeometricTuning(history=4)
    with_memory.reset(np.ones(5), 2)
    with pytest.raises(TypeError, match="RobotController"):
        with_memory.step(np.ones(5), Y=None, S=None, Z=Z, tau=np.ones(2))


@pytest.mark.parametrize("gains, match", [
    ({"history": -1}, r"gains\.history: must be >= 0, got -1"),
    ({"history": 5000}, r"gains\.history: must be <= 4096, got 5000"),
    ({"select_every": 0}, r"gains\.select_every: must be >= 1, got 0"),
    ({"history": 1.5}, r"gains\.history: must be a whole number"),
])
def test_bad_memory_settings_are_scenario_errors_naming_the_key_and_the_range(gains, match):
    with pytest.raises(ScenarioError, match=match):
        Scenario.from_dict({"name": "x", "controller": MODIFIED, "gains": gains})


def test_bad_memory_settings_of_the_law():
    with pytest.raises(GainError, match=r"geometric tuning\.select_every: must be >= 1"):
        GeometricTuning(select_every=0)
    with pytest.raises(GainError, match=r"geometric tuning\.history: must be >= 0"):
        GeometricTuning(history=-1)


def test_in_the_log_cholesky_coordinates_the_kept_rows_are_pulled_back():
    """ur5, log-cholesky space, 0.5 s: the torque predicted on 200 random states is
    18.6 % off with history = 16 (pulled back at the current η), 30.6 % without, and
    every link's estimate stays a physical body."""
    sc = get_scenario("ur5").replace(duration=0.5, parameter_space="log-cholesky")
    results = {h: sc.replace(gains={**sc.gains, "history": h}).build().run() for h in (16, 0)}
    torque = {h: r.metadata["torque_prediction"]["error"][-1] for h, r in results.items()}
    assert torque[16] <= 0.23 and torque[0] >= 0.27
    assert results[16].metadata["physical_consistency"]["links_consistent"]
    memory = results[16].metadata["geometric_memory"]
    assert memory["count"] == 16 and memory["memory_steps"] == 25
    assert not memory["stack_full_rank"]  # 10 parameters per link: never identifiable


def test_a_written_scenario_comments_the_memory_of_its_own_law():
    sc = get_scenario("ur5")
    text = scenario_to_toml(sc.replace(gains={**sc.gains, "history": 16}))
    assert "history = 16  # samples (Z_j, Q_j) of the memory of data (0: off); default 0" \
        in text


@pytest.mark.slow
def test_the_memory_brings_the_ur5_parameter_error_down():
    """ur5's built-in scenario, 5 s: without the memory the base-parameter error is
    28 % at 5 s (measured 0.281); with history = 16 it is 0.2 % (measured 0.00212),
    with max |e| after 1 s 5.8e-5 rad against 4.9e-4."""
    sc = get_scenario("ur5").replace(duration=5.0)
    results = {h: sc.replace(gains={**sc.gains, "history": h}).build().run() for h in (16, 0)}
    errors = {h: r.parameter_error()[-1] for h, r in results.items()}
    assert errors[0] >= 0.2
    assert errors[16] <= 0.01
    late = {h: np.abs(r.e[r.t >= 1.0]).max() for h, r in results.items()}
    assert late[16] <= 0.5 * late[0]
    memory = results[16].metadata["geometric_memory"]
    assert memory["count"] == 16 and memory["stack_full_rank"]
    assert memory["cycle"] == 50000 and memory["memory_steps"] == 250
    assert memory["stack_kept"] >= 16
    assert "geometric_memory" not in results[0].metadata
