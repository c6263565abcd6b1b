"""Nominal trajectories: exact derivatives and the paper's reference."""

import numpy as np
import pytest

from adaptive_rfpt.robots import PAPER_FROM_MODEL
from adaptive_rfpt.trajectories import HOLD_BLEND, SumOfSines, paper_trajectory, peak_acceleration


def test_derivatives_match_finite_differences(rng):
    traj = SumOfSines(
        rng.uniform(0.1, 1, (4, 3)),
        rng.uniform(0.2, 3, (4, 3)),
        rng.uniform(0, 6, (4, 3)),
        rng.standard_normal(4),
    )
    h = 1e-5
    for t in (0.0, 0.7, 3.3):
        q, dq, ddq = traj(t)
        qp, dqp, _ = traj(t + h)
        qm, dqm, _ = traj(t - h)
        np.testing.assert_allclose(dq, (qp - qm) / (2 * h), atol=1e-8)
        np.testing.assert_allclose(ddq, (dqp - dqm) / (2 * h), atol=1e-8)


def test_paper_trajectory_in_model_order():
    t = 1.234
    q, dq, _ = paper_trajectory()(t)
    q_paper = q[PAPER_FROM_MODEL]
    np.testing.assert_allclose(
        q_paper,
        [
            0.3 * np.sin(0.7 * t) + 0.1 * np.sin(2.3 * t),
            0.5 * np.sin(1.1 * t) + 0.3 * np.sin(3.1 * t),
            0.5 * np.sin(0.5 * t) + 0.3 * np.sin(1.7 * t),
        ],
        rtol=1e-14,
    )
    np.testing.assert_allclose(
        dq[PAPER_FROM_MODEL][2], 0.25 * np.cos(0.5 * t) + 0.51 * np.cos(1.7 * t), rtol=1e-14
    )


def test_shape_mismatch_rejected():
    with pytest.raises(ValueError, match="one shape"):
        SumOfSines(np.ones((2, 2)), np.ones((2, 3)))


# -- a held motion (hold_after) ----------------------------------------------------


def _held(rng, hold_after=1.3, blend=HOLD_BLEND):
    return SumOfSines(rng.uniform(0.1, 1, (4, 3)), rng.uniform(0.2, 3, (4, 3)),
                      rng.uniform(0, 6, (4, 3)), rng.standard_normal(4),
                      hold_after=hold_after, hold_blend=blend)


def test_held_motion_is_the_excitation_until_hold_after_bit_for_bit(rng):
    held = _held(rng)
    free = SumOfSines(held.amplitudes, held.frequencies, held.phases, held.offsets)
    for t in (0.0, 0.4, 1.3):
        for a, b in zip(held(t), free(t), strict=True):
            np.testing.assert_array_equal(a, b)


def test_held_motion_is_still_after_the_blend_at_the_pose_reached(rng):
    held = _held(rng)
    free = SumOfSines(held.amplitudes, held.frequencies, held.phases, held.offsets)
    # the time warp σ stops at T + w / 2: the pose of the excitation there
    pose = free(1.3 + 0.5 * HOLD_BLEND)[0]
    for t in (1.3 + HOLD_BLEND, 2.0, 50.0):
        q, dq, ddq = held(t)
        np.testing.assert_allclose(q, pose, rtol=0, atol=1e-14)
        np.testing.assert_array_equal(dq, 0.0)
        np.testing.assert_array_equal(ddq, 0.0)


@pytest.mark.parametrize("hold_after", [0.0, 1.3])
def test_held_motion_is_continuous_in_q_dq_ddq_across_the_blend(rng, hold_after):
    held = _held(rng, hold_after)
    h = 1e-9
    for t in (hold_after, hold_after + HOLD_BLEND):
        before, after = held(t - h), held(t + h)
        for k, (a, b) in enumerate(zip(before, after, strict=True)):
            # a jump would show as O(0.1); a continuous signal moves by O(h · slope)
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-6, err_msg=f"derivative {k}")


def test_held_motion_derivatives_match_finite_differences_on_the_blend(rng):
    held = _held(rng)
    h = 1e-6
    for t in (1.3 + 0.1, 1.3 + 0.25, 1.3 + 0.45):
        q, dq, ddq = held(t)
        qp, dqp, _ = held(t + h)
        qm, dqm, _ = held(t - h)
        np.testing.assert_allclose(dq, (qp - qm) / (2 * h), atol=1e-7)
        np.testing.assert_allclose(ddq, (dqp - dqm) / (2 * h), atol=1e-6)


def test_held_motion_stays_inside_its_acceleration_bound(rng):
    held = _held(rng, blend=0.2)
    ddq = np.array([held(t)[2] for t in np.linspace(1.2, 1.6, 801)])
    assert np.all(np.abs(ddq).max(axis=0) <= peak_acceleration(held) + 1e-12)


@pytest.mark.parametrize("bad", [-1.0, float("nan"), float("inf"), "soon", True])
def test_bad_hold_after_rejected(bad):
    with pytest.raises(ValueError, match="hold_after must be a number of seconds >= 0"):
        SumOfSines(np.ones((2, 1)), np.ones((2, 1)), hold_after=bad)


@pytest.mark.parametrize("bad", [0.0, -0.5, None])
def test_a_blend_must_take_time(bad):
    with pytest.raises(ValueError, match="hold_blend must be a number of seconds > 0"):
        SumOfSines(np.ones((2, 1)), np.ones((2, 1)), hold_after=1.0, hold_blend=bad)


def test_held_motion_round_trips_through_to_dict(rng):
    held = _held(rng, blend=0.3)
    data = held.to_dict()
    assert data["hold_after"] == 1.3 and data["hold_blend"] == 0.3
    again = SumOfSines(**{k: x for k, x in data.items() if k != "type"})
    for a, b in zip(again(1.45), held(1.45), strict=True):
        np.testing.assert_array_equal(a, b)
