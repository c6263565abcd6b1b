"""Ordinary and weighted least squares with standard deviations."""

from __future__ import annotations

import numpy as np

from adaptive_rfpt.identification.estimators import (
    ordinary_least_squares,
    weighted_least_squares,
)


def _problem(rng, samples=400, n=2, d=4):
    A = rng.standard_normal((samples * n, d)) * np.array([1.0, 10.0, 0.1, 3.0])
    theta = np.array([1.0, -0.5, 2.0, 0.25])
    return A, theta


def test_exact_data_give_exact_parameters():
    rng = np.random.default_rng(0)
    A, theta = _problem(rng)
    est = ordinary_least_squares(A, A @ theta, 2)
    np.testing.assert_allclose(est.theta, theta, rtol=1e-12)
    assert np.all(est.std < 1e-10)


def test_weighted_standard_deviations_match_the_spread_over_noise_seeds():
    rng = np.random.default_rng(1)
    A, theta = _problem(rng)
    sigma = np.array([0.01, 0.5])  # joint 1 is 50 times noisier
    rows = np.arange(len(A)) % 2
    estimates, stds, ols = [], [], []
    for seed in range(200):
        noise = np.random.default_rng(100 + seed).standard_normal(len(A)) * sigma[rows]
        b = A @ theta + noise
        est = weighted_least_squares(A, b, 2)
        estimates.append(est.theta)
        stds.append(est.std)
        ols.append(ordinary_least_squares(A, b, 2).theta)
    spread = np.std(estimates, axis=0)
    np.testing.assert_allclose(np.mean(stds, axis=0), spread, rtol=0.15)
    # Weighting by the joints' noise beats the ordinary fit on this data.
    assert np.all(spread < np.std(ols, axis=0))
    np.testing.assert_allclose(est.sigma, sigma, rtol=0.15)


def test_a_column_the_data_do_not_excite_is_flagged():
    rng = np.random.default_rng(2)
    A, theta = _problem(rng)
    A[:, 3] = 2.0 * A[:, 1]  # the log cannot tell parameter 3 from parameter 1
    est = ordinary_least_squares(A, A @ theta, 2)
    assert set(est.poorly_excited()) == {1, 3}
    assert est.condition > 1e12
    assert est.inflation[0] < 10 and est.inflation[2] < 10
