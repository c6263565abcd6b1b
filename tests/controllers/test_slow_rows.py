"""The composite law's rows of slow friction joints (docs/method.md §18,
``gains.friction_min_speed``): which rows are left out, that off is the law itself, the
setting's checks, and what it does under LuGre friction."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adaptive_rfpt.controllers import CompositeTuning, GainError
from adaptive_rfpt.controllers.slow_rows import SLOW_SHARE, kept_sample, slow_rows
from adaptive_rfpt.dynamics.column_maps import EXTRA, EXTRA_KINDS
from adaptive_rfpt.scenarios import Scenario, ScenarioError, get_scenario

COMPOSITE = "composite-slotine-li-rfpt"
ELBOW_COLUMNS = {"kind": "base", "viscous": ["elbow_joint"], "coulomb": ["elbow_joint"]}


def _extras(*columns):
    table = np.zeros(len(columns), dtype=EXTRA)
    for m, (joint, kind) in enumerate(columns):
        table[m] = (joint, EXTRA_KINDS.index(kind), 1e-3, 0.0)
    return table


def test_a_friction_row_is_left_out_exactly_while_its_slow_share_is_above_the_bound():
    """The shares follow s_k = a s_{k−1} + (1 − a) [|dq_k−1| < v_min] from s_0 = 1, on the
    joints with a viscous or Coulomb column only (joint 0 both: stepped once; joint 1 an
    armature column: always kept; joint 2 Coulomb; joint 3 none)."""
    extras = _extras((0, "viscous"), (0, "coulomb"), (1, "armature"), (2, "coulomb"))
    n, v_min, a = 4, 0.1, math.exp(-20.0 * 1e-3)
    rng = np.random.default_rng(5)
    share, last = np.zeros(n), np.zeros(n)
    friction, keep = np.zeros(n, dtype=np.int64), np.zeros(n)
    expected_share, expected_last = np.ones(n), np.zeros(n)
    seen = set()
    for k in range(2000):
        # a slow stretch of 50 cycles every 500, and now and then a slow cycle between
        speed = rng.uniform(0.0, 0.05, n) if k % 500 < 50 else rng.uniform(0.08, 3.0, n)
        dq = speed * rng.choice([-1.0, 1.0], n)
        slow_rows(extras, dq, v_min, a, k > 0, share, last, friction, keep)
        if k > 0:
            expected_share = a * expected_share + (1.0 - a) * expected_last
        expected_last = (np.abs(dq) < v_min).astype(float)
        expected_keep = np.where(expected_share > SLOW_SHARE, 0.0, 1.0)
        expected_keep[[1, 3]] = 1.0
        np.testing.assert_array_equal(friction, [1, 0, 1, 0])
        np.testing.assert_array_equal(share[[0, 2]], expected_share[[0, 2]])
        np.testing.assert_array_equal(keep, expected_keep)
        seen.update(tuple(keep[[0, 2]]))
    assert seen == {0.0, 1.0}  # both kept and left-out rows were met


def test_the_kept_sample_zeroes_the_left_out_rows_only():
    rng = np.random.default_rng(2)
    W, tau_f = rng.normal(size=(3, 5)), rng.normal(size=3)
    W_kept, tau_kept = np.full((3, 5), np.nan), np.full(3, np.nan)
    assert kept_sample(W, tau_f, np.array([1.0, 0.0, 1.0]), W_kept, tau_kept) == 1
    np.testing.assert_array_equal(W_kept[[0, 2]], W[[0, 2]])
    np.testing.assert_array_equal(tau_kept[[0, 2]], tau_f[[0, 2]])
    assert not W_kept[1].any() and tau_kept[1] == 0.0


def _lugre(duration: float, space=ELBOW_COLUMNS, robot: str = "ur5-lugre", **gains):
    sc = get_scenario(robot)
    return sc.replace(controller=COMPOSITE, duration=duration, parameter_space=space,
                      gains={**sc.gains, **gains})


def test_off_and_a_space_without_friction_columns_run_the_law_bit_for_bit():
    """Without friction columns no row is ever left out: the rule's path (the sample copied)
    gives the numbers of the law without it (friction_min_speed = 0, off, whose
    path uses W, τ_f themselves)."""
    runs = [_lugre(0.05, space="base", select_every=20, friction_min_speed=v).build().run()
            for v in (0.0, 0.5)]
    for key in ("theta_hat", "tau"):
        np.testing.assert_array_equal(getattr(runs[0], key), getattr(runs[1], key))
    assert runs[1].metadata["composite"]["rows_left_out"] == 0
    assert np.ptp(runs[0].theta_hat, axis=0).max() > 0.0


def test_in_a_run_the_left_out_row_is_the_slow_elbows():
    built = _lugre(0.05, friction_min_speed=0.5).build()
    result = built.run()
    arrays = built.controller.tuning.composite
    elbow = result.joint("elbow_joint")
    # the share starts at 1 and the run is shorter than its decay: the elbow's row is out
    assert arrays["keep"][elbow] == 0.0
    assert np.all(np.delete(arrays["keep"], elbow) == 1.0)
    np.testing.assert_array_equal(np.delete(arrays["W_kept"], elbow, axis=0),
                                  np.delete(arrays["W"], elbow, axis=0))
    assert not arrays["W_kept"][elbow].any() and arrays["tau_kept"][elbow] == 0.0
    assert result.metadata["composite"]["rows_left_out"] == 500


@pytest.mark.parametrize("value, match", [(-0.1, "must be >= 0"), (math.nan, "must be finite")])
def test_a_bad_value_is_refused_naming_the_key_and_the_range(value, match):
    with pytest.raises(ScenarioError, match=rf"gains\.friction_min_speed: {match}"):
        Scenario.from_dict({"name": "x", "controller": COMPOSITE,
                            "gains": {"friction_min_speed": value}})
    with pytest.raises(GainError, match=rf"friction_min_speed: {match}"):
        CompositeTuning(friction_min_speed=value)


def test_under_lugre_friction_the_rule_learns_the_steady_sliding_equivalents():
    """2 s of ur5-lugre (one reversal of the elbow at 1.1 s) with viscous and Coulomb
    columns at the elbow, the memory on: without the rule the estimate is 17.7 % off (the
    start's presliding spike and the reversal in the memory), with v_min = 0.1 rad/s 0.17 %
    (measured), F_v and F_c at LuGre's σ2 = 0.4 and Fc = 3 within 0.3 %; max |e| after 1 s
    1.6e-4 rad against 1.6e-3."""
    runs = {v: _lugre(2.0, friction_min_speed=v).build().run() for v in (0.0, 0.1)}
    error = {v: float(r.parameter_error()[-1]) for v, r in runs.items()}
    assert error[0.0] > 0.1
    assert error[0.1] < 0.005
    names = runs[0.1].parameter_names
    estimate = runs[0.1].theta_hat[-1]
    np.testing.assert_allclose(estimate[names.index("elbow_joint.F_v")], 0.4, rtol=0.01)
    np.testing.assert_allclose(estimate[names.index("elbow_joint.F_c")], 3.0, rtol=0.002)
    after = runs[0.1].t >= 1.0
    assert np.abs(runs[0.1].e[after]).max() <= np.abs(runs[0.0].e[after]).max()
    assert runs[0.1].metadata["composite"]["rows_left_out"] > 0
