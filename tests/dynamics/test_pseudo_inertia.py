"""The pseudo-inertia J(φ) of a link: Pinocchio's, its inverse map, and J ≻ 0
exactly for the physical bodies."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from adaptive_rfpt.dynamics.pseudo_inertia import (
    parameters_of_pseudo_inertia_of_link,
    parameters_of_pseudo_inertias,
    pseudo_inertia_of_link,
    pseudo_inertias,
)
from adaptive_rfpt.dynamics.symmetric_matrices import smallest_eigenvalues
from adaptive_rfpt.robots.perturbation import inertia_is_consistent


def random_rotation(rng) -> np.ndarray:
    q, r = np.linalg.qr(rng.standard_normal((3, 3)))
    return q * np.sign(np.diag(r))


def body_parameters(mass, com, moments, rotation) -> np.ndarray:
    """Pinocchio's 10 parameters of a body (inertia about the frame origin) from
    its mass, centre of mass and principal moments about it (any signs)."""
    c = np.asarray(com, dtype=float)
    about_origin = rotation @ np.diag(moments) @ rotation.T + mass * (c @ c * np.eye(3)
                                                                      - np.outer(c, c))
    (xx, xy, xz), (_, yy, yz), (_, _, zz) = about_origin
    return np.array([mass, *(mass * c), xx, xy, yy, xz, yz, zz])


def test_pseudo_inertia_is_pinocchios(rng):
    phi = rng.standard_normal((50, 10))  # any vector, physical or not
    J = np.empty((50, 4, 4))
    pseudo_inertias(phi, J)
    for k in range(50):
        expected = pin.PseudoInertia.FromDynamicParameters(phi[k]).toMatrix()
        np.testing.assert_allclose(J[k], expected, rtol=1e-12, atol=1e-14)
        one = np.empty((4, 4))
        pseudo_inertia_of_link(phi[k], one)
        np.testing.assert_array_equal(one, J[k])


def test_inverse_map_round_trips(rng):
    phi = rng.standard_normal((50, 10))
    J = np.empty((50, 4, 4))
    back = np.empty((50, 10))
    pseudo_inertias(phi, J)
    parameters_of_pseudo_inertias(J, back)
    np.testing.assert_allclose(back, phi, rtol=0, atol=1e-14)
    # and against Pinocchio's own inverse map
    for k in range(5):
        pseudo = pin.PseudoInertia.FromMatrix(J[k])
        np.testing.assert_allclose(pseudo.toDynamicParameters(), phi[k], rtol=1e-12, atol=1e-14)
        one = np.empty(10)
        parameters_of_pseudo_inertia_of_link(J[k], one)
        np.testing.assert_array_equal(one, back[k])


def test_the_second_moment_of_a_point_mass():
    """A point mass m at r: Σ = m r rᵀ, h = m r."""
    m, r = 2.0, np.array([0.3, -0.2, 0.5])
    J = np.empty((4, 4))
    pseudo_inertia_of_link(body_parameters(m, r, np.zeros(3), np.eye(3)), J)
    np.testing.assert_allclose(J[:3, :3], m * np.outer(r, r), rtol=0, atol=1e-15)
    np.testing.assert_allclose(J[:3, 3], m * r, rtol=0, atol=1e-15)
    assert J[3, 3] == m


def test_positive_definite_exactly_for_physical_bodies(rng):
    """sign(λ_min(J)) agrees with the mass/triangle-inequality test of the robots
    layer on bodies drawn on both sides of the boundary."""
    count, physical = 400, 0
    phi = np.empty((count, 10))
    expected = np.empty(count, dtype=bool)
    for k in range(count):
        mass = rng.uniform(-0.5, 3.0)
        moments = rng.uniform(-0.05, 1.0, 3)
        rotation = random_rotation(rng)
        phi[k] = body_parameters(mass, rng.uniform(-1, 1, 3), moments, rotation)
        # the consistency test on the inertia about the centre of mass
        expected[k] = inertia_is_consistent(mass, rotation @ np.diag(moments) @ rotation.T)
        physical += expected[k]
    J = np.empty((count, 4, 4))
    pseudo_inertias(phi, J)
    smallest = np.empty(count)
    smallest_eigenvalues(J, smallest)
    assert 0.2 * count < physical < 0.8 * count  # both sides are sampled
    np.testing.assert_array_equal(smallest > 0.0, expected)


def test_body_parameters_helper_is_pinocchios(rng):
    rotation = random_rotation(rng)
    com = rng.uniform(-1, 1, 3)
    expected = pin.Inertia(1.5, com, rotation @ np.diag([0.2, 0.3, 0.4]) @ rotation.T)
    np.testing.assert_allclose(body_parameters(1.5, com, [0.2, 0.3, 0.4], rotation),
                               expected.toDynamicParameters(), rtol=1e-13, atol=1e-15)


def _smallest_eigenvalues(dyn) -> np.ndarray:
    phi = dyn.inertial_parameters().reshape(-1, 10)
    J = np.empty((len(phi), 4, 4))
    pseudo_inertias(phi, J)
    smallest = np.empty(len(phi))
    smallest_eigenvalues(J, smallest)
    return smallest


@pytest.mark.parametrize("name", ["ur5_dyn", "panda_dyn"])
def test_every_link_of_an_arm_is_strictly_physical(name, request):
    assert np.all(_smallest_eigenvalues(request.getfixturevalue(name)) > 0.0)


def test_the_paper_plant_lies_on_the_boundary_of_the_cone(cbh_dyn):
    """The beam is massless (J = 0) and the hamper a flat disc (θ = θ/2 + θ/2:
    no extent along its axle), so its J is singular: physical, but no finite
    log-Cholesky coordinates reach it."""
    cart, beam, hamper = _smallest_eigenvalues(cbh_dyn)
    assert cart > 0.0
    assert beam == 0.0
    np.testing.assert_allclose(hamper, 0.0, rtol=0, atol=1e-12)
