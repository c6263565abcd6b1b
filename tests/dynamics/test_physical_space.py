"""The log-cholesky space: the full space's parameters with link blocks, the adjoint
of φ ↦ J(φ), the pull-back of a gradient to η, and the per-link diagnostics."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_rfpt.dynamics import (
    SPACE_NAMES,
    FullSpace,
    has_physical_blocks,
    make_parameter_space,
)
from adaptive_rfpt.dynamics.log_cholesky import (
    log_cholesky_factor,
    log_cholesky_jacobian,
    log_cholesky_parameters,
    log_cholesky_pullback,
)
from adaptive_rfpt.dynamics.physical_space import (
    LogCholeskySpace,
    link_blocks_of,
    link_min_eigenvalues,
    singular_links,
)
from adaptive_rfpt.dynamics.pseudo_inertia import pseudo_inertia_adjoint, pseudo_inertia_of_link


def test_the_adjoint_of_the_pseudo_inertia_map(rng):
    """tr(W(g) J(φ)) = g · φ for every g, φ, and W is symmetric."""
    W, J = np.empty((4, 4)), np.empty((4, 4))
    for _ in range(50):
        g, phi = rng.standard_normal(10), rng.standard_normal(10)
        pseudo_inertia_adjoint(g, W)
        pseudo_inertia_of_link(phi, J)
        np.testing.assert_allclose(np.trace(W @ J), g @ phi, rtol=1e-12, atol=1e-12)
        np.testing.assert_array_equal(W, W.T)


def test_the_pullback_is_the_transposed_jacobian_times_the_gradient(rng):
    """(∂π/∂η)ᵀ g without the Jacobian equals the Jacobian's, and the Jacobian's
    columns match central differences of π."""
    U, W, out = np.empty((4, 4)), np.empty((4, 4)), np.empty(10)
    for _ in range(30):
        eta = rng.standard_normal((1, 10))
        g = rng.standard_normal(10)
        phi = np.empty((1, 10))
        log_cholesky_parameters(eta, phi)
        jac = np.empty((1, 10, 10))
        log_cholesky_jacobian(eta, jac)
        log_cholesky_factor(eta[0], U)
        pseudo_inertia_adjoint(g, W)
        log_cholesky_pullback(U, W, g @ phi[0], out)
        np.testing.assert_allclose(out, jac[0].T @ g, rtol=1e-10, atol=1e-10 * np.abs(out).max())
        h = 1e-6
        fd = np.empty(10)
        for j in range(10):
            plus, minus = eta.copy(), eta.copy()
            plus[0, j] += h
            minus[0, j] -= h
            a, b = np.empty((1, 10)), np.empty((1, 10))
            log_cholesky_parameters(plus, a)
            log_cholesky_parameters(minus, b)
            fd[j] = g @ (a[0] - b[0]) / (2 * h)
        np.testing.assert_allclose(out, fd, rtol=1e-6, atol=1e-6 * np.abs(out).max())


def test_the_space_is_the_full_space_with_link_blocks(ur5_dyn, draw_state):
    assert "log-cholesky" in SPACE_NAMES
    space = make_parameter_space("log-cholesky", ur5_dyn)
    full = FullSpace(ur5_dyn)
    assert isinstance(space, LogCholeskySpace) and space.names == full.names
    q, dq, ddq = draw_state(ur5_dyn)
    np.testing.assert_array_equal(space.regressor(q, dq, ddq), full.regressor(q, dq, ddq))
    np.testing.assert_array_equal(space.true_parameters(), full.true_parameters())
    blocks = space.physical_blocks()
    assert blocks.links == 6 and blocks.fixed_links == () and blocks.free_columns.size == 0
    np.testing.assert_array_equal(blocks.link_columns, np.arange(0, 60, 10))


def test_massless_links_are_fixed_and_the_flat_disc_is_singular(cbh_dyn):
    """The cart-beam-hamper: the beam has no mass (fixed), the hamper is a flat disc
    whose true J is singular (reachable only in the limit)."""
    space = make_parameter_space("log-cholesky", cbh_dyn)
    blocks = space.physical_blocks()
    assert blocks.link_names == ("cart", "hamper") and blocks.fixed_links == ("beam",)
    np.testing.assert_array_equal(blocks.fixed_columns, np.arange(10, 20))
    theta = space.true_parameters()
    assert singular_links(theta, blocks) == ["hamper"]
    eig = link_min_eigenvalues(theta, blocks.link_columns)
    assert eig[0] > 0 and abs(eig[1]) < 1e-12
    assert "fixed_links" in blocks.describe() and "fixed_reason" in blocks.describe()
    every = blocks.every_link()
    assert every.link_names == ("cart", "beam", "hamper") and every.fixed_links == ()
    np.testing.assert_array_equal(every.link_columns, [0, 10, 20])


def test_the_description_gives_a_reason_only_for_fixed_links(ur5_dyn):
    described = make_parameter_space("log-cholesky", ur5_dyn).physical_blocks().describe()
    assert described["fixed_links"] == [] and "fixed_reason" not in described


def test_link_blocks_of_other_spaces(ur5_dyn):
    assert link_blocks_of(make_parameter_space("base", ur5_dyn)) is None
    split = link_blocks_of(make_parameter_space("split-gravity", ur5_dyn))
    assert split.links == 6 and split.free_columns.size == 60  # the gravity copy
    full = link_blocks_of(FullSpace(ur5_dyn))
    assert full.links == 6 and full.free_columns.size == 0
    # a space with joint columns: its parent's links, the joint columns free
    for kind in ("full", "split-gravity"):
        augmented = make_parameter_space(kind, ur5_dyn, armature="all")
        blocks = link_blocks_of(augmented)
        parent = link_blocks_of(make_parameter_space(kind, ur5_dyn))
        assert blocks is not None and blocks.dim == augmented.dim
        np.testing.assert_array_equal(blocks.link_columns, parent.link_columns)
        np.testing.assert_array_equal(blocks.free_columns[-6:], np.arange(augmented.dim - 6,
                                                                          augmented.dim))
    assert link_blocks_of(make_parameter_space("base", ur5_dyn, armature="all")) is None


def test_one_predicate_for_the_physical_spaces(ur5_dyn):
    """has_physical_blocks: log-cholesky with or without joint columns, nothing else."""
    assert has_physical_blocks(make_parameter_space("log-cholesky", ur5_dyn))
    assert has_physical_blocks(make_parameter_space("log-cholesky", ur5_dyn, armature="all"))
    for kind in ("full", "split-gravity", "base"):
        assert not has_physical_blocks(make_parameter_space(kind, ur5_dyn))
        assert not has_physical_blocks(make_parameter_space(kind, ur5_dyn, armature="all"))


def test_link_min_eigenvalues_are_numpys(ur5_dyn, rng):
    space = make_parameter_space("log-cholesky", ur5_dyn)
    columns = space.physical_blocks().link_columns
    theta = space.true_parameters() + 0.1 * rng.standard_normal((3, space.dim))
    eig = link_min_eigenvalues(theta, columns)
    J = np.empty((4, 4))
    for row in range(3):
        for i, c in enumerate(columns):
            pseudo_inertia_of_link(theta[row, c:c + 10], J)
            assert eig[row, i] == pytest.approx(np.linalg.eigvalsh(J)[0], rel=1e-9, abs=1e-12)


def test_joint_columns_on_the_log_cholesky_space_are_free(ur5_dyn):
    """docs/method.md §15/§16: the joint columns come after the links' 60 and are the
    free columns of the blocks; the links' blocks are the parent's."""
    space = make_parameter_space("log-cholesky", ur5_dyn, armature="all",
                                 viscous=["elbow_joint"])
    blocks = space.physical_blocks()
    assert space.dim == 60 + 6 + 1 and blocks.dim == space.dim
    np.testing.assert_array_equal(blocks.free_columns, np.arange(60, 67))
    np.testing.assert_array_equal(blocks.link_columns,
                                  make_parameter_space("log-cholesky", ur5_dyn)
                                  .physical_blocks().link_columns)
    np.testing.assert_array_equal(link_blocks_of(space).free_columns, blocks.free_columns)
    assert space.names[60:62] == ["shoulder_pan_joint.I_a", "shoulder_lift_joint.I_a"]
    assert space.names[-1] == "elbow_joint.F_v"
