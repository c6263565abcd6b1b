"""θ = π(η), the log-Cholesky parametrization: Pinocchio's conventions, its
Jacobian, J ≻ 0 for any η, and the inverse map."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from adaptive_rfpt.dynamics.log_cholesky import (
    log_cholesky_coordinates,
    log_cholesky_jacobian,
    log_cholesky_parameters,
)
from adaptive_rfpt.dynamics.pseudo_inertia import pseudo_inertias
from adaptive_rfpt.dynamics.symmetric_matrices import smallest_eigenvalues
from adaptive_rfpt.robots.perturbation import inertia_is_consistent


def pi(eta: np.ndarray) -> np.ndarray:
    out = np.empty_like(eta)
    log_cholesky_parameters(eta, out)
    return out


def jacobian(eta: np.ndarray) -> np.ndarray:
    out = np.empty((len(eta), 10, 10))
    log_cholesky_jacobian(eta, out)
    return out


def test_parameters_are_pinocchios(rng):
    eta = rng.standard_normal((100, 10))
    eta[:, 0] = rng.uniform(-3, 3, 100)
    phi = pi(eta)
    J = np.empty((100, 4, 4))
    pseudo_inertias(phi, J)
    for k in range(100):
        lc = pin.LogCholeskyParameters(eta[k])
        np.testing.assert_allclose(phi[k], lc.toDynamicParameters(), rtol=1e-12, atol=0)
        np.testing.assert_allclose(
            phi[k], pin.Inertia.FromLogCholeskyParameters(lc).toDynamicParameters(),
            rtol=1e-12, atol=1e-12 * np.abs(phi[k]).max(),
        )
        np.testing.assert_allclose(J[k], lc.toPseudoInertia().toMatrix(), rtol=1e-12,
                                   atol=1e-12 * np.abs(J[k]).max())


def test_the_origin_is_the_unit_pseudo_inertia():
    """η = 0: U = 1, J = 1: a 1 kg body at the origin with Σ = 1 (Ī = 2·1)."""
    np.testing.assert_array_equal(pi(np.zeros((1, 10)))[0], [1, 0, 0, 0, 2, 0, 2, 0, 0, 2])


def test_jacobian_is_the_central_finite_difference(rng):
    eta = rng.standard_normal((20, 10))
    analytic = jacobian(eta)
    step = 1e-6
    for j in range(10):
        plus, minus = eta.copy(), eta.copy()
        plus[:, j] += step
        minus[:, j] -= step
        numeric = (pi(plus) - pi(minus)) / (2 * step)
        scale = np.abs(analytic[:, :, j]).max(axis=1, keepdims=True) + 1.0
        np.testing.assert_allclose(analytic[:, :, j] / scale, numeric / scale, rtol=0, atol=1e-8)


def test_jacobian_is_pinocchios(rng):
    eta = rng.standard_normal((20, 10))
    analytic = jacobian(eta)
    for k in range(20):
        expected = pin.LogCholeskyParameters(eta[k]).calculateJacobian()
        np.testing.assert_allclose(analytic[k], expected, rtol=1e-12,
                                   atol=1e-12 * np.abs(expected).max())


def test_any_eta_is_a_physical_body(rng):
    """Random η with large values (masses e^{±60}, first moments and products
    ±10 times the scale) all give J ≻ 0 and a physical body. (Beyond these,
    cond(J) passes ~1e17 and the rounding of J = U Uᵀ itself can make it
    indefinite, whatever the representation.)"""
    count = 5000
    eta = np.empty((count, 10))
    eta[:, 0] = rng.uniform(-30, 30, count)
    eta[:, 1:4] = rng.uniform(-4, 4, (count, 3))
    eta[:, 4:] = rng.uniform(-10, 10, (count, 6))
    phi = pi(eta)
    J = np.empty((count, 4, 4))
    pseudo_inertias(phi, J)
    smallest = np.empty(count)
    smallest_eigenvalues(J, smallest)
    assert np.all(smallest > 0.0)
    assert np.all(phi[:, 0] > 0.0)
    for k in range(0, count, 50):  # the robots layer's test of a rigid body
        mass, h = phi[k, 0], phi[k, 1:4]
        c = h / mass
        xx, xy, yy, xz, yz, zz = phi[k, 4:]
        about_origin = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        about_com = about_origin - mass * (c @ c * np.eye(3) - np.outer(c, c))
        assert inertia_is_consistent(mass, about_com, tol=1e-6), k


def test_coordinates_round_trip_from_eta(rng):
    eta = rng.standard_normal((500, 10))
    back = np.empty_like(eta)
    assert log_cholesky_coordinates(pi(eta), back) == -1
    np.testing.assert_allclose(back, eta, rtol=0, atol=1e-8)


def test_coordinates_round_trip_from_robot_links(ur5_dyn, panda_dyn):
    for dyn in (ur5_dyn, panda_dyn):
        phi = dyn.inertial_parameters().reshape(-1, 10)
        eta = np.empty_like(phi)
        assert log_cholesky_coordinates(phi, eta) == -1
        np.testing.assert_allclose(pi(eta), phi, rtol=0, atol=1e-12 * np.abs(phi).max())


def test_non_physical_parameters_have_no_coordinates(ur5_dyn):
    phi = ur5_dyn.inertial_parameters().reshape(-1, 10)
    phi[2, 0] = -phi[2, 0]  # a negative mass
    phi[4, 4:] *= [1, 1, 30, 1, 1, 1]  # Iyy far beyond Ixx + Izz
    eta = np.empty_like(phi)
    assert log_cholesky_coordinates(phi, eta) == 2
    assert np.all(np.isnan(eta[[2, 4]]))
    assert np.all(np.isfinite(np.delete(eta, [2, 4], axis=0)))
