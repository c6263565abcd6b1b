"""The written-out symmetric-matrix laws of the safeguard against NumPy's LAPACK."""

import numpy as np
import pytest

from adaptive_rfpt.controllers.matrix_checks import (
    cholesky_succeeds,
    model_inertia,
    smallest_eigenvalue,
)


def _spd(rng, n, cond=1e3):
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    return (Q * np.geomspace(1.0, 1.0 / cond, n)) @ Q.T


@pytest.mark.parametrize("n", [1, 3, 7, 19])
def test_cholesky_and_smallest_eigenvalue(rng, n):
    for _ in range(20):
        A = _spd(rng, n) * rng.uniform(0.1, 100.0)
        L = np.zeros((n, n))
        assert cholesky_succeeds(A, 0.0, L)
        np.testing.assert_allclose(np.tril(L), np.linalg.cholesky(A), rtol=1e-10, atol=1e-13)
        lam = np.linalg.eigvalsh(A)
        assert smallest_eigenvalue(A, L) == pytest.approx(lam[0], rel=1e-10, abs=1e-13 * lam[-1])
        # shifted past the smallest eigenvalue: no longer positive definite
        assert cholesky_succeeds(A, 0.99 * lam[0], L)
        assert not cholesky_succeeds(A, 1.01 * lam[0], L)
        indefinite = A - 1.5 * lam[0] * np.eye(n)
        assert smallest_eigenvalue(indefinite, L) == pytest.approx(-0.5 * lam[0], rel=1e-8,
                                                                   abs=1e-13 * lam[-1])
    bad = np.eye(n)
    bad[0, 0] = np.nan
    assert not cholesky_succeeds(bad, 0.0, L)


def test_model_inertia_is_the_symmetrised_product(rng):
    B = rng.standard_normal((4, 4, 9))
    theta = rng.standard_normal(9)
    H = np.empty((4, 4))
    model_inertia(B, theta, H)
    A = B @ theta
    np.testing.assert_allclose(H, 0.5 * (A + A.T), rtol=1e-13, atol=1e-14)
    np.testing.assert_array_equal(H, H.T)
