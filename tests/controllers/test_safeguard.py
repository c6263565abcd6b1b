"""The inertia safeguard: H^(q) stays positive definite, and that keeps the RFPT tracking."""

import numpy as np
import pytest

from adaptive_rfpt.controllers.safeguard import InertiaSafeguard
from adaptive_rfpt.dynamics import CartBeamHamperDynamics, ClosedFormPaperSpace, FullSpace
from adaptive_rfpt.robots import PAPER_APPROXIMATE, CartBeamHamperParameters
from adaptive_rfpt.scenarios import DEFAULT_SAFEGUARD, get_scenario

THETA_INI = PAPER_APPROXIMATE.paper_theta()  # [50, 175, 50, 80, 400]


@pytest.fixture
def paper_space():
    return ClosedFormPaperSpace(CartBeamHamperDynamics())


def _guard(space, theta0=THETA_INI, **options):
    g = InertiaSafeguard(every=1, **options)
    g.reset(space, theta0)
    return g


def _lam(H):
    return np.linalg.eigvalsh(0.5 * (H + H.T))[0]


def test_model_inertia_from_the_regressor(paper_space, ur5_dyn):
    params = CartBeamHamperParameters(M=31.0, m=9.0, theta=17.0, L=1.7, g=10.0)
    q = np.array([0.3, -0.8, 1.1])
    g = _guard(paper_space)
    np.testing.assert_allclose(
        g.model_inertia(q, params.paper_theta()), CartBeamHamperDynamics(params).inertia(q),
        atol=1e-12,
    )
    full = FullSpace(ur5_dyn)
    g = _guard(full, full.true_parameters())
    q = np.linspace(-1.0, 1.0, 6)
    np.testing.assert_allclose(
        g.model_inertia(q, full.true_parameters()), ur5_dyn.inertia(q), atol=1e-12
    )


def test_an_admissible_step_passes_unchanged(paper_space):
    g = _guard(paper_space)
    q, dq = np.zeros(3), np.zeros(3)
    cand = THETA_INI * 1.01
    np.testing.assert_array_equal(g.limit(THETA_INI, cand, q=q, dq=dq, dt=1e-4), cand)
    assert g.interventions == 0 and g.checks == 1


def test_a_step_into_indefiniteness_is_halved(paper_space):
    """Θ2 < Θ3 makes H^ indefinite; the step is backtracked onto the safe side."""
    g = _guard(paper_space)
    q, dq = np.array([0.0, 0.2, 0.0]), np.zeros(3)
    cand = np.array([50.0, 40.0, 60.0, 80.0, 400.0])
    assert _lam(g.model_inertia(q, cand)) < 0.0
    out = g.limit(THETA_INI, cand, q=q, dq=dq, dt=1e-4)
    moved = cand != THETA_INI
    s = (out - THETA_INI)[moved] / (cand - THETA_INI)[moved]
    np.testing.assert_allclose(s, s[0])  # on the step's line
    assert 0.0 < s[0] < 1.0 and np.log2(s[0]) == round(np.log2(s[0]))  # a power of 1/2
    H, H0 = g.model_inertia(q, out), g.model_inertia(q, THETA_INI)
    assert np.linalg.eigvalsh(H - 0.1 * H0).min() >= -1e-12
    assert _lam(H) >= 0.1 * _lam(H0)
    assert g.backtracks == 1 and g.projections == 0


def test_an_estimate_the_motion_made_unsafe_is_projected_towards_the_start(paper_space):
    """When Θ^_n itself is inadmissible at the new q, move towards Θ^_0."""
    g = _guard(paper_space)
    q, dq = np.zeros(3), np.zeros(3)
    bad = np.array([80.0, 175.0, 50.0, 30.0, 400.0])  # Θ1² > Θ4 (Θ2 − Θ3) at cos q1 = 1
    assert _lam(g.model_inertia(q, bad)) < 0.0
    g.checked[:] = bad  # as if accepted at an earlier configuration
    out = g.limit(bad, bad, q=q, dq=dq, dt=1e-4)
    moved = THETA_INI != bad
    beta = (out - bad)[moved] / (THETA_INI - bad)[moved]
    np.testing.assert_allclose(beta, beta[0], rtol=1e-9)
    assert 0.0 < beta[0] < 1.0
    H, H0 = g.model_inertia(q, out), g.model_inertia(q, THETA_INI)
    assert np.linalg.eigvalsh(H - 0.1 * H0).min() >= -1e-9
    assert g.projections == 1


