"""The preallocating regressors of every parameter space: raw blocks times a column map.

- ``*_into`` == the allocating methods, and those == the plain Pinocchio
  compositions (bit for bit where the map only selects, stacks or applies
  the paper's ±1, 1/g entries);
- the inertia basis reproduces ``H(q)``;
- the X-block (armature, viscous, Coulomb, offset columns) on a hand-made map;
- one-joint robots; the forward-dynamics plan.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from adaptive_rfpt.dynamics import (
    BaseSpace,
    CartBeamHamperDynamics,
    ClosedFormPaperSpace,
    ColumnMap,
    FullSpace,
    PinocchioTerms,
    RigidBodyDynamics,
    SingularInertiaError,
    SplitGravitySpace,
    make_parameter_space,
    paper_space,
)
from adaptive_rfpt.dynamics.column_maps import (
    assemble_regressor,
    assemble_slotine_li,
    polarization_velocities,
)
from adaptive_rfpt.robots import load_robot

SPACES = ("full", "split-gravity", "base", "base-split-gravity")


def _spaces(cbh_dyn, ur5_dyn):
    out = [(name, make_parameter_space(name, ur5_dyn)) for name in SPACES]
    out.append(("paper", paper_space(cbh_dyn)))
    out.append(("closed-form", ClosedFormPaperSpace(CartBeamHamperDynamics())))
    return out


def test_into_methods_equal_the_allocating_ones(cbh_dyn, ur5_dyn, rng):
    for name, space in _spaces(cbh_dyn, ur5_dyn):
        n = space.dynamics.n
        q, dq, v, a = (rng.standard_normal(n) for _ in range(4))
        out = np.full((n, space.dim), np.nan)
        space.regressor_into(q, dq, a, out)
        np.testing.assert_array_equal(out, space.regressor(q, dq, a), err_msg=name)
        space.slotine_li_regressor_into(q, dq, v, a, out)
        np.testing.assert_array_equal(out, space.slotine_li_regressor(q, dq, v, a),
                                      err_msg=name)
        basis = space.new_inertia_basis()
        basis.values[:] = np.nan
        space.inertia_basis_into(q, basis)
        np.testing.assert_array_equal(basis.dense(), space.inertia_basis(q), err_msg=name)


def test_regressors_equal_the_pinocchio_compositions_bit_for_bit(cbh_dyn, ur5_dyn, rng):
    q, dq, v, a = (rng.standard_normal(6) for _ in range(4))
    full = FullSpace(ur5_dyn)
    np.testing.assert_array_equal(full.regressor(q, dq, a), ur5_dyn.regressor(q, dq, a))
    np.testing.assert_array_equal(full.slotine_li_regressor(q, dq, v, a),
                                  ur5_dyn.slotine_li_regressor(q, dq, v, a))
    base = BaseSpace(full, samples=60)
    np.testing.assert_array_equal(base.regressor(q, dq, a),
                                  ur5_dyn.regressor(q, dq, a)[:, base.independent])
    q, dq, v, a = (rng.standard_normal(3) for _ in range(4))
    split = SplitGravitySpace(cbh_dyn)
    gravity = cbh_dyn.gravity_regressor(q)
    np.testing.assert_array_equal(
        split.regressor(q, dq, a), np.hstack([cbh_dyn.inertial_regressor(q, dq, a), gravity]))
    stacked_y = np.hstack([cbh_dyn.inertial_slotine_li_regressor(q, dq, v, a), gravity])
    np.testing.assert_array_equal(split.slotine_li_regressor(q, dq, v, a), stacked_y)
    paper = paper_space(cbh_dyn)
    np.testing.assert_array_equal(paper.slotine_li_regressor(q, dq, v, a), stacked_y @ paper.T)
    # ... and the closed form of docs/method.md §2
    closed = ClosedFormPaperSpace(CartBeamHamperDynamics())
    np.testing.assert_allclose(paper.regressor(q, dq, a), closed.regressor(q, dq, a),
                               rtol=1e-12, atol=1e-12)


def test_inertia_basis_gives_the_inertia_matrix(cbh_dyn, ur5_dyn, rng):
    for name, space in _spaces(cbh_dyn, ur5_dyn):
        q = rng.uniform(-1.0, 1.0, space.dynamics.n)
        H = space.inertia_basis(q) @ space.true_parameters()
        np.testing.assert_allclose(H, space.dynamics.inertia(q), rtol=1e-9, atol=1e-10,
                                   err_msg=name)


def _extras_map(n: int):
    """Full-space R-block, no G, and four extra columns with their own parameters."""
    extras = [(0, "armature"), (1, "viscous"), (2, "coulomb", 0.05), (0, "offset")]
    r = 10 * n
    M = np.zeros((r + len(extras), r + len(extras)))
    M[:r, :r] = np.eye(r)
    M[r:, r:] = np.diag([1.0, 2.0, -3.0, 0.5])  # scaled extra parameters
    return ColumnMap(M, n=n, r_width=r, extras=extras), extras


def _extra_columns(n, extras, scales, velocity, acceleration, dq):
    X = np.zeros((n, len(extras)))
    for m, spec in enumerate(extras):
        j, kind = spec[0], spec[1]
        X[j, m] = {"armature": acceleration[j], "viscous": velocity[j],
                   "coulomb": math.tanh(dq[j] / (spec[2] if len(spec) > 2 else 1e-3)),
                   "offset": 1.0}[kind]
    return X * scales


def test_extra_columns_on_a_hand_made_map(ur5_dyn, rng):
    n = ur5_dyn.n
    cmap, extras = _extras_map(n)
    terms = PinocchioTerms(ur5_dyn.model, cmap)
    nz, ex, P, M, G = terms.arrays
    q, dq, v, a = (rng.standard_normal(n) for _ in range(4))
    scales = np.array([1.0, 2.0, -3.0, 0.5])
    # Y(q, dq, v, a): armature a_j, viscous v_j, coulomb tanh(dq_j / scale), offset 1
    plus, minus = np.empty(n), np.empty(n)
    polarization_velocities(dq, v, plus, minus)
    np.testing.assert_array_equal(plus, 0.5 * (dq + v))
    terms.slotine_li_blocks(q, dq, v, a, plus, minus)
    Y = np.empty((n, cmap.dim))
    assemble_slotine_li(nz, ex, P, M, G, dq, v, a, Y)
    np.testing.assert_array_equal(Y[:, :10 * n], ur5_dyn.slotine_li_regressor(q, dq, v, a))
    np.testing.assert_allclose(Y[:, 10 * n:], _extra_columns(n, extras, scales, v, a, dq),
                               rtol=1e-15, atol=0)
    # Z(q, dq, ddq): armature ddq_j, viscous dq_j, coulomb tanh(dq_j / scale), offset 1
    terms.response_blocks(q, dq, a)
    Z = np.empty((n, cmap.dim))
    assemble_regressor(nz, ex, P, G, dq, a, Z)
    np.testing.assert_array_equal(Z[:, :10 * n], ur5_dyn.regressor(q, dq, a))
    np.testing.assert_allclose(Z[:, 10 * n:], _extra_columns(n, extras, scales, dq, a, dq),
                               rtol=1e-15, atol=0)
    # inertia basis: only the armature column, 1 in (joint, joint) times its scale
    basis = terms.new_inertia_basis()
    terms.inertia_basis_into(q, basis)
    B = basis.dense()
    np.testing.assert_allclose(B[:, :, :10 * n] @ ur5_dyn.inertial_parameters(),
                               ur5_dyn.inertia(q), rtol=1e-12, atol=1e-12)
    expected = np.zeros((n, n, 4))
    expected[0, 0, 0] = 1.0
    np.testing.assert_array_equal(B[:, :, 10 * n:], expected)
    np.testing.assert_allclose(cmap.matrix(), np.pad(np.eye(10 * n), (0, 4)) +
                               np.pad(np.diag(scales), (10 * n, 0)))


def test_column_map_operations_and_checks():
    M = np.array([[1.0, 0.0], [0.0, 2.0], [3.0, 0.0]])
    cmap = ColumnMap(M, n=1, r_width=2, extras=[(0, "offset")])
    np.testing.assert_array_equal(cmap.matrix(), M)
    np.testing.assert_array_equal(cmap.select([1]).matrix(), M[:, [1]])
    T = np.array([[1.0], [-1.0]])
    np.testing.assert_array_equal(cmap.compose(T).matrix(), M @ T)
    assert cmap.select([1]).x_width == 1
    with pytest.raises(ValueError, match="kind"):
        ColumnMap(M, n=1, r_width=2, extras=[(0, "magnetic")])
    with pytest.raises(ValueError, match="joint"):
        ColumnMap(M, n=1, r_width=2, extras=[(3, "offset")])
    with pytest.raises(ValueError, match="rows"):
        ColumnMap(M, n=1, r_width=2)


def test_one_joint_robots_have_regressors_and_an_inertia_basis(rng):
    robot = load_robot("cart_beam_hamper", lock_joints=["beam", "hamper"])
    dyn = RigidBodyDynamics(robot)
    assert dyn.n == 1
    assert dyn.regressor(np.zeros(1), np.ones(1), np.ones(1)).shape == (1, 10)
    for name in SPACES:
        space = make_parameter_space(name, dyn)
        q, dq, v, a = (rng.standard_normal(1) for _ in range(4))
        theta = space.true_parameters()
        np.testing.assert_allclose(space.regressor(q, dq, a) @ theta,
                                   dyn.inverse_dynamics(q, dq, a), rtol=1e-10, err_msg=name)
        np.testing.assert_allclose(space.slotine_li_regressor(q, dq, v, a) @ theta,
                                   dyn.inertia(q) @ a + dyn.coriolis(q, dq) @ v + dyn.gravity(q),
                                   rtol=1e-10, err_msg=name)
        np.testing.assert_allclose(space.inertia_basis(q) @ theta, dyn.inertia(q), rtol=1e-10)
    # the cart alone: its mass is all there is to identify
    assert make_parameter_space("base", dyn).dim == 1


def test_forward_dynamics_plan(ur5_dyn, cbh_closed_form, rng):
    for dyn in (ur5_dyn, cbh_closed_form):
        n = dyn.n
        q, dq, tau = np.empty(n), np.empty(n), np.empty(n)
        plan = dyn.forward_dynamics_plan(q, dq, tau)
        ddq = plan.ddq
        for _ in range(3):  # the bound arrays are read at each call
            q[:], dq[:], tau[:] = rng.standard_normal((3, n))
            plan.call()
            assert plan.ddq is ddq
            np.testing.assert_allclose(ddq, dyn.forward_dynamics(q, dq, tau), rtol=1e-10,
                                       atol=1e-12)
    # a singular or non-finite case: NaN in ddq, and the dynamics' own message
    plan = ur5_dyn.forward_dynamics_plan(np.zeros(6), np.zeros(6), np.full(6, np.nan))
    plan.call()
    assert not np.all(np.isfinite(plan.ddq))
    assert isinstance(plan.failure(), SingularInertiaError)
    assert "not finite" in str(plan.failure())


def test_terms_have_blocks_of_their_own(ur5_dyn, rng):
    """Two terms of one space, and the space's own regressor calls, never share a buffer."""
    space = make_parameter_space("full", ur5_dyn)
    a, b = space.regressor_terms(), space.regressor_terms()
    assert not np.shares_memory(a.P, b.P) and not np.shares_memory(a.P, a.M)
    q, dq, ddq = (rng.standard_normal(6) for _ in range(3))
    a.response_blocks(q, dq, ddq)
    kept = a.P.copy()
    space.regressor(q, dq + 1.0, ddq)
    b.response_blocks(q, dq + 2.0, ddq)
    pin.aba(ur5_dyn.model, ur5_dyn.data, q, dq, ddq)
    np.testing.assert_array_equal(a.P, kept)


def test_the_prediction_block_is_the_regressor_at_the_previous_state(cbh_dyn, ur5_dyn, rng):
    """The composite law's block (docs/method.md §18): with the torque's G-block at the
    same ``q``, it assembles to ``Z(q, dq, ddq)``, in a buffer of its own."""
    for name, space in _spaces(cbh_dyn, ur5_dyn):
        terms, n = space.regressor_terms(), space.dynamics.n
        (PreviousT,) = terms.prediction_arrays()
        q, dq, ddq = (rng.standard_normal(n) for _ in range(3))
        terms.response_blocks(q, np.zeros(n), np.zeros(n))  # the G-block at q
        terms.prediction_blocks(q, dq, ddq)
        assert not np.shares_memory(PreviousT, terms.P), name
        nonzeros, extras, _, _, GT = terms.arrays
        out = np.empty((n, space.dim))
        assemble_regressor(nonzeros, extras, PreviousT, GT, dq, ddq, out)
        np.testing.assert_allclose(out, space.regressor(q, dq, ddq), rtol=1e-12,
                                   atol=1e-12, err_msg=name)
