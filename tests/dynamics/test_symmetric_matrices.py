"""Jacobi eigen-decomposition, exp / sqrt, the exponential-map step, the smallest
eigenvalue, Cholesky and inverse of small symmetric matrices, against NumPy's LAPACK."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_rfpt.dynamics.symmetric_matrices import (
    cholesky,
    exponential_map_step,
    smallest_eigenvalue,
    smallest_eigenvalues,
    spd_inverse,
    symmetric_eigen,
    symmetric_exp,
    symmetric_sqrt,
)


def random_symmetric(rng, n=4) -> np.ndarray:
    a = rng.standard_normal((n, n))
    return a + a.T


def random_spd(rng, n=4, spread=1.0) -> np.ndarray:
    """V diag(10^u) Vᵀ with u uniform in ±spread/2."""
    v, _ = np.linalg.qr(rng.standard_normal((n, n)))
    return v @ np.diag(10.0 ** rng.uniform(-spread / 2, spread / 2, n)) @ v.T


def eig(A):
    w, V = np.empty(len(A)), np.empty_like(A)
    sweeps = symmetric_eigen(A, w, V)
    return w, V, sweeps


def reference_function(A, f):
    w, V = np.linalg.eigh(A)
    return V @ np.diag(f(w)) @ V.T


SPECIAL = {
    "zero": np.zeros((4, 4)),
    "identity": np.eye(4),
    "diagonal unsorted": np.diag([3.0, -1.0, 2.0, 0.5]),
    "repeated eigenvalue": np.diag([2.0, 2.0, 2.0, -1.0]) + 1e-300,
    "rank one": np.outer([1.0, 2.0, -1.0, 0.5], [1.0, 2.0, -1.0, 0.5]),
    "graded": np.diag([1e-9, 1e-3, 1.0, 1e6]),
}


@pytest.mark.parametrize("A", list(SPECIAL.values()) + [None] * 20,
                         ids=list(SPECIAL) + [f"random{i}" for i in range(20)])
def test_eigen_decomposition_is_lapacks(A, rng):
    if A is None:
        A = random_symmetric(rng) if rng.uniform() < 0.5 else random_spd(rng, spread=8)
    w, V, sweeps = eig(A)
    scale = max(np.abs(A).max(), 1e-300)
    np.testing.assert_allclose(w, np.linalg.eigvalsh(A), rtol=0, atol=1e-13 * scale)
    assert np.all(np.diff(w) >= 0.0)
    np.testing.assert_allclose(V.T @ V, np.eye(4), rtol=0, atol=1e-14)
    np.testing.assert_allclose(V @ np.diag(w) @ V.T, A, rtol=0, atol=1e-13 * scale)
    assert sweeps <= 10
    # the Householder-bisection smallest eigenvalue agrees with the Jacobi one
    lam = smallest_eigenvalue(A, np.empty((4, 4)))
    np.testing.assert_allclose(lam, w[0], rtol=0, atol=1e-13 * scale)


def test_batched_smallest_eigenvalues(rng):
    J = np.array([random_symmetric(rng) for _ in range(7)])
    out = np.empty(7)
    smallest_eigenvalues(J, out)
    np.testing.assert_allclose(out, [np.linalg.eigvalsh(a)[0] for a in J], rtol=0, atol=1e-13)


def test_other_sizes_work_too(rng):
    for n in (1, 2, 3, 6):
        A = random_symmetric(rng, n)
        w, V, _ = eig(A)
        np.testing.assert_allclose(w, np.linalg.eigvalsh(A), rtol=0, atol=1e-13)


def test_exp_and_sqrt(rng):
    for _ in range(20):
        A = random_symmetric(rng)
        out = np.empty((4, 4))
        symmetric_exp(A, out)
        expected = reference_function(A, np.exp)
        np.testing.assert_allclose(out, expected, rtol=0, atol=1e-13 * np.abs(expected).max())
        P = random_spd(rng, spread=6)
        assert symmetric_sqrt(P, out)
        np.testing.assert_allclose(out @ out, P, rtol=0, atol=1e-13 * np.abs(P).max())
        np.testing.assert_array_equal(out, out.T)
    assert not symmetric_sqrt(np.diag([1.0, 2.0, -1e-9, 3.0]), out)
    assert not symmetric_sqrt(np.zeros((4, 4)), out)


def test_cholesky_and_inverse(rng):
    for _ in range(20):
        A = random_spd(rng, spread=6)
        L, inv = np.empty((4, 4)), np.empty((4, 4))
        assert cholesky(A, 0.0, L)
        np.testing.assert_allclose(np.tril(L), np.linalg.cholesky(A), rtol=0,
                                   atol=1e-13 * np.sqrt(np.abs(A).max()))
        assert spd_inverse(A, inv)
        np.testing.assert_array_equal(inv, inv.T)
        np.testing.assert_allclose(inv @ A, np.eye(4), rtol=0, atol=1e-9)
    indefinite = np.diag([1.0, 1.0, -1.0, 1.0])
    assert not cholesky(indefinite, 0.0, L) and not spd_inverse(indefinite, inv)


# -- the exponential-map step --------------------------------------------------------------
def reference_step(J, G, delta):
    S = reference_function(J, np.sqrt)
    return S @ reference_function(delta * S @ G @ S, np.exp) @ S


def test_exponential_map_step_is_the_formula(rng):
    J = np.array([random_spd(rng, spread=4) for _ in range(6)])
    G = np.array([random_symmetric(rng) for _ in range(6)])
    out = np.empty_like(J)
    assert exponential_map_step(J, G, 0.3, out) == -1
    for k in range(6):
        expected = reference_step(J[k], G[k], 0.3)
        np.testing.assert_allclose(out[k], expected, rtol=0, atol=1e-12 * np.abs(expected).max())
        np.testing.assert_array_equal(out[k], out[k].T)


def test_exponential_map_step_is_the_natural_gradient_step_to_first_order(rng):
    J = np.array([random_spd(rng)])
    G = np.array([random_symmetric(rng)])
    out = np.empty_like(J)
    errors = []
    for delta in (1e-2, 1e-3):
        exponential_map_step(J, G, delta, out)
        errors.append(np.abs(out[0] - (J[0] + delta * J[0] @ G[0] @ J[0])).max())
    # the remainder is second order: 100 times smaller for a 10 times smaller step
    assert errors[1] < 0.02 * errors[0]


def test_exponential_map_keeps_the_pseudo_inertia_positive_definite_from_a_bad_start(rng):
    """From a nearly singular J (λ from 1e-8 to 10): a step straight at the
    boundary, where J + δ J G J leaves the cone, only shrinks J; then 100 random
    steps of size 0.3 in the metric (|δ J^½ G J^½| = 0.3) keep J ≻ 0."""
    v, _ = np.linalg.qr(rng.standard_normal((4, 4)))
    J = np.array([v @ np.diag([1e-8, 1e-3, 1.0, 10.0]) @ v.T])
    inverse = np.empty((4, 4))
    assert spd_inverse(J[0], inverse)
    G = np.array([-5.0 * inverse])
    out = np.empty_like(J)
    assert exponential_map_step(J, G, 1.0, out) == -1
    assert np.linalg.eigvalsh(J[0] + J[0] @ G[0] @ J[0])[0] < 0.0  # the plain step: -4 J
    # (to the accuracy of J⁻¹, whose condition number is 1e9)
    np.testing.assert_allclose(out[0], np.exp(-5.0) * J[0], rtol=0,
                               atol=1e-6 * np.exp(-5.0) * np.abs(J[0]).max())
    J = out.copy()
    S = np.empty((4, 4))
    for _ in range(100):
        X = random_symmetric(rng)
        assert symmetric_sqrt(J[0], S)
        S_inv = np.linalg.inv(S)
        G = np.array([S_inv @ X @ S_inv / np.abs(X).max()])
        assert exponential_map_step(J, G, 0.3, out) == -1
        J = out.copy()
        assert smallest_eigenvalue(J[0], np.empty((4, 4))) > 0.0
        assert np.linalg.eigvalsh(J[0])[0] > 0.0
        np.testing.assert_array_equal(J[0], J[0].T)


def test_exponential_map_step_reports_a_non_positive_definite_link(rng):
    J = np.array([random_spd(rng), np.diag([1.0, -1.0, 1.0, 1.0]), random_spd(rng)])
    G = np.array([random_symmetric(rng) for _ in range(3)])
    out = np.empty_like(J)
    assert exponential_map_step(J, G, 0.1, out) == 1
    np.testing.assert_array_equal(out[1], J[1])
    np.testing.assert_allclose(out[2], reference_step(J[2], G[2], 0.1), rtol=0, atol=1e-11)


def _spd_of_condition(rng, n, cond=1e3):
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    return (Q * np.geomspace(1.0, 1.0 / cond, n)) @ Q.T


@pytest.mark.parametrize("n", [1, 3, 7, 19])
def test_shifted_cholesky_and_smallest_eigenvalue(rng, n):
    """The inertia safeguard's tests (docs/method.md §9) on matrices of any size:
    ``A − shift·I`` positive definite exactly when the shift is below ``λ_min``."""
    for _ in range(20):
        A = _spd_of_condition(rng, n) * rng.uniform(0.1, 100.0)
        L = np.zeros((n, n))
        assert cholesky(A, 0.0, L)
        np.testing.assert_allclose(np.tril(L), np.linalg.cholesky(A), rtol=1e-10, atol=1e-13)
        lam = np.linalg.eigvalsh(A)
        assert smallest_eigenvalue(A, L) == pytest.approx(lam[0], rel=1e-10, abs=1e-13 * lam[-1])
        assert cholesky(A, 0.99 * lam[0], L)
        assert not cholesky(A, 1.01 * lam[0], L)
        indefinite = A - 1.5 * lam[0] * np.eye(n)
        assert smallest_eigenvalue(indefinite, L) == pytest.approx(-0.5 * lam[0], rel=1e-8,
                                                                   abs=1e-13 * lam[-1])
    bad = np.eye(n)
    bad[0, 0] = np.nan
    assert not cholesky(bad, 0.0, L)
    assert np.isnan(smallest_eigenvalue(np.full((n, n), np.inf), L))
