"""The inertia basis by its non-zero blocks: the numbers of the dense basis, bit for bit.

The reference is the dense law the blocks replaced, written here: ``B[:, j, k]``
summed over column k's non-zeros of the map in order from ``Z(q, 0, e_j)``'s raw
block, and ``H[i, j] = Σ_k B[i, j, k] Θ_k`` summed over k in order.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from adaptive_rfpt.controllers.model_inertia import model_inertia
from adaptive_rfpt.dynamics import RigidBodyDynamics, make_parameter_space
from adaptive_rfpt.dynamics.inertia_basis import InertiaBasis
from adaptive_rfpt.robots import load_robot


def dense_basis(space, q):
    """The dense law: every entry of every column, summed over the map's non-zeros."""
    cmap = space.column_map()
    model = space.dynamics.model.copy()
    model.gravity.linear = np.zeros(3)
    data = model.createData()
    n, r, g = cmap.n, cmap.r_width, cmap.g_width
    B = np.zeros((n, n, cmap.dim))
    for j in range(n):
        raw = pin.computeJointTorqueRegressor(model, data, q, np.zeros(n), np.eye(n)[j])
        for nz in cmap.nonzeros:
            k, c, value = int(nz["column"]), int(nz["raw"]), float(nz["value"])
            for i in range(n):
                if c < r:
                    term = raw[i, c] * value
                elif c < r + g:
                    term = 0.0 * value
                else:
                    x = cmap.extras[c - r - g]
                    term = (1.0 if x["kind"] == 0 and x["joint"] == j == i else 0.0) * value
                B[i, j, k] += term
    return B


def dense_inertia(B, theta):
    n = B.shape[0]
    A = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            acc = 0.0
            for k in range(B.shape[2]):
                acc += B[i, j, k] * theta[k]
            A[i, j] = acc
    H = A.copy()
    for i in range(n):
        for j in range(i):
            H[i, j] = H[j, i] = 0.5 * (A[i, j] + A[j, i])
    return H


@pytest.fixture(scope="module")
def tiago_full():
    """tiago's full space: 48 joints on a tree with many branches (its hand)."""
    return make_parameter_space("full", RigidBodyDynamics(load_robot("tiago")))


def test_blocks_are_the_dense_basis_and_small_on_a_tree(tiago_full):
    space = tiago_full
    rng = np.random.default_rng(5)
    q = pin.neutral(space.dynamics.model) + 0.4 * rng.standard_normal(space.dynamics.n)
    basis = space.new_inertia_basis()
    space.inertia_basis_into(q, basis)
    want = dense_basis(space, q)
    np.testing.assert_array_equal(basis.dense(), want)
    assert basis.stored < 0.1 * want.size  # what the blocks save on tiago
    theta = space.true_parameters() * rng.uniform(0.5, 1.5, space.dim)
    H = np.empty((space.dynamics.n,) * 2)
    model_inertia(basis.kernel_data, theta, H)
    np.testing.assert_array_equal(H, dense_inertia(want, theta))


def test_blocks_give_the_inertia_matrix(tiago_full):
    space = tiago_full
    q = pin.neutral(space.dynamics.model) + 0.2
    H = np.empty((space.dynamics.n,) * 2)
    model_inertia(space.inertia_basis_at(q).kernel_data, space.true_parameters(), H)
    np.testing.assert_allclose(H, space.dynamics.inertia(q), rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("name", ["base", "split-gravity", "base-split-gravity"])
def test_other_maps_are_the_dense_basis(ur5_dyn, rng, name):
    space = make_parameter_space(name, ur5_dyn)
    q = rng.standard_normal(ur5_dyn.n)
    np.testing.assert_array_equal(space.inertia_basis(q), dense_basis(space, q))


def test_rows_out_of_range_are_refused():
    with pytest.raises(ValueError, match="rows"):
        InertiaBasis([[0, 3]], 2)
