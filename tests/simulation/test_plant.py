"""The plant and its disturbances (docs/method.md §10)."""

import numpy as np
import pytest

from adaptive_rfpt.disturbances import LuGreFriction, ViscousCoulombFriction
from adaptive_rfpt.simulation import Plant


def test_lugre_steady_state_is_the_stribeck_curve():
    """dz = 0 gives z = sign(v) G(v)/σ0, so F = sign(v) G(v) + σ2 v."""
    f = LuGreFriction([0])
    for v in (-0.3, -0.01, 0.002, 0.05, 1.0):
        G = f.Fc + (f.Fs - f.Fc) * np.exp(-((v / f.vs) ** 2))
        z = np.array([np.sign(v) * G / f.sigma0])
        force, dz = f.evaluate(np.array([v, 0.0]), z)
        np.testing.assert_allclose(dz, [0.0], atol=1e-12)
        np.testing.assert_allclose(force, [np.sign(v) * G + f.sigma2 * v, 0.0], rtol=1e-12)


def test_lugre_equations_and_defaults():
    f = LuGreFriction([1])
    assert (f.sigma0, f.sigma2, f.Fc, f.Fs, f.vs) == (1e5, 0.4, 10.0, 15.0, 0.01)
    np.testing.assert_allclose(f.sigma1, np.sqrt(1e5))
    v, z = 0.02, 1e-5
    force, dz = f.evaluate(np.array([0.0, v]), np.array([z]))
    G = 10.0 + 5.0 * np.exp(-4.0)
    expected_dz = v - 1e5 * abs(v) * z / G
    np.testing.assert_allclose(dz, [expected_dz], rtol=1e-14)
    np.testing.assert_allclose(force[1], 1e5 * z + np.sqrt(1e5) * expected_dz + 0.4 * v, rtol=1e-14)
    assert force[0] == 0.0


def test_viscous_coulomb_opposes_motion():
    f = ViscousCoulombFriction([0, 2], viscous=2.0, coulomb=3.0)
    force, _ = f.evaluate(np.array([0.5, 1.0, -0.5]), np.zeros(0))
    assert force[0] > 0 and force[2] < 0 and force[1] == 0.0
    np.testing.assert_allclose(force[0], 1.0 + 3.0 * np.tanh(500.0))


@pytest.mark.parametrize("kwargs", [{"sigma0": -1.0}, {"vs": 0.0}, {"Fc": np.nan}])
def test_lugre_rejects_bad_values(kwargs):
    with pytest.raises(ValueError, match="LuGre"):
        LuGreFriction([0], **kwargs)


def test_plant_acceleration(cbh_dyn, rng):
    """ddq = H⁻¹(Q − C dq − g − F + Q_ext)."""
    ext = np.array([1.0, -2.0, 0.5])
    plant = Plant(cbh_dyn, friction=[LuGreFriction([0])], external_force=lambda t: ext * t)
    q, dq, tau = rng.standard_normal((3, 3))
    z = np.array([2e-5])
    ddq, force, dz = plant.acceleration(2.0, q, dq, z, tau)
    expected_force, expected_dz = LuGreFriction([0]).evaluate(dq, z)
    H, C, g = cbh_dyn.inertia(q), cbh_dyn.coriolis(q, dq), cbh_dyn.gravity(q)
    np.testing.assert_allclose(
        ddq, np.linalg.solve(H, tau - C @ dq - g - expected_force + 2 * ext), rtol=1e-10, atol=1e-10
    )
    np.testing.assert_allclose(force, expected_force)
    np.testing.assert_allclose(dz, expected_dz)
    assert plant.state_size == 1


def test_friction_on_unknown_joint(cbh_dyn):
    plant = Plant(cbh_dyn, friction=[LuGreFriction([5])])
    with pytest.raises(ValueError, match="0..2"):
        plant.acceleration(0.0, np.zeros(3), np.zeros(3), np.zeros(1), np.zeros(3))
