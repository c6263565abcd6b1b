"""The tuning's coordinates (docs/method.md §16): the log-Cholesky rows and step, the
natural step, the start inside the cone, and where they are refused."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_rfpt.controllers import InertiaSafeguard, make_controller
from adaptive_rfpt.controllers.parametrization import (
    BOUNDARY_MARGIN,
    IDENTITY,
    LOG_CHOLESKY,
    NATURAL_STEP,
    Parametrization,
    interior_start,
    natural_step,
    parametrized_regressor,
    parametrized_step,
)
from adaptive_rfpt.dynamics import make_parameter_space
from adaptive_rfpt.dynamics.log_cholesky import log_cholesky_jacobian, log_cholesky_parameters
from adaptive_rfpt.dynamics.pseudo_inertia import pseudo_inertia_adjoint, pseudo_inertia_of_link
from adaptive_rfpt.dynamics.symmetric_matrices import exponential_map_step
from adaptive_rfpt.errors import InputError


@pytest.fixture
def ur5_space(ur5_dyn):
    return make_parameter_space("log-cholesky", ur5_dyn)


def _natural(space, theta0, gamma=1.0):
    blocks = space.physical_blocks()
    p = Parametrization()
    p.reset(NATURAL_STEP, space.dynamics.n, theta0, blocks,
            link_gain=np.full(blocks.links, 1.0 / gamma), free_gain=np.zeros(0))
    return p


def _J(phi):
    J = np.empty((4, 4))
    pseudo_inertia_of_link(phi, J)
    return J


def test_the_natural_step_is_the_exponential_map_to_second_order(ur5_space, rng):
    """Against J^½ exp(δ J^½ W J^½) J^½: the difference shrinks as δ³ (×1/8 per halving)."""
    theta = ur5_space.true_parameters()
    p = _natural(ur5_space, theta)
    g = rng.standard_normal(theta.size) * 10.0
    errors = []
    for dt in (4e-3, 2e-3, 1e-3):
        out = theta.copy()
        natural_step(p.kernel_data, g, dt, theta, out)
        worst = 0.0
        for c in p.link_columns:
            J = _J(theta[c:c + 10])[None]
            W = np.empty((1, 4, 4))
            pseudo_inertia_adjoint(g[c:c + 10], W[0])
            reference = np.empty((1, 4, 4))
            assert exponential_map_step(J, W, dt, reference) == -1
            worst = max(worst, np.abs(_J(out[c:c + 10]) - reference[0]).max())
        errors.append(worst)
    assert errors[0] > 0
    np.testing.assert_allclose(errors[0] / errors[1], 8.0, rtol=0.1)
    np.testing.assert_allclose(errors[1] / errors[2], 8.0, rtol=0.1)


def test_the_natural_step_keeps_half_of_the_pseudo_inertia_for_any_step(ur5_space, rng):
    """J_next ⪰ ½ J: the eigenvalues of J^-½ J_next J^-½ are ≥ ½, also for huge steps."""
    theta = ur5_space.true_parameters()
    p = _natural(ur5_space, theta)
    for scale in (1e-2, 1.0, 1e2, 1e4):
        g = rng.standard_normal(theta.size) * scale
        out = theta.copy()
        natural_step(p.kernel_data, g, 1.0, theta, out)
        for c in p.link_columns:
            J, J_next = _J(theta[c:c + 10]), _J(out[c:c + 10])
            w, V = np.linalg.eigh(J)
            root_inv = V @ np.diag(w ** -0.5) @ V.T
            relative = np.linalg.eigvalsh(root_inv @ J_next @ root_inv)
            assert relative[0] >= 0.5 * (1 - 1e-9), (scale, relative)


def test_the_log_cholesky_rows_and_step(ur5_space, rng):
    """Rc = R ∂π/∂η (block by block), θ_next = π(η + δt rate)."""
    n, dim = ur5_space.dynamics.n, ur5_space.dim
    p = Parametrization()
    theta, start = p.reset(LOG_CHOLESKY, n, ur5_space.true_parameters(),
                           ur5_space.physical_blocks())
    np.testing.assert_allclose(theta, ur5_space.true_parameters(), rtol=1e-12, atol=1e-14)
    np.testing.assert_array_equal(start, p.eta.reshape(-1))
    R = rng.standard_normal((n, dim))
    parametrized_regressor(p.kernel_data, R, theta)
    jac = np.empty((p.eta.shape[0], 10, 10))
    log_cholesky_jacobian(p.eta, jac)
    for m, c in enumerate(p.link_columns):
        np.testing.assert_allclose(p.Rc[:, 10 * m:10 * m + 10], R[:, c:c + 10] @ jac[m],
                                   rtol=1e-10, atol=1e-10 * np.abs(p.Rc).max())
    rate = rng.standard_normal(start.size)
    out = np.empty(dim)
    parametrized_step(p.kernel_data, rate, 1e-3, theta, out)
    expected = np.empty_like(p.eta)
    log_cholesky_parameters(p.eta + 1e-3 * rate.reshape(p.eta.shape), expected)
    np.testing.assert_array_equal(out, expected.reshape(-1))


def test_the_identity_step_is_euler(ur5_space, rng):
    p = Parametrization()
    theta, start = p.reset(IDENTITY, 6, ur5_space.true_parameters())
    rate = rng.standard_normal(theta.size)
    out = np.empty(theta.size)
    parametrized_step(p.kernel_data, rate, 1e-4, theta, out)
    np.testing.assert_array_equal(out, theta + 1e-4 * rate)


def test_a_start_on_the_boundary_is_moved_inside(cbh_dyn):
    """The hamper (a flat disc, singular J) gets Σ += margin · tr(Σ)/3 · 1; the massless
    beam is not touched; a point mass gets BOUNDARY_MARGIN · m · 1 m²."""
    space = make_parameter_space("log-cholesky", cbh_dyn)
    blocks = space.physical_blocks()
    theta = space.true_parameters()
    moved, names = interior_start(theta, blocks)
    assert names == ["hamper"]
    np.testing.assert_array_equal(moved[:20], theta[:20])  # cart and beam
    J, J_moved = _J(theta[20:30]), _J(moved[20:30])
    assert np.linalg.eigvalsh(J_moved)[0] > 0
    margin = BOUNDARY_MARGIN * np.trace(J[:3, :3]) / 3
    np.testing.assert_allclose(J_moved - J, margin * np.diag([1, 1, 1, 0]), atol=1e-12)
    point = theta.copy()
    point[20:30] = [10.0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
    moved, names = interior_start(point, blocks)
    np.testing.assert_allclose(np.diag(_J(moved[20:30]))[:3], BOUNDARY_MARGIN * 10.0)


def test_a_non_physical_start_is_refused_by_name(cbh_dyn):
    space = make_parameter_space("log-cholesky", cbh_dyn)
    theta = space.true_parameters()
    theta[0] = -1.0  # the cart's mass
    with pytest.raises(InputError, match="'cart'.*not a physical rigid body"):
        interior_start(theta, space.physical_blocks())
    controller = make_controller("modified-slotine-li", space, theta)
    with pytest.raises(InputError, match="cart"):
        controller.reset(1e-4)


def test_physical_coordinates_take_no_safeguard_and_the_natural_law_needs_links(ur5_dyn):
    space = make_parameter_space("log-cholesky", ur5_dyn)
    for name in ("modified-slotine-li", "natural-slotine-li"):
        controller = make_controller(name, space, space.true_parameters())
        controller.safeguard = InertiaSafeguard()
        with pytest.raises(ValueError, match="no inertia safeguard"):
            controller.reset(1e-4)
    base = make_parameter_space("base", ur5_dyn)
    with pytest.raises(ValueError, match="log-cholesky"):
        make_controller("natural-slotine-li-rfpt", base, base.true_parameters())
    controller = make_controller("natural-slotine-li", space, space.true_parameters(),
                                 gamma=[1.0, 2.0])
    with pytest.raises(ValueError, match="one per link"):
        controller.reset(1e-4)
