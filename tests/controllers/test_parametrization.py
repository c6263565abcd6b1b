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
from adaptive_rfpt.dynamics.pseudo_inertia import (
    parameters_of_pseudo_inertia_of_link,
    pseudo_inertia_adjoint,
    pseudo_inertia_of_link,
)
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
    parametrized_regressor(p.kernel_data, R, theta, p.Rc)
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


def _rotation(rng) -> np.ndarray:
    Q, R = np.linalg.qr(rng.standard_normal((3, 3)))
    return Q * np.sign(np.diag(R))


def _flat_body(rng, kind: str) -> np.ndarray:
    """A 2 kg flat disc (radius 0.1-0.3 m) or a rod (0.2-1 m), randomly rotated and
    off the joint frame: a singular J, its λ_min a rounding error of either sign."""
    mass = 2.0
    if kind == "disc":
        r = rng.uniform(0.1, 0.3)
        sigma = np.diag([mass * r * r / 4, mass * r * r / 4, 0.0])
    else:
        length = rng.uniform(0.2, 1.0)
        sigma = np.diag([mass * length * length / 12, 0.0, 0.0])
    R, c = _rotation(rng), rng.uniform(-0.2, 0.2, 3)
    J = np.zeros((4, 4))
    J[:3, :3] = R @ sigma @ R.T + mass * np.outer(c, c)
    J[:3, 3] = J[3, :3] = mass * c
    J[3, 3] = mass
    phi = np.empty(10)
    parameters_of_pseudo_inertia_of_link(J, phi)
    return phi


@pytest.mark.parametrize("body", ["disc", "rod"])
def test_a_rotated_flat_start_is_moved_inside_and_has_coordinates(ur5_space, rng, body):
    """Item: a singular body whose λ_min rounds to a tiny positive number was not moved
    inside and got NaN coordinates. 300 random discs (rods) as the wrist's start: each
    is moved inside, η and θ^_0 are finite, J(θ^_0) ≻ 0 by a margin."""
    blocks = ur5_space.physical_blocks()
    column = blocks.link_columns[-1]
    positive_before = 0
    for _ in range(300):
        theta = ur5_space.true_parameters()
        theta[column:column + 10] = _flat_body(rng, body)
        positive_before += np.linalg.eigvalsh(_J(theta[column:column + 10]))[0] > 0.0
        p = Parametrization()
        start, eta = p.reset(LOG_CHOLESKY, 6, theta, blocks)
        assert blocks.link_names[-1] in p.moved_links
        assert np.all(np.isfinite(eta)) and np.all(np.isfinite(start))
        J = _J(start[column:column + 10])
        assert np.linalg.eigvalsh(J)[0] > 0.1 * BOUNDARY_MARGIN * np.trace(J[:3, :3]) / 3
    assert positive_before > 10  # the case the old `λ_min > 0` test let through


def test_a_start_without_coordinates_is_refused_by_name(ur5_space, rng, monkeypatch):
    """If the factorisation fails (here: the interior start bypassed), reset raises an
    InputError naming the link instead of starting from NaN."""
    from adaptive_rfpt.controllers import parametrization
    from adaptive_rfpt.dynamics.log_cholesky import log_cholesky_coordinates

    blocks = ur5_space.physical_blocks()
    column = blocks.link_columns[-1]
    for _ in range(200):  # a disc whose Cholesky fails (about one in six)
        phi = _flat_body(rng, "disc")
        if log_cholesky_coordinates(phi[None].copy(), np.empty((1, 10))) >= 0:
            break
    else:
        pytest.fail("no disc without log-Cholesky coordinates in 200 draws")
    theta = ur5_space.true_parameters()
    theta[column:column + 10] = phi
    monkeypatch.setattr(parametrization, "interior_start", lambda theta0, b: (theta0, []))
    with pytest.raises(InputError, match=f"{blocks.link_names[-1]!r}.*no log-Cholesky"):
        Parametrization().reset(LOG_CHOLESKY, 6, theta, blocks)


def _with_joint_columns(ur5_dyn):
    return make_parameter_space("log-cholesky", ur5_dyn, armature="all", viscous="all")


def test_the_free_columns_of_the_natural_step_are_the_lyapunov_law(ur5_dyn, rng):
    """Free columns: Θ + δt g_k / Γ_k exactly; the links still take the natural step."""
    space = _with_joint_columns(ur5_dyn)
    blocks = space.physical_blocks()
    theta = space.true_parameters()
    theta[blocks.free_columns] = rng.uniform(0.1, 1.0, blocks.free_columns.size)
    Gamma = rng.uniform(0.5, 4.0, blocks.free_columns.size)
    p = Parametrization()
    p.reset(NATURAL_STEP, 6, theta, blocks, link_gain=np.full(blocks.links, 0.5),
            free_gain=1.0 / Gamma)
    g = rng.standard_normal(theta.size)
    out = np.full(theta.size, np.nan)
    natural_step(p.kernel_data, g, 1e-3, theta, out)
    free = blocks.free_columns
    np.testing.assert_array_equal(out[free], theta[free] + 1e-3 * ((1.0 / Gamma) * g[free]))
    alone = make_parameter_space("log-cholesky", ur5_dyn)
    q = _natural(alone, theta[:60], gamma=2.0)
    links_only = np.empty(60)
    natural_step(q.kernel_data, g[:60], 1e-3, theta[:60], links_only)
    np.testing.assert_array_equal(out[:60], links_only)


