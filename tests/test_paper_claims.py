"""The paper's claims (SPEC section 6) as quantitative tests on 20 s runs.

The runs go to two worker processes (this is the slow part of the suite).
"""

from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from adaptive_rfpt.scenarios import get_scenario

#: name -> (built-in scenario, overrides)
RUNS = {
    "paper-nominal": ("paper-nominal", {}),
    "paper-nominal-rfpt": ("paper-nominal-rfpt", {}),
    "paper-lugre": ("paper-lugre", {}),
    "paper-lugre-rfpt": ("paper-lugre-rfpt", {}),
    "scaled-rfpt": (
        "paper-nominal-rfpt",
        {"gains": {**get_scenario("paper-nominal").gains, "scaling": True}},
    ),
    "aslrc": (
        "paper-nominal",
        {
            "controller": "slotine-li",
            "duration": 8.0,
            "gains": {"Lambda": 10.0, "K_D": 100.0, "Gamma": 1.0},
        },
    ),
    "computed-torque": ("paper-nominal", {"controller": "computed-torque", "duration": 8.0}),
    "fixed-rfpt": ("paper-nominal", {"controller": "rfpt", "duration": 8.0}),
}


def _run(key):
    name, overrides = RUNS[key]
    return key, get_scenario(name).run(log_every=10, **overrides)


@pytest.fixture(scope="module")
def runs():
    with ProcessPoolExecutor(max_workers=2) as pool:
        return dict(pool.map(_run, RUNS))


def _late_error(result, start=2.0):
    return float(np.max(result.max_abs_error(start)))


def test_claim1_rfpt_tracks_far_more_precisely(runs):
    without, with_rfpt = _late_error(runs["paper-nominal"]), _late_error(runs["paper-nominal-rfpt"])
    assert without / with_rfpt >= 20.0, (without, with_rfpt)


def test_claim2_parameters_learned_alike(runs):
    a, b = runs["paper-nominal"], runs["paper-nominal-rfpt"]
    theta = a.theta_true
    np.testing.assert_allclose(theta, [20, 60, 20, 40, 200], rtol=1e-12)
    assert np.linalg.norm(a.theta_hat[-1] - b.theta_hat[-1]) < 0.01 * np.linalg.norm(theta)
    for r in (a, b):
        perr = r.parameter_error()
        assert perr[-1] <= perr[0] / 5.0, (perr[0], perr[-1])


def test_claim3_rfpt_robust_to_lugre(runs):
    without, with_rfpt = _late_error(runs["paper-lugre"]), _late_error(runs["paper-lugre-rfpt"])
    assert without / with_rfpt >= 5.0, (without, with_rfpt)
    # friction was really acting on the cart
    assert np.max(np.abs(runs["paper-lugre"].friction[:, 0])) > 5.0


def test_claim3_parameters_mislearned_under_friction(runs):
    """The unmodelled friction moves the estimate away from where the
    undisturbed runs take it, with and without RFPT alike."""
    nominal = runs["paper-nominal"].theta_hat[-1]
    scale = np.linalg.norm(runs["paper-nominal"].theta_true)
    for key in ("paper-lugre", "paper-lugre-rfpt"):
        assert np.linalg.norm(runs[key].theta_hat[-1] - nominal) > 0.03 * scale


def _acceleration_gap(result, start=2.0):
    mask = result.window(start)
    return float(np.sqrt(np.mean((result.ddq[mask] - result.ddq_des[mask]) ** 2)))


def test_claim4_rfpt_realises_the_desired_acceleration(runs):
    """Fig. 7: with RFPT the realised ddq stays close to ddq_des (after the transient)."""
    without = _acceleration_gap(runs["paper-lugre"])
    with_rfpt = _acceleration_gap(runs["paper-lugre-rfpt"])
    assert with_rfpt * 5.0 < without, (without, with_rfpt)


def test_scaling_learns_within_one_percent(runs):
    r = runs["scaled-rfpt"]
    assert r.parameter_error()[-1] < 0.01


def test_classic_aslrc_tracks_with_bounded_error(runs):
    r = runs["aslrc"]
    assert np.all(np.isfinite(r.e))
    assert _late_error(r) < 0.05
    assert np.max(r.max_abs_error(5.0)) < 2.0 * np.max(r.max_abs_error(2.0, 5.0))


def test_fixed_model_rfpt_beats_computed_torque(runs):
    ct, rfpt = _late_error(runs["computed-torque"]), _late_error(runs["fixed-rfpt"])
    assert ct / rfpt >= 20.0, (ct, rfpt)
    np.testing.assert_allclose(runs["fixed-rfpt"].theta_hat[-1], [50, 175, 50, 80, 400], rtol=1e-12)
