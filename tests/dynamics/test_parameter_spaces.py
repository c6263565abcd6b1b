"""Parameter spaces (docs/method.md §4): full, split gravity, base, linear, paper."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from adaptive_rfpt.dynamics import (
    BASE_SAMPLES,
    BASE_TOLERANCE,
    SPACE_NAMES,
    BaseSpace,
    CartBeamHamperDynamics,
    ClosedFormPaperSpace,
    FullSpace,
    LinearSpace,
    RigidBodyDynamics,
    SplitGravitySpace,
    make_parameter_space,
    paper_space,
    random_states,
)
from adaptive_rfpt.dynamics.parameter_spaces import pivoted_independent_columns
from adaptive_rfpt.robots import PAPER_APPROXIMATE, load_robot

THETA_TRUE = np.array([20.0, 60.0, 20.0, 40.0, 200.0])
THETA_APPROXIMATE = np.array([50.0, 175.0, 50.0, 80.0, 400.0])
N_STATES = 10


@pytest.fixture(scope="module")
def cbh_approx_dyn():
    """The paper's approximate model as a URDF: M=60, m=20, θ=50, L=2.5, g=8."""
    return RigidBodyDynamics(load_robot("cart_beam_hamper", M=60, m=20, theta=50, L=2.5, g=8))


@pytest.fixture(scope="module")
def cbh_base_full(cbh_dyn):
    return BaseSpace(FullSpace(cbh_dyn))


@pytest.fixture(scope="module")
def cbh_base_split(cbh_dyn):
    return BaseSpace(SplitGravitySpace(cbh_dyn))


@pytest.fixture(scope="module")
def ur5_base_full(ur5_dyn):
    return BaseSpace(FullSpace(ur5_dyn))


def with_gravity(dyn: RigidBodyDynamics, g: float) -> RigidBodyDynamics:
    """The same robot with another gravity magnitude (no reload)."""
    model = dyn.model.copy()
    model.gravity.linear = np.array([0.0, 0.0, -g])
    return RigidBodyDynamics(dataclasses.replace(dyn.robot, model=model))


def slotine_li_torque(dyn, q, dq, v, dv):
    return dyn.inertia(q) @ dv + dyn.coriolis(q, dq) @ v + dyn.gravity(q)


def assert_space_reproduces_dynamics(space, theta, dyn, draw_state, rng):
    """``Z Θ`` is inverse dynamics and ``Y Θ = H dv + C(q, dq) v + g`` at random states."""
    for _ in range(N_STATES):
        q, dq, ddq = draw_state(dyn)
        v = rng.standard_normal(dyn.n)
        np.testing.assert_allclose(
            space.regressor(q, dq, ddq) @ theta, dyn.inverse_dynamics(q, dq, ddq),
            rtol=0, atol=1e-9,
        )
        np.testing.assert_allclose(
            space.slotine_li_regressor(q, dq, v, ddq) @ theta,
            slotine_li_torque(dyn, q, dq, v, ddq), rtol=0, atol=1e-9,
        )


# -- full space ---------------------------------------------------------------------------
def test_full_space(any_dyn, draw_state, rng):
    space = FullSpace(any_dyn)
    assert space.dim == 10 * any_dyn.n
    assert space.names == any_dyn.inertial_parameter_names()
    theta = space.true_parameters()
    np.testing.assert_array_equal(theta, any_dyn.inertial_parameters())
    assert_space_reproduces_dynamics(space, theta, any_dyn, draw_state, rng)


# -- split gravity ----------------------------------------------------------------------------
def test_split_gravity_space(any_dyn, draw_state, rng):
    space = SplitGravitySpace(any_dyn)
    assert space.dim == 20 * any_dyn.n
    assert space.names[10 * any_dyn.n].endswith(".m@gravity")
    theta = space.true_parameters()
    phi = any_dyn.inertial_parameters()
    np.testing.assert_allclose(theta, np.concatenate([phi, phi]), rtol=0, atol=1e-12)
    assert_space_reproduces_dynamics(space, theta, any_dyn, draw_state, rng)


