"""Perturbed models: the Θ they give, physical validity, reproducibility."""

import numpy as np
import pytest

from adaptive_rfpt.dynamics import BaseSpace, FullSpace, RigidBodyDynamics
from adaptive_rfpt.robots import CartBeamHamperParameters, cart_beam_hamper_urdf
from adaptive_rfpt.robots.perturbation import (
    inertia_is_consistent,
    perturbed,
    perturbed_from_spec,
    physically_consistent,
)
from adaptive_rfpt.scenarios import Scenario


def _full(robot):
    return RigidBodyDynamics(robot).inertial_parameters()


def test_mass_scale_scales_full_and_base_parameters(ur5_robot, ur5_dyn):
    f = 1.5
    model = RigidBodyDynamics(perturbed(ur5_robot, mass_scale=f))
    full = FullSpace(ur5_dyn)
    np.testing.assert_allclose(full.parameters_of(model), f * full.true_parameters(), rtol=1e-12)
    base = BaseSpace(full)
    np.testing.assert_allclose(
        base.parameters_of(model), f * base.true_parameters(), rtol=1e-8, atol=1e-10
    )


def test_com_shift_moves_first_moments(ur5_robot):
    shift = np.array([0.01, -0.02, 0.03])
    phi0 = _full(ur5_robot).reshape(-1, 10)
    phi = _full(perturbed(ur5_robot, com_shift=shift)).reshape(-1, 10)
    np.testing.assert_allclose(phi[:, 0], phi0[:, 0])  # masses unchanged
    np.testing.assert_allclose(phi[:, 1:4], phi0[:, 1:4] + phi0[:, :1] * shift, atol=1e-12)


def test_com_shift_per_joint_and_fraction(ur5_robot):
    name = ur5_robot.joint_names[2]
    phi0 = _full(ur5_robot).reshape(-1, 10)
    phi = _full(perturbed(ur5_robot, com_shift={name: [0.0, 0.0, 0.05]})).reshape(-1, 10)
    changed = np.flatnonzero(np.any(np.abs(phi - phi0) > 1e-12, axis=1))
    assert changed.tolist() == [2]
    phi = _full(perturbed(ur5_robot, com_shift_fraction=0.2)).reshape(-1, 10)
    np.testing.assert_allclose(phi[:, 1:4], 1.2 * phi0[:, 1:4], atol=1e-12)


def test_random_perturbation_is_seeded_and_physical():
    from adaptive_rfpt.robots import STANDARD_ARMS, load_robot

    for name in STANDARD_ARMS[:3]:
        robot = load_robot(name)
        a = perturbed(robot, sigma=0.5, com_sigma=0.02, seed=7)
        b = perturbed(robot, sigma=0.5, com_sigma=0.02, seed=7)
        c = perturbed(robot, sigma=0.5, com_sigma=0.02, seed=8)
        np.testing.assert_array_equal(_full(a), _full(b))
        assert not np.allclose(_full(a), _full(c))
        assert not np.allclose(_full(a), _full(robot))
        assert physically_consistent(a) and physically_consistent(c)
        # large errors stay physical too
        assert physically_consistent(perturbed(robot, sigma=3.0, seed=1))


def test_random_perturbation_needs_a_seed_and_keeps_massless_links(cbh_robot):
    with pytest.raises(ValueError, match="seed"):
        perturbed(cbh_robot, sigma=0.1)
    p = perturbed(cbh_robot, sigma=0.3, com_sigma=0.01, seed=3)
    beam = p.model.inertias[p.model.getJointId("beam")]
    assert beam.mass == 0.0 and not np.any(beam.inertia)
    assert physically_consistent(p)


def test_inertia_consistency_check():
    assert inertia_is_consistent(1.0, np.diag([1.0, 1.0, 1.5]))
    assert not inertia_is_consistent(1.0, np.diag([1.0, 1.0, 2.5]))  # triangle inequality
    assert not inertia_is_consistent(-1.0, np.eye(3))
    assert not inertia_is_consistent(1.0, np.diag([1.0, 1.0, -0.5]))


def test_perturbation_spec_round_trip(ur5_robot):
    spec = {"mass_scale": 1.2, "sigma": 0.1, "com_sigma": 0.005, "seed": 4}
    p = perturbed_from_spec(ur5_robot, spec)
    assert p.spec["perturbation"] == spec
    np.testing.assert_array_equal(_full(p), _full(perturbed(ur5_robot, **spec)))
    with pytest.raises(ValueError, match="unknown perturbation"):
        perturbed_from_spec(ur5_robot, {"mass": 2.0})


def test_scenario_perturbation_model_gives_its_theta(ur5_robot):
    spec = {"mass_scale": 1.5, "sigma": 0.2, "seed": 11}
    built = Scenario(
        name="t", robot={"name": "ur5"}, model={"perturbation": spec},
        controller="modified-slotine-li", parameter_space="full",
        trajectory={"type": "excitation"}, duration=0.01,
    ).build()
    np.testing.assert_allclose(built.controller.theta0, _full(perturbed(ur5_robot, **spec)))
    np.testing.assert_allclose(built.theta_true, _full(ur5_robot))


def test_scenario_second_urdf_model_gives_its_inertias(tmp_path):
    params = CartBeamHamperParameters(M=45.0, m=12.0, theta=25.0, L=2.0)
    path = tmp_path / "wrong_cbh.urdf"
    path.write_text(cart_beam_hamper_urdf(params))
    built = Scenario(
        name="t", robot={"name": "cart_beam_hamper", "gravity": 10.0}, model={"urdf": str(path)},
        controller="modified-slotine-li", duration=0.01,
    ).build()
    assert built.scenario.parameter_space == "paper"
    expected = CartBeamHamperParameters(M=45.0, m=12.0, theta=25.0, L=2.0, g=10.0).paper_theta()
    np.testing.assert_allclose(built.controller.theta0, expected, rtol=1e-10)
    np.testing.assert_allclose(built.theta_true, [20, 60, 20, 40, 200], rtol=1e-10)


def test_mass_range_draws_log_uniform_mass_factors_and_keeps_the_other_draws(ur5_robot):
    """Each link's mass factor in [low, high] (second moments along), the centres of
    mass as without it (drawn first), physical, seeded."""
    a = perturbed(ur5_robot, mass_range=(0.3, 3.0), com_sigma=0.02, seed=7)
    b = perturbed(ur5_robot, com_sigma=0.02, seed=7)
    assert physically_consistent(a)
    factors = []
    for i in range(1, ur5_robot.model.njoints):
        true, moved = ur5_robot.model.inertias[i], a.model.inertias[i]
        factors.append(moved.mass / true.mass)
        np.testing.assert_allclose(moved.lever, b.model.inertias[i].lever, rtol=0, atol=1e-15)
    assert 0.3 <= min(factors) and max(factors) <= 3.0 and np.ptp(factors) > 0.3
    assert a.spec["perturbation"]["mass_range"] == [0.3, 3.0]
    again = perturbed_from_spec(ur5_robot, a.spec["perturbation"])
    assert [x.mass for x in again.model.inertias] == [x.mass for x in a.model.inertias]
    with pytest.raises(ValueError, match="mass_range"):
        perturbed(ur5_robot, mass_range=(2.0, 1.0), seed=1)
    with pytest.raises(ValueError, match="need a seed"):
        perturbed(ur5_robot, mass_range=(0.5, 2.0))
