"""The controller's model inertia ``H^ = sym(B Θ^)`` and its smallest eigenvalue."""

import numpy as np
import pytest

from adaptive_rfpt.controllers.model_inertia import min_eig_model_inertia, model_inertia
from adaptive_rfpt.dynamics import FullSpace
from adaptive_rfpt.dynamics.inertia_basis import InertiaBasis


def test_model_inertia_is_the_symmetrised_product(rng):
    B = rng.standard_normal((4, 4, 9))
    theta = rng.standard_normal(9)
    basis = InertiaBasis([range(4)] * 9, 4)  # every block the whole matrix
    basis.values[:] = np.moveaxis(B, 2, 0).ravel()
    np.testing.assert_array_equal(basis.dense(), B)
    H = np.empty((4, 4))
    model_inertia(basis.kernel_data, theta, H)
    A = B @ theta
    np.testing.assert_allclose(H, 0.5 * (A + A.T), rtol=1e-13, atol=1e-14)
    np.testing.assert_array_equal(H, H.T)


def test_min_eig_model_inertia_is_lapacks(ur5_dyn, rng):
    """At the true parameters ``H^`` is the robot's inertia matrix; a perturbed
    estimate's ``λ_min`` matches NumPy's; a non-finite input gives NaN."""
    space = FullSpace(ur5_dyn)
    theta = space.true_parameters()
    for _ in range(5):
        q = rng.uniform(-2.0, 2.0, ur5_dyn.n)
        expected = np.linalg.eigvalsh(ur5_dyn.inertia(q))[0]
        assert min_eig_model_inertia(space, q, theta) == pytest.approx(expected, rel=1e-9)
        estimate = theta * rng.uniform(0.5, 1.5, theta.size)
        H = space.inertia_basis(q) @ estimate
        lam = np.linalg.eigvalsh(0.5 * (H + H.T))
        assert min_eig_model_inertia(space, q, estimate) == pytest.approx(
            lam[0], rel=1e-9, abs=1e-12 * lam[-1])
    q[0] = np.nan
    assert np.isnan(min_eig_model_inertia(space, q, theta))
    bad = theta.copy()
    bad[0] = np.inf
    assert np.isnan(min_eig_model_inertia(space, np.zeros(ur5_dyn.n), bad))