def test_split_gravity_space_expresses_another_gravity(any_dyn, draw_state, rng):
    """Θ of a model with gravity 4 (not the space's) gives that model's torques."""
    space = SplitGravitySpace(any_dyn)
    other = with_gravity(any_dyn, 4.0)
    theta = space.parameters_of(other)
    phi = any_dyn.inertial_parameters()
    ratio = 4.0 / np.linalg.norm(any_dyn.gravity_vector)
    np.testing.assert_allclose(theta, np.concatenate([phi, ratio * phi]), rtol=0, atol=1e-12)
    worst_own = 0.0
    for _ in range(N_STATES):
        q, dq, ddq = draw_state(any_dyn)
        v = rng.standard_normal(any_dyn.n)
        tau = other.inverse_dynamics(q, dq, ddq)
        np.testing.assert_allclose(space.regressor(q, dq, ddq) @ theta, tau, rtol=0, atol=1e-9)
        np.testing.assert_allclose(
            space.slotine_li_regressor(q, dq, v, ddq) @ theta,
            slotine_li_torque(other, q, dq, v, ddq),
            rtol=0,
            atol=1e-9,
        )
        worst_own = max(worst_own, np.abs(tau - any_dyn.inverse_dynamics(q, dq, ddq)).max())
    assert worst_own > 1e-2  # the two gravities do give different torques


def test_split_gravity_fit_for_other_kinematics(cbh_dyn, cbh_approx_dyn):
    """Other kinematics (L = 2.5): the least-squares fit, exact for this plant."""
    split = SplitGravitySpace(cbh_dyn)
    theta = split.parameters_of(cbh_approx_dyn)
    assert split.fit_residual(cbh_approx_dyn, theta) < 1e-12
    full = FullSpace(cbh_dyn)
    # Gravity folded into the inertias cannot express g^ = 8 (docs/method.md §2).
    assert full.fit_residual(cbh_approx_dyn, full.parameters_of(cbh_approx_dyn)) > 1e-3


# -- base space ---------------------------------------------------------------------------------
def test_base_space_defaults():
    assert BASE_SAMPLES == 300
    assert BASE_TOLERANCE == 1e-9


def test_cart_beam_hamper_base_dimensions(cbh_base_full, cbh_base_split):
    assert (cbh_base_full.samples, cbh_base_full.tolerance, cbh_base_full.seed) == (300, 1e-9, 0)
    assert cbh_base_full.dim == 7
    assert cbh_base_split.dim == 11
    assert len(cbh_base_full.names) == 7


def test_base_dimension_is_the_rank(cbh_base_full, cbh_base_split, ur5_base_full):
    """Independent check of the pivoted QR: numpy's SVD rank of the same stack."""
    for base in (cbh_base_full, cbh_base_split, ur5_base_full):
        W = np.vstack(
            [base.parent.regressor(*s) for s in random_states(base.dynamics, BASE_SAMPLES, 0)]
        )
        assert np.linalg.matrix_rank(W) == base.dim


@pytest.mark.parametrize("which", ["cbh_base_full", "cbh_base_split", "ur5_base_full"])
def test_base_space_is_consistent(which, request, draw_state, rng):
    base = request.getfixturevalue(which)
    parent, dyn = base.parent, base.dynamics
    K = base.K
    assert K.shape == (base.dim, parent.dim)
    np.testing.assert_array_equal(K[:, base.independent], np.eye(base.dim))
    theta_parent = parent.true_parameters()
    theta_base = base.from_parent(theta_parent)
    np.testing.assert_allclose(theta_base, K @ theta_parent, rtol=0, atol=0)
    # The fit of the base regressor to the torques finds K Θ_parent.
    np.testing.assert_allclose(base.true_parameters(), theta_base, rtol=0, atol=1e-9)
    # At fresh states (not the seed-0 states the space was built from):
    for _ in range(N_STATES):
        q, dq, ddq = draw_state(dyn)
        v = rng.standard_normal(dyn.n)
        Z_parent, Z_base = parent.regressor(q, dq, ddq), base.regressor(q, dq, ddq)
        assert Z_base.shape == (dyn.n, base.dim)
        np.testing.assert_allclose(Z_base @ theta_base, Z_parent @ theta_parent, rtol=0, atol=1e-9)
        np.testing.assert_allclose(
            Z_base @ theta_base, dyn.inverse_dynamics(q, dq, ddq), rtol=0, atol=1e-9
        )
        # Z_parent Θ = Z_base K Θ for every Θ: the matrices agree.
        np.testing.assert_allclose(Z_base @ K, Z_parent, rtol=0, atol=1e-9)
        np.testing.assert_allclose(
            base.slotine_li_regressor(q, dq, v, ddq) @ K,
            parent.slotine_li_regressor(q, dq, v, ddq),
            rtol=0,
            atol=1e-9,
        )


def test_ur5_base_dimension(ur5_base_full, ur5_dyn, draw_state):
    """The base space's dimension is the rank of the full regressor over many states
    (36 of the 60 inertial parameters of the UR5)."""
    full = FullSpace(ur5_dyn)
    stacked = np.vstack([full.regressor(*draw_state(ur5_dyn)) for _ in range(40)])
    assert ur5_base_full.dim == np.linalg.matrix_rank(stacked) == 36


