"""The acceleration estimate: backward difference through a first-order low-pass."""

import math

import numpy as np
import pytest

from adaptive_rfpt.controllers import AccelerationEstimator
from adaptive_rfpt.simulation.sensors import SensorModel

DT = 1e-3


def test_without_filter_it_is_the_backward_difference():
    est = AccelerationEstimator(cutoff=math.inf)
    est.reset(DT, np.zeros(2), first_sample=True)
    dq = np.array([0.0, 0.0])
    for k in range(1, 6):
        dq = dq + DT * np.array([2.0, -3.0 * k])
        out = est.update(dq)
        np.testing.assert_allclose(out, [2.0, -3.0 * k], rtol=1e-9)


def test_low_pass_step_response_and_held_joints():
    est = AccelerationEstimator(cutoff=50.0)
    est.reset(DT, np.zeros(2))
    beta = DT / (1.0 / (2 * math.pi * 50.0) + DT)
    outs = [est.update(np.array([k * DT, k * DT])) for k in range(0, 11)]
    # the first sample only initialises the difference; then the low-pass of a unit step
    np.testing.assert_array_equal(outs[0], 0.0)
    np.testing.assert_allclose(outs[-1], 1.0 - (1.0 - beta) ** 10, rtol=1e-12)
    # an invalid sample of joint 1 holds its estimate; the next valid one spans the gap
    held = est.estimate.copy()
    est.update(np.array([11 * DT, np.nan]), valid=np.array([True, False]))
    assert est.estimate[1] == held[1]
    est.update(np.array([12 * DT, 12 * DT]))
    expected = held[1] + beta * ((12 * DT - 10 * DT) / (2 * DT) - held[1])
    assert est.estimate[1] == pytest.approx(expected, rel=1e-12)


def test_it_is_the_sensor_models_estimate():
    """SensorModel's ddq estimate is this estimator (one implementation)."""
    sensor = SensorModel(cutoff=120.0, dq_noise=1e-3, seed=4)
    est = AccelerationEstimator(cutoff=120.0)
    sensor.reset(DT, np.zeros(3), np.zeros(3))
    est.reset(DT, np.zeros(3))
    rng = np.random.default_rng(1)
    for _ in range(50):
        _, dq_m = sensor.measure(rng.standard_normal(3), rng.standard_normal(3))
        np.testing.assert_array_equal(sensor.acceleration(), est.update(dq_m))


def test_bad_use():
    with pytest.raises(ValueError, match="cutoff"):
        AccelerationEstimator(cutoff=0.0)
    with pytest.raises(RuntimeError, match="reset"):
        AccelerationEstimator().update(np.zeros(2))
