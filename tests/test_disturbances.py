"""LuGre's bristle update (explicit and exact over the step) and its values scaled to a joint."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adaptive_rfpt.disturbances import (
    LUGRE_SPRING_STEP,
    PAPER_CART_MOBILITY,
    LuGreFriction,
    scaled_lugre,
)
from adaptive_rfpt.dynamics import CartBeamHamperDynamics
from adaptive_rfpt.robots import CartBeamHamperParameters


def _G(f: LuGreFriction, v: float) -> float:
    return f.Fc + (f.Fs - f.Fc) * math.exp(-((v / f.vs) ** 2))


def _bristle_step(f: LuGreFriction, v: float, z: float, dt: float) -> float:
    """``z + δt dz`` with the model's slope at ``(v, z)``."""
    _, dz = f.evaluate(np.array([v]), np.array([z]))
    return z + dt * float(dz[0])


def test_the_explicit_update_is_the_papers_slope():
    f = LuGreFriction([0])
    for v, z in [(0.3, 2e-5), (-0.76, -1e-4), (0.005, 0.0), (0.0, 5e-5)]:
        force, dz = f.evaluate(np.array([v]), np.array([z]))
        slope = v - f.sigma0 * abs(v) * z / _G(f, v)
        assert dz[0] == slope  # bit for bit: the paper's scenarios keep this scheme
        assert force[0] == f.sigma0 * z + f.sigma1 * slope + f.sigma2 * v


@pytest.mark.parametrize("sigma0", [1e2, 1e5, 1e8])
@pytest.mark.parametrize("v, z", [(0.4, 0.0), (-0.02, 3e-5), (0.003, -1e-4)])
def test_the_exact_update_agrees_with_a_fine_explicit_integration(sigma0, v, z):
    dt = 1e-4
    f = LuGreFriction([0], sigma0=sigma0, step=dt)
    z_exact = _bristle_step(f, v, z, dt)
    fine, steps = LuGreFriction([0], sigma0=sigma0), 20000
    zf = z
    for _ in range(steps):
        zf = _bristle_step(fine, v, zf, dt / steps)
    np.testing.assert_allclose(z_exact, zf, rtol=1e-3, atol=1e-12 * max(abs(z), 1e-4))


def test_the_exact_update_keeps_the_bristle_within_g_over_sigma0():
    dt, rng = 4e-4, np.random.default_rng(3)
    for sigma0 in (1e5, 1e9):
        f = LuGreFriction([0], sigma0=sigma0, step=dt)
        explicit = LuGreFriction([0], sigma0=sigma0)
        z = ze = 0.0
        exploded = False
        for v in rng.normal(0.0, 0.5, 2000):
            z = _bristle_step(f, v, z, dt)
            # between z and G(v) sign(v) / σ0, so never beyond Fs / σ0 from z_0 = 0
            assert abs(z) <= f.Fs / f.sigma0 * (1.0 + 1e-12)
            ze = _bristle_step(explicit, v, ze, dt)
            exploded = exploded or not abs(ze) <= f.Fs / f.sigma0
        assert exploded  # the explicit step of this stiff bristle leaves that band


def test_the_paper_cart_mobility_is_the_closed_form_plants():
    H = CartBeamHamperDynamics(CartBeamHamperParameters()).inertia(np.zeros(3))
    np.testing.assert_allclose(np.linalg.inv(H)[0, 0], PAPER_CART_MOBILITY, rtol=1e-12)


def test_scaled_values_are_the_papers_on_the_papers_cart():
    f, paper = scaled_lugre(0, 500.0, PAPER_CART_MOBILITY, 1e-4), LuGreFriction([0])
    for name in ("sigma0", "sigma1", "sigma2", "Fc", "Fs", "vs"):
        np.testing.assert_allclose(getattr(f, name), getattr(paper, name), rtol=1e-12)


def test_scaled_values_on_a_light_joint_are_resolved_by_the_step():
    dt = 1e-4
    for effort, mobility in [(10.0, 222.45), (10.0, 7.3e4), (150.0, 6.28), (3.0, 1e6)]:
        f = scaled_lugre(2, effort, mobility, dt)
        assert f.joints == [2]
        np.testing.assert_allclose(f.Fc, 0.02 * effort, rtol=1e-12)
        assert dt * math.sqrt(f.sigma0 * mobility) <= LUGRE_SPRING_STEP * (1 + 1e-12)
        assert dt * (f.sigma1 + f.sigma2) * mobility <= 0.26
    given = scaled_lugre(0, 10.0, 222.45, dt, {"Fc": 1.0, "sigma1": 3.0})
    assert (given.Fc, given.Fs, given.sigma1) == (1.0, 1.5, 3.0)
    no_limit = scaled_lugre(0, math.inf, 222.45, dt)
    assert no_limit.Fc == LuGreFriction([0]).Fc