def test_base_space_with_another_seed(cbh_dyn, draw_state):
    """Another seed may pick other representatives, never another dimension."""
    other = BaseSpace(FullSpace(cbh_dyn), seed=7)
    assert other.dim == 7
    for _ in range(N_STATES):
        q, dq, ddq = draw_state(cbh_dyn)
        np.testing.assert_allclose(
            other.regressor(q, dq, ddq) @ other.K,
            other.parent.regressor(q, dq, ddq),
            rtol=0,
            atol=1e-9,
        )


def test_pivoted_independent_columns_on_a_known_matrix():
    rng = np.random.default_rng(3)
    a, b = rng.standard_normal(20), rng.standard_normal(20)
    W = np.column_stack([a, 2.0 * b, a + b, np.zeros(20), 1e-12 * a + b])
    kept = pivoted_independent_columns(W, 1e-9)
    assert len(kept) == 2
    assert np.linalg.matrix_rank(W[:, kept]) == 2
    assert 3 not in kept  # never the zero column


# -- linear and paper spaces ------------------------------------------------------------------
def test_linear_space(cbh_dyn, draw_state, rng):
    full = FullSpace(cbh_dyn)
    T = rng.standard_normal((full.dim, 4))
    space = LinearSpace(full, T, ["a", "b", "c", "d"])
    assert space.dim == 4
    for _ in range(N_STATES):
        q, dq, ddq = draw_state(cbh_dyn)
        np.testing.assert_allclose(
            space.regressor(q, dq, ddq), full.regressor(q, dq, ddq) @ T, rtol=0, atol=1e-9
        )


@pytest.mark.parametrize("shape", [(29, 2), (30, 3), (30,)])
def test_linear_space_rejects_a_t_of_the_wrong_shape(cbh_dyn, shape):
    full = FullSpace(cbh_dyn)
    with pytest.raises(ValueError, match=r"T must have shape \(parent dim 30, 2 names\)"):
        LinearSpace(full, np.zeros(shape), ["a", "b"])


def test_paper_space_true_and_approximate_parameters(cbh_dyn, cbh_approx_dyn):
    space = paper_space(cbh_dyn)
    assert space.names == ["Θ1", "Θ2", "Θ3", "Θ4", "Θ5"]
    np.testing.assert_allclose(space.true_parameters(), THETA_TRUE, rtol=0, atol=1e-9)
    np.testing.assert_allclose(
        space.parameters_of(cbh_approx_dyn), THETA_APPROXIMATE, rtol=0, atol=1e-9
    )
    # The approximate URDF's own paper space (its own L and g) agrees.
    np.testing.assert_allclose(
        paper_space(cbh_approx_dyn).true_parameters(), THETA_APPROXIMATE, rtol=0, atol=1e-9
    )
    # The closed form as the model to fit gives the same values.
    np.testing.assert_allclose(
        space.parameters_of(CartBeamHamperDynamics(PAPER_APPROXIMATE)),
        THETA_APPROXIMATE,
        rtol=0,
        atol=1e-9,
    )


def test_closed_form_paper_space(cbh_closed_form, cbh_dyn, cbh_approx_dyn):
    space = ClosedFormPaperSpace(cbh_closed_form)
    assert space.names == ["Θ1", "Θ2", "Θ3", "Θ4", "Θ5"]
    np.testing.assert_allclose(space.true_parameters(), THETA_TRUE, rtol=0, atol=1e-9)
    np.testing.assert_allclose(space.parameters_of(cbh_dyn), THETA_TRUE, rtol=0, atol=1e-9)
    np.testing.assert_allclose(
        space.parameters_of(CartBeamHamperDynamics(PAPER_APPROXIMATE)),
        THETA_APPROXIMATE,
        rtol=0,
        atol=1e-9,
    )
    np.testing.assert_allclose(
        space.parameters_of(cbh_approx_dyn), THETA_APPROXIMATE, rtol=0, atol=1e-9
    )