def test_the_free_columns_of_the_log_cholesky_step_are_euler(ur5_dyn, rng):
    """LOG_CHOLESKY with free columns: the law's coordinates are η then the free
    columns; their rows are R's columns, their step Θ + δt rate."""
    space = _with_joint_columns(ur5_dyn)
    blocks = space.physical_blocks()
    free = blocks.free_columns
    theta0 = space.true_parameters()
    p = Parametrization()
    theta, start = p.reset(LOG_CHOLESKY, 6, theta0, blocks)
    assert start.size == 60 + free.size
    np.testing.assert_array_equal(start[60:], theta0[free])
    R = rng.standard_normal((6, space.dim))
    parametrized_regressor(p.kernel_data, R, theta, p.Rc)
    np.testing.assert_array_equal(p.Rc[:, 60:], R[:, free])
    rate = rng.standard_normal(start.size)
    out = np.empty(space.dim)
    parametrized_step(p.kernel_data, rate, 1e-3, theta, out)
    np.testing.assert_array_equal(out[free], theta[free] + 1e-3 * rate[60:])
    expected = np.empty_like(p.eta)
    log_cholesky_parameters(p.eta + 1e-3 * rate[:60].reshape(p.eta.shape), expected)
    np.testing.assert_array_equal(out[:60], expected.reshape(-1))


def test_the_safeguard_refusal_names_the_coordinates(ur5_space):
    """The message names the coordinates of the reset being refused (not the last one)."""
    for name, kind in (("modified-slotine-li", "log-cholesky"),
                       ("natural-slotine-li", "natural")):
        controller = make_controller(name, ur5_space, ur5_space.true_parameters())
        controller.safeguard = InertiaSafeguard()
        with pytest.raises(ValueError, match=f"no inertia safeguard in the {kind} coordinates"):
            controller.reset(1e-4)


def test_scaling_is_refused_in_log_cholesky_coordinates(ur5_dyn, ur5_space):
    """s = |η^_0| is no scale of η: refused by name; the full space still takes it."""
    for name in ("modified-slotine-li", "modified-slotine-li-rfpt"):
        controller = make_controller(name, ur5_space, ur5_space.true_parameters(),
                                     scaling=True)
        with pytest.raises(InputError, match="scaling.*log-cholesky.*scaling = false"):
            controller.reset(1e-4)
    full = make_parameter_space("full", ur5_dyn)
    controller = make_controller("modified-slotine-li", full, full.true_parameters(),
                                 scaling=True)
    controller.reset(1e-4)
    assert controller.tuning.scale is not None


def test_the_natural_law_takes_gamma_for_its_free_columns(ur5_dyn):
    """Gamma: a scalar or one positive value per free column (or a diagonal matrix)
    reaches the free columns' step; wrong sizes, non-positive values and a matrix with
    off-diagonal entries are refused by name."""
    space = _with_joint_columns(ur5_dyn)
    free = space.physical_blocks().free_columns.size
    theta = space.true_parameters()
    for name in ("natural-slotine-li", "natural-slotine-li-rfpt"):
        c = make_controller(name, space, theta, Gamma=4.0)
        c.reset(1e-4)
        np.testing.assert_array_equal(c.parametrization.free_gain, np.full(free, 0.25))
    Gamma = np.arange(1.0, free + 1.0)
    for given in (Gamma, np.diag(Gamma)):
        c = make_controller("natural-slotine-li", space, theta, Gamma=given)
        c.reset(1e-4)
        np.testing.assert_array_equal(c.parametrization.free_gain, 1.0 / Gamma)
    with pytest.raises(InputError, match="Gamma.*positive"):
        make_controller("natural-slotine-li", space, theta, Gamma=-Gamma)
    with pytest.raises(InputError, match="Gamma"):
        make_controller("natural-slotine-li", space, theta, Gamma=-1.0)
    for bad, message in ((Gamma[:3], "12 entries .one per free column"),
                         (np.ones((free, free)) + np.eye(free), "diagonal")):
        c = make_controller("natural-slotine-li", space, theta, Gamma=bad)
        with pytest.raises(InputError, match=message):
            c.reset(1e-4)
