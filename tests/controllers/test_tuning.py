"""Tuning laws of docs/method.md §8: Gram-Schmidt projection and Lyapunov."""

import numpy as np
import pytest

from adaptive_rfpt.controllers import GainError, GeometricTuning, LyapunovTuning, gram_schmidt_step


def test_gram_schmidt_is_projection_on_row_space(rng):
    """With b = Z (Θ − Θ^), the step is the projection of Θ − Θ^ on the rows of Z."""
    Z = rng.standard_normal((3, 7))
    delta = rng.standard_normal(7)
    step = gram_schmidt_step(Z, Z @ delta, epsilon=1e-14)
    projector = np.linalg.pinv(Z) @ Z
    np.testing.assert_allclose(step, projector @ delta, rtol=1e-9, atol=1e-10)


def test_gram_schmidt_skips_dependent_rows(rng):
    """A row that repeats an earlier one adds nothing (its z~ is ~0, weighted by ε)."""
    z = rng.standard_normal((2, 5))
    Z = np.vstack([z, z[0]])
    delta = rng.standard_normal(5)
    step = gram_schmidt_step(Z, Z @ delta, epsilon=1e-6)
    # ε = 1e-6 against ‖z~‖² ~ 1 bounds the relative deviation by ~1e-5
    np.testing.assert_allclose(step, np.linalg.pinv(z) @ z @ delta, rtol=2e-5, atol=1e-8)


def test_gram_schmidt_zero_rows_regularised():
    step = gram_schmidt_step(np.zeros((3, 4)), np.ones(3), epsilon=1e-6)
    np.testing.assert_array_equal(step, np.zeros(4))


def test_geometric_tuning_step_and_scaling(rng):
    Z = rng.standard_normal((3, 5))
    theta_true = rng.uniform(1, 100, 5)
    theta = theta_true * rng.uniform(0.5, 2.0, 5)
    tau = Z @ theta_true
    plain = GeometricTuning(alpha=2.0, epsilon=1e-14)
    plain.reset(theta)
    np.testing.assert_allclose(
        plain.step(theta, Y=None, S=None, Z=Z, tau=tau),
        2.0 * np.linalg.pinv(Z) @ Z @ (theta_true - theta),
        rtol=1e-8,
        atol=1e-8,
    )
    scaled = GeometricTuning(alpha=2.0, epsilon=1e-14, scaling=True)
    scaled.reset(theta)
    s = np.abs(theta)
    Zs = Z * s
    expected = 2.0 * s * (np.linalg.pinv(Zs) @ Zs @ ((theta_true - theta) / s))
    np.testing.assert_allclose(
        scaled.step(theta, Y=None, S=None, Z=Z, tau=tau), expected, rtol=1e-8, atol=1e-8
    )


def test_lyapunov_step(rng):
    Y = rng.standard_normal((3, 4))
    S = rng.standard_normal(3)
    law = LyapunovTuning(Gamma=np.array([1.0, 2.0, 4.0, 8.0]))
    law.reset(np.zeros(4))
    np.testing.assert_allclose(
        law.step(np.zeros(4), Y=Y, S=S, Z=None, tau=None),
        (Y.T @ S) / np.array([1.0, 2.0, 4.0, 8.0]),
        rtol=1e-14,
    )


@pytest.mark.parametrize("alpha", [0.0, -1.0, np.nan])
def test_invalid_alpha(alpha):
    with pytest.raises(GainError, match="alpha"):
        GeometricTuning(alpha=alpha)


def test_invalid_gamma():
    with pytest.raises(GainError, match="Gamma"):
        LyapunovTuning(Gamma=-1.0)
    law = LyapunovTuning(Gamma=np.array([1.0, -1.0, 1.0]))
    with pytest.raises(GainError, match="Gamma"):
        law.reset(np.zeros(3))


def test_a_gain_vector_of_the_wrong_size_names_its_dimension():
    """Γ of the Lyapunov law has one entry per parameter (10 L + F), not per joint."""
    law = LyapunovTuning(Gamma=np.ones(3))
    with pytest.raises(GainError, match=r"needs 5 entries \(one per parameter of the space\)"):
        law.reset(np.zeros(5), 2)


def test_the_natural_law_refuses_a_non_positive_gamma_vector():
    from adaptive_rfpt.controllers.tuning import NaturalTuning

    with pytest.raises(GainError, match="Gamma.*positive"):
        NaturalTuning(Gamma=[1.0, 0.0])
    law = NaturalTuning(Gamma=[1.0, 2.0])
    np.testing.assert_array_equal(law.free_gains(2), [1.0, 0.5])
    with pytest.raises(GainError, match="one per free column"):
        law.free_gains(3)