def test_paper_regressor_equals_closed_form_and_rnea(cbh_dyn, cbh_closed_form, draw_state, rng):
    space = paper_space(cbh_dyn)
    for _ in range(100):
        q, dq, ddq = draw_state(cbh_dyn)
        dq, ddq = 3.0 * dq, 3.0 * ddq
        v = 3.0 * rng.standard_normal(3)
        Z = space.regressor(q, dq, ddq)
        np.testing.assert_allclose(
            Z, cbh_closed_form.paper_regressor(q, dq, ddq), rtol=0, atol=1e-9
        )
        np.testing.assert_allclose(
            Z @ THETA_TRUE, cbh_dyn.inverse_dynamics(q, dq, ddq), rtol=0, atol=1e-9
        )
        Y = space.slotine_li_regressor(q, dq, v, ddq)
        np.testing.assert_allclose(
            Y, cbh_closed_form.paper_slotine_li_regressor(q, dq, v, ddq), rtol=0, atol=1e-9
        )
        np.testing.assert_allclose(
            Y @ THETA_TRUE, slotine_li_torque(cbh_dyn, q, dq, v, ddq), rtol=0, atol=1e-9
        )


def test_paper_space_of_another_gravity(cbh_dyn, draw_state):
    """Θ5 = m g L follows the model's gravity, Θ1..Θ4 do not."""
    space = paper_space(cbh_dyn)
    other = with_gravity(cbh_dyn, 8.0)
    theta = space.parameters_of(other)
    np.testing.assert_allclose(theta, [20, 60, 20, 40, 160], rtol=0, atol=1e-9)
    for _ in range(N_STATES):
        q, dq, ddq = draw_state(cbh_dyn)
        np.testing.assert_allclose(
            space.regressor(q, dq, ddq) @ theta,
            other.inverse_dynamics(q, dq, ddq),
            rtol=0,
            atol=1e-9,
        )


def test_paper_space_refuses_other_robots_and_zero_gravity(ur5_dyn, cbh_dyn):
    with pytest.raises(ValueError, match="needs the cart_beam_hamper joints"):
        paper_space(ur5_dyn)
    with pytest.raises(ValueError, match="needs gravity"):
        paper_space(with_gravity(cbh_dyn, 0.0))


def test_parameters_of_a_model_with_other_joints(cbh_dyn, ur5_dyn):
    with pytest.raises(
        ValueError, match="the model has 6 joints but the parameter space's robot has 3"
    ):
        paper_space(cbh_dyn).parameters_of(ur5_dyn)


# -- make_parameter_space ----------------------------------------------------------------
def test_make_parameter_space_by_name(cbh_dyn, cbh_closed_form):
    from adaptive_rfpt.dynamics.physical_space import LogCholeskySpace

    assert SPACE_NAMES == ("full", "split-gravity", "base", "base-split-gravity", "paper",
                           "log-cholesky")
    expected = {
        "full": (FullSpace, 30),
        "split-gravity": (SplitGravitySpace, 60),
        "base": (BaseSpace, 7),
        "base-split-gravity": (BaseSpace, 11),
        "paper": (LinearSpace, 5),
        "log-cholesky": (LogCholeskySpace, 30),
    }
    for name in SPACE_NAMES:
        space = make_parameter_space(name, cbh_dyn)
        kind, dim = expected[name]
        assert type(space) is kind, name
        assert space.dim == dim, name
        assert space.dynamics is cbh_dyn
    assert isinstance(make_parameter_space("paper", cbh_closed_form), ClosedFormPaperSpace)
    assert isinstance(make_parameter_space("base-split-gravity", cbh_dyn).parent, SplitGravitySpace)


def test_make_parameter_space_rejects_an_unknown_name(cbh_dyn):
    with pytest.raises(ValueError, match="unknown parameter space 'fancy'") as info:
        make_parameter_space("fancy", cbh_dyn)
    for name in SPACE_NAMES:
        assert name in str(info.value)


def test_make_parameter_space_needs_a_urdf_model_except_for_paper(cbh_closed_form):
    with pytest.raises(ValueError, match="needs a URDF model, not CartBeamHamperDynamics"):
        make_parameter_space("full", cbh_closed_form)


def test_random_states_are_seeded_and_within_limits(cbh_dyn):
    a, b = random_states(cbh_dyn, 5, seed=3), random_states(cbh_dyn, 5, seed=3)
    c = random_states(cbh_dyn, 5, seed=4)
    for (qa, dqa, ddqa), (qb, dqb, ddqb) in zip(a, b, strict=True):
        np.testing.assert_array_equal(qa, qb)
        np.testing.assert_array_equal(dqa, dqb)
        np.testing.assert_array_equal(ddqa, ddqb)
    assert not np.array_equal(a[0][0], c[0][0])
    qs = np.array([q for q, _, _ in random_states(cbh_dyn, 200, seed=0)])
    # The model's limits clipped to [-π, π] (the cart's rail is ±5 m).
    assert np.all(np.abs(qs) <= np.pi)
    assert np.abs(qs).max() > 3.0
