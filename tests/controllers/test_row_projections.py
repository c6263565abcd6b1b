"""Four rows at a time (Gram-Schmidt, products): the numbers of one row at a time, bit for bit."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from adaptive_rfpt.controllers.row_projections import rows_times
from adaptive_rfpt.controllers.tuning import gram_schmidt_projection, transposed_times
from adaptive_rfpt.robots import load_robot


def one_row_at_a_time(Z, b, epsilon):
    """The law of docs/method.md §8 written row by row, each sum in column order."""
    Z, b = np.array(Z, dtype=float), np.array(b, dtype=float)
    n, p = Z.shape
    norms2 = np.zeros(n)
    for i in range(n):
        for j in range(i):
            if norms2[j] > epsilon:
                d = 0.0
                for k in range(p):
                    d += Z[i, k] * Z[j, k]
                c = d / norms2[j]
                for k in range(p):
                    Z[i, k] -= c * Z[j, k]
                b[i] -= c * b[j]
        d = 0.0
        for k in range(p):
            d += Z[i, k] * Z[i, k]
        norms2[i] = d
    w = b / (norms2 + epsilon)
    out = np.zeros(p)
    for k in range(p):
        acc = 0.0
        for i in range(n):
            acc += Z[i, k] * w[i]
        out[k] = acc
    return out, Z, w, norms2


@pytest.mark.parametrize("n", [1, 3, 4, 5, 9, 12])
def test_four_rows_at_a_time_is_one_row_at_a_time(n):
    rng = np.random.default_rng(n)
    p = 23
    Z = rng.standard_normal((n, p)) * rng.uniform(0.01, 10.0, size=(n, 1))
    Z[:, rng.random(p) < 0.3] = 0.0  # columns no joint moves (zeros, as in a regressor)
    if n > 4:
        Z[4] = 2.0 * Z[1] - Z[0]  # a dependent row: its norm drops below epsilon
    b = rng.standard_normal(n)
    want, want_Z, want_w, want_norms2 = one_row_at_a_time(Z, b, 1e-6)
    Zc, bc, norms2, out = Z.copy(), b.copy(), np.zeros(n), np.zeros(p)
    gram_schmidt_projection(Zc, bc, 1e-6, norms2, out)
    if n > 4:
        assert want_norms2[4] < 1e-6  # the dependent row was skipped as a direction
    np.testing.assert_array_equal(out, want)
    np.testing.assert_array_equal(Zc, want_Z)
    np.testing.assert_array_equal(bc, want_w)
    np.testing.assert_array_equal(norms2, want_norms2)


def test_a_big_robots_regressor_gives_the_same_numbers():
    """tiago's joint-torque regressor (48 joints, 480 columns, 18 % non-zero)."""
    model = load_robot("tiago").model
    rng = np.random.default_rng(3)
    q = pin.neutral(model) + 0.3 * rng.standard_normal(model.nv)
    Z = pin.computeJointTorqueRegressor(model, model.createData(), q,
                                        rng.standard_normal(model.nv),
                                        rng.standard_normal(model.nv)).copy()
    b = rng.standard_normal(model.nv)
    want = one_row_at_a_time(Z, b, 1e-6)[0]
    out = np.zeros(Z.shape[1])
    gram_schmidt_projection(Z.copy(), b.copy(), 1e-6, np.zeros(Z.shape[0]), out)
    np.testing.assert_array_equal(out, want)


@pytest.mark.parametrize("n", [1, 3, 4, 7, 8])
def test_products_four_rows_at_a_time_are_row_by_row(n):
    rng = np.random.default_rng(10 + n)
    A = rng.standard_normal((n, 37)) * rng.uniform(0.01, 100.0, size=(1, 37))
    x = rng.standard_normal(37)
    out = np.zeros(n)
    rows_times(A, x, out)
    want = np.zeros(n)
    for i in range(n):
        acc = 0.0
        for k in range(37):
            acc += A[i, k] * x[k]
        want[i] = acc
    np.testing.assert_array_equal(out, want)
    back = np.zeros(37)
    transposed_times(A, out, back)
    want_back = np.zeros(37)
    for k in range(37):
        acc = 0.0
        for i in range(n):
            acc += A[i, k] * out[i]
        want_back[k] = acc
    np.testing.assert_array_equal(back, want_back)
