"""Physically consistent adaptation in the compiled cycle (docs/method.md §16): the
estimate never leaves the cone of physical bodies, the natural law's Lyapunov
function does not increase, and the diagnostics in the metadata."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_rfpt.dynamics.physical_space import link_min_eigenvalues
from adaptive_rfpt.dynamics.pseudo_inertia import pseudo_inertia_of_link
from adaptive_rfpt.scenarios import get_scenario

#: A deliberately bad start: link masses 0.1-10x, second moments ±60 %, centres
#: of mass 10 cm off.
BAD_MODEL = {"perturbation": {"mass_range": [0.1, 10.0], "sigma": 0.6, "com_sigma": 0.1,
                              "seed": 11}}


def _ur5(controller: str, space: str = "log-cholesky", **changes):
    changes.setdefault("model", BAD_MODEL)
    return get_scenario("ur5").replace(controller=controller, parameter_space=space, **changes)


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["modified-slotine-li-rfpt", "natural-slotine-li-rfpt"])
def test_a_long_run_from_a_bad_start_never_leaves_the_cone(controller):
    """10 s on the ur5 with a fast tuning: every link's J^ ≻ 0 at every logged row
    (every 1 ms), and H^ ≻ 0 at the 200 diagnostic rows; the same start and gains in
    the full space (no parametrization) do leave the cone."""
    gains = dict(get_scenario("ur5").gains, alpha=20.0, gamma=0.05)
    result = _ur5(controller, duration=10.0, gains=gains).run()
    assert result.status == "completed"
    space_report = result.metadata["physical_consistency"]
    assert space_report["links_consistent"] and space_report["H_hat_definite"]
    columns = np.arange(0, 60, 10)
    eig = link_min_eigenvalues(result.theta_hat, columns)
    assert eig.shape == (10000, 6) and np.all(eig > 0.0)
    assert np.ptp(result.theta_hat, axis=0).max() > 1.0  # the estimate did move
    if controller.startswith("modified"):
        free = _ur5(controller, "full", duration=2.0, gains=gains).run()
        assert np.min(link_min_eigenvalues(free.theta_hat, columns)) < 0.0


def _divergence(phi, phi_hat):
    """D(J ‖ Ĵ) = log det Ĵ − log det J + tr(Ĵ⁻¹ J) − 4."""
    J, J_hat = np.empty((4, 4)), np.empty((4, 4))
    pseudo_inertia_of_link(phi, J)
    pseudo_inertia_of_link(phi_hat, J_hat)
    return (np.linalg.slogdet(J_hat)[1] - np.linalg.slogdet(J)[1]
            + np.trace(np.linalg.solve(J_hat, J)) - 4.0)


def test_the_natural_laws_lyapunov_function_does_not_increase():
    """V = ½ SᵀH S + Σ γ D(J_i ‖ Ĵ_i) along 0.5 s of the ur5 without disturbance or
    saturation (explicit Euler, δt = 1e-4 s, every cycle logged): no cycle raises V
    by more than 1e-6 V_0 (integration error: the largest increase measured is
    3e-8 V_0), and V_k − V_0 equals −Σ δt Sᵀ K_D S to 1e-3 of the dissipation (measured:
    7e-5)."""
    gamma = 2.0
    scenario = _ur5("natural-slotine-li", saturation=False, duration=0.5, log_every=1,
                    gains=dict(get_scenario("ur5").gains, gamma=gamma),
                    model={"perturbation": {"mass_range": [0.3, 3.0], "sigma": 0.3,
                                            "com_sigma": 0.03, "seed": 5}})
    built = scenario.build()
    result = built.run()
    K_D, dyn = built.controller.K_D, built.plant.dynamics
    truth = np.asarray(result.metadata["theta_true"])
    columns = built.controller.space.physical_blocks().link_columns
    V = np.array([
        0.5 * S @ dyn.inertia(q) @ S
        + sum(gamma * _divergence(truth[c:c + 10], theta[c:c + 10]) for c in columns)
        for S, q, theta in zip(result.S, result.q, result.theta_hat, strict=True)])
    increments = np.diff(V)
    assert increments.max() <= 1e-6 * V[0], increments.max() / V[0]
    dissipated = np.concatenate([[0.0], np.cumsum([1e-4 * S @ K_D @ S for S in result.S[:-1]])])
    assert dissipated[-1] > 0.01
    np.testing.assert_allclose(V - V[0], -dissipated, rtol=0, atol=1e-3 * dissipated[-1])


def test_the_metadata_reports_consistency_and_the_fixed_links():
    """The paper plant in the log-cholesky space: the beam fixed, the hamper's flat
    disc moved inside the cone and reported as reachable only in the limit."""
    scenario = get_scenario("paper-nominal").replace(
        parameter_space="log-cholesky", duration=0.2,
        model={"parameters": {"M": 60.0, "m": 20.0, "theta": 50.0}})
    result = scenario.run()
    report = result.metadata["physical_consistency"]
    assert report["links_consistent"] is True and report["H_hat_definite"] is True
    assert report["rows"] == 200 and report["singular_true_links"] == ["hamper"]
    assert set(report["min_eig_J_hat"]) == {"cart", "hamper"}
    p = report["parametrization"]
    assert p["kind"] == "log-cholesky" and p["fixed_links"] == ["beam"]
    assert p["moved_inside"] == ["hamper"]
    beam = [i for i, name in enumerate(result.parameter_names) if name.startswith("beam.")]
    assert np.all(result.theta_hat[:, beam] == 0.0)
    assert "safeguard" not in result.metadata  # not added for physical adaptation
    base = get_scenario("ur5").replace(duration=0.05).run().metadata["physical_consistency"]
    assert base["links_consistent"] is None and base["min_eig_H_hat"] > 0


def test_the_natural_law_learns_rotor_armature_as_free_columns():
    """talos_arm's default space carries its rotors (docs/method.md §15); in the
    log-cholesky space they are free columns of the natural law (§16): the run
    tracks, every link stays physical, the armature estimates move, and at the rate
    1/Γ: Γ = 0.01 moves them about 100 times as far as Γ = 1 in the same second
    (measured: 93-177 times); the builder warns that they are not kept physical."""
    from adaptive_rfpt.scenarios import robot_scenario
    from adaptive_rfpt.scenarios.builder import FreeArmatureWarning

    scenario = robot_scenario("talos_arm").replace(
        controller="natural-slotine-li-rfpt", parameter_space="log-cholesky",
        model={"mass_scale": 1.5}, duration=1.0, log_every=10)
    with pytest.warns(FreeArmatureWarning, match="6 armature columns"):
        result = scenario.run()
    assert result.status == "completed"
    armature = [i for i, name in enumerate(result.parameter_names) if name.endswith(".I_a")]
    assert len(armature) == 6
    report = result.metadata["physical_consistency"]
    assert report["links_consistent"] and report["H_hat_definite"]
    assert np.max(result.max_abs_error(0.3)) < 1e-2
    moved = np.ptp(result.theta_hat[:, armature], axis=0)
    assert np.all(moved > 1e-6) and moved.max() > 1e-4, moved
    with pytest.warns(FreeArmatureWarning):
        fast = scenario.replace(gains=dict(scenario.gains, Gamma=0.01)).run()
    ratio = np.ptp(fast.theta_hat[:, armature], axis=0) / moved
    assert np.all((ratio > 30.0) & (ratio < 300.0)), ratio


def test_the_full_space_checks_every_link_and_allows_singular_ones():
    """Outside the log-cholesky space the massless beam's estimate moves too: the
    paper plant in the full space reports it (its mass goes negative within 0.2 s),
    and a fixed model whose beam and hamper are singular (J = 0, a flat disc) is
    consistent, those links reported as singular starts."""
    tuned = get_scenario("paper-nominal").replace(parameter_space="full", duration=0.2).run()
    report = tuned.metadata["physical_consistency"]
    assert set(report["min_eig_J_hat"]) == {"cart", "beam", "hamper"}
    assert report["min_eig_J_hat"]["beam"] < -0.5 and report["links_consistent"] is False
    fixed = get_scenario("paper-nominal").replace(
        parameter_space="full", controller="computed-torque", duration=0.05).run()
    report = fixed.metadata["physical_consistency"]
    assert report["links_consistent"] is True
    assert report["min_eig_J_hat"]["beam"] == 0.0 and report["min_eig_J_hat"]["hamper"] == 0.0
    assert report["singular_start_links"] == ["beam", "hamper"]


def test_a_full_space_with_armature_gets_a_link_report():
    result = get_scenario("ur5").replace(
        duration=0.02, parameter_space={"kind": "full", "armature": "all"}).run()
    report = result.metadata["physical_consistency"]
    assert len(report["min_eig_J_hat"]) == 6 and report["links_consistent"] is True
