"""The paper's claims (docs/method.md §13) as quantitative tests on 20 s runs, and the
mis-learning of Fig. 4 on 60 s runs (marked ``slow``).

Every paper run starts at rest (q = dq = ξ = 0, docs/method.md §13). The runs go to
two worker processes (this is the slow part of the suite); the criteria are
those of :mod:`adaptive_rfpt.paper_report`, which writes them into report.md.
"""

from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from adaptive_rfpt.paper_report import (
    CLAIM3_LEARNED,
    CLAIM3_MIN_RATIO,
    CLAIM3_MISLEARNED,
    EXTENSION_SCENARIO,
    LONG_DURATION,
    LONG_SCENARIOS,
    friction_extension,
)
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


def test_paper_runs_start_at_rest(runs):
    for key in ("paper-nominal", "paper-nominal-rfpt", "paper-lugre", "paper-lugre-rfpt"):
        r = runs[key]
        assert r.metadata["initial_state"] == {"q": [0.0] * 3, "dq": [0.0] * 3,
                                               "source": "given"}
        np.testing.assert_array_equal(r.q[0], 0.0)
        np.testing.assert_array_equal(r.dq[0], 0.0)


def test_claim3_rfpt_robust_to_lugre(runs):
    without, with_rfpt = _late_error(runs["paper-lugre"]), _late_error(runs["paper-lugre-rfpt"])
    assert without / with_rfpt >= CLAIM3_MIN_RATIO, (without, with_rfpt)
    # friction was really acting on the cart
    assert np.max(np.abs(runs["paper-lugre"].friction[:, 0])) > 5.0


def test_claim3_except_in_the_initial_transient(runs):
    """Fig. 3: from rest, the RFPT run's error in the first 2 s is larger than without it."""
    without = float(np.max(runs["paper-lugre"].max_abs_error(0.0, 2.0)))
    with_rfpt = float(np.max(runs["paper-lugre-rfpt"].max_abs_error(0.0, 2.0)))
    assert with_rfpt > without, (without, with_rfpt)


def _long_run(name):
    return name, get_scenario(name).run(duration=LONG_DURATION, log_every=10)


@pytest.fixture(scope="module")
def long_runs():
    """The 60 s runs of ``adaptive-rfpt paper``: Fig. 4's three, and beyond the paper."""
    with ProcessPoolExecutor(max_workers=2) as pool:
        return dict(pool.map(_long_run, (*LONG_SCENARIOS, EXTENSION_SCENARIO)))


def _theta1_error(r):
    assert r.status == "completed" and r.t[-1] >= LONG_DURATION - 1e-3
    return abs(r.theta_hat[-1][0] - r.theta_true[0]) / abs(r.theta_true[0])


@pytest.mark.slow
def test_claim3_parameters_mislearned_under_friction(long_runs):
    """Fig. 4 at 60 s: the LuGre runs' Θ^1 ends more than 10 % off Θ1 (with and without
    RFPT) while the undisturbed RFPT run learns it to within 1 %."""
    assert _theta1_error(long_runs["paper-nominal-rfpt"]) < CLAIM3_LEARNED
    for key in ("paper-lugre", "paper-lugre-rfpt"):
        assert _theta1_error(long_runs[key]) > CLAIM3_MISLEARNED, key


@pytest.mark.slow
def test_friction_columns_cure_the_mislearning(long_runs):
    """Beyond the paper (docs/method.md §15), at 60 s: with viscous and Coulomb columns at
    the cart Θ^1..Θ^5 end within 1 % (measured 0.41 %, against 3.7 % and Θ^1 27 % off
    without them), the Coulomb estimate near LuGre's Fc = 10 N, and the tracking is
    better over [2, 20] s and [30, 60] s."""
    data = friction_extension(long_runs)
    base, ext = data["paper-lugre-rfpt"], data["paper-lugre-friction"]
    assert _theta1_error(long_runs["paper-lugre-friction"]) < CLAIM3_LEARNED
    assert ext["theta_norm_error"] < 0.01 < 0.03 < base["theta_norm_error"]
    np.testing.assert_allclose(ext["friction_true"], [0.4, 10.0])
    assert abs(ext["friction"][1] - 10.0) < 1.5  # F_c: the LuGre Coulomb level
    assert ext["friction"][0] > 0.0  # F_v: positive damping (it also absorbs the bristles)
    assert base["windows"] == [2.0, 20.0, 30.0, 60.0]
    assert max(ext["early"]) < max(base["early"]) and max(ext["late"]) < max(base["late"])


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
