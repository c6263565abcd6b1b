"""Nominal trajectories: exact derivatives and the paper's reference."""

import numpy as np
import pytest

from adaptive_rfpt.robots import PAPER_FROM_MODEL
from adaptive_rfpt.trajectories import SumOfSines, paper_trajectory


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