def test_absolute_bound_and_check_interval(paper_space):
    g = InertiaSafeguard(mu=5.0, relative=None, every=3)
    g.reset(paper_space, THETA_INI)
    q, dq = np.zeros(3), np.zeros(3)
    cand = np.array([50.0, 40.0, 60.0, 80.0, 400.0])
    assert g.limit(THETA_INI, cand, q=q, dq=dq, dt=1e-4) is cand  # not a check cycle
    g.limit(THETA_INI, cand, q=q, dq=dq, dt=1e-4)
    out = g.limit(THETA_INI, cand, q=q, dq=dq, dt=1e-4)
    assert g.checks == 1 and _lam(g.model_inertia(q, out)) >= 5.0 - 1e-9
    assert g.diagnostics()["min_lambda"] >= 5.0 - 1e-9


def test_settings_are_checked():
    with pytest.raises(ValueError, match="mu > 0 or relative > 0"):
        InertiaSafeguard(mu=None, relative=None)
    with pytest.raises(ValueError, match="< 1"):
        InertiaSafeguard(relative=1.0)
    with pytest.raises(ValueError, match="every"):
        InertiaSafeguard(every=0)
    assert InertiaSafeguard(**DEFAULT_SAFEGUARD).to_dict()["relative"] == 0.1


# -- the demonstration on the paper plant -----------------------------------------------------

#: The paper's nominal RFPT scenario with a 5× faster geometric tuning, started on
#: the nominal motion (no initial transient): without the safeguard Θ^ crosses into
#: indefinite H^ (from t ≈ 1.2 s), with it not.
DEMO = {"alpha": 5.0}


def _demo(safeguard):
    s = get_scenario("paper-nominal-rfpt")
    return s.replace(
        duration=2.5, log_every=10, plant_engine="closed-form", safeguard=safeguard,
        gains={**s.gains, **DEMO}, initial_state="reference",
    ).build()


def _offline_lambdas(built, result):
    g = InertiaSafeguard()
    g.reset(built.controller.space, built.controller.theta0)
    lam, bound = [], []
    for q, th in zip(result.q, result.theta_hat, strict=True):
        lam.append(_lam(g.model_inertia(q, th)))
        bound.append(g.bound(q))
    return np.array(lam), np.array(bound)


@pytest.fixture(scope="module")
def demo_runs():
    out = {}
    for key, sg in (("unguarded", False), ("guarded", dict(DEFAULT_SAFEGUARD))):
        built = _demo(sg)
        result = built.run()
        out[key] = (built, result, *_offline_lambdas(built, result))
    return out


def test_unguarded_fast_tuning_loses_positive_definiteness(demo_runs):
    _, result, lam, _ = demo_runs["unguarded"]
    assert lam.min() < 0.0
    assert np.max(result.max_abs_error(1.0)) > 1e-3


def test_safeguard_keeps_inertia_positive_and_tracking_precise(demo_runs):
    built, result, lam, bound = demo_runs["guarded"]
    info = result.metadata["safeguard"]
    assert info["interventions"] > 0 and info["failures"] == 0
    assert info["min_margin"] >= 0.0
    # at every logged row (also between the checks): λ_min(H^) >= μ(q) up to 1 %
    assert np.all(lam >= 0.99 * bound), (lam - bound).min()
    assert np.max(result.max_abs_error(1.0)) < 2e-4
    unguarded = demo_runs["unguarded"][1]
    assert np.max(unguarded.max_abs_error(1.0)) > 10 * np.max(result.max_abs_error(1.0))
    assert built.controller.safeguard is not None
