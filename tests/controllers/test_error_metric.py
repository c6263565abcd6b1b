"""The error metric of docs/method.md §5."""

import numpy as np
import pytest

from adaptive_rfpt.controllers import ErrorMetric, GainError


def _draw(rng, n=3):
    return [rng.standard_normal(n) for _ in range(5)]


@pytest.mark.parametrize(
    "Lambda",
    [
        10.0,
        np.array([5.0, 10.0, 20.0]),
        np.array([[10.0, 1.0, 0.0], [1.0, 8.0, 0.5], [0.0, 0.5, 6.0]]),
    ],
)
def test_metric_identities(rng, Lambda):
    metric = ErrorMetric(Lambda, 3)
    metric.reset(rng.standard_normal(3))
    q, dq, qN, dqN, ddqN = _draw(rng)
    s = metric.signals(q, dq, qN, dqN, ddqN)
    L = metric.Lambda
    # v − dq = S (the [fix] of docs/method.md §5)
    np.testing.assert_allclose(s.v - dq, s.S, atol=1e-12)
    e, de, xi = qN - q, dqN - dq, metric.xi
    np.testing.assert_allclose(s.S, de + 2 * L @ e + L @ L @ xi, atol=1e-12)
    # ddq_des = ddqN + 3Λde + 3Λ²e + Λ³ξ: the kinematic block (d/dt + Λ)³ ξ = 0
    expected = ddqN + 3 * L @ de + 3 * L @ L @ e + L @ L @ L @ xi
    np.testing.assert_allclose(s.ddq_des, expected, rtol=1e-12, atol=1e-9)
    # dv is the time derivative of v along the motion: ddqN + 2Λde + Λ²e
    np.testing.assert_allclose(s.dv, ddqN + 2 * L @ de + L @ L @ e, atol=1e-9)


def test_scalar_vector_matrix_gains_agree(rng):
    args = _draw(rng)
    outs = [ErrorMetric(g, 3).signals(*args) for g in (4.0, np.full(3, 4.0), 4.0 * np.eye(3))]
    for out in outs[1:]:
        np.testing.assert_allclose(out.ddq_des, outs[0].ddq_des, rtol=1e-14)


def test_integrate_is_explicit_euler():
    metric = ErrorMetric(1.0, 2)
    metric.integrate(np.array([1.0, -2.0]), 0.5)
    metric.integrate(np.array([1.0, 0.0]), 0.5)
    np.testing.assert_allclose(metric.xi, [1.0, -1.0])


@pytest.mark.parametrize("bad", [-1.0, 0.0, np.array([1.0, -1.0, 1.0]), np.ones(2), np.nan])
def test_invalid_lambda(bad):
    with pytest.raises(GainError, match="Lambda"):
        ErrorMetric(bad, 3)
