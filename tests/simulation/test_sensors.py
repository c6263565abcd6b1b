"""The sensor model: delay, quantisation, seeded noise, the filtered ddq estimate,
and closed-loop runs in which the controller sees only measurements."""

import math

import numpy as np
import pytest

from adaptive_rfpt.scenarios import get_scenario
from adaptive_rfpt.simulation import simulate
from adaptive_rfpt.simulation.sensors import SensorModel

DT = 1e-4


def _feed(sensor, qs, dqs):
    out = []
    for q, dq in zip(qs, dqs, strict=True):
        qm, dqm = sensor.measure(q, dq)
        out.append((qm, dqm, sensor.acceleration()))
    return out


def test_exact_sensor_without_filter_is_the_backward_difference():
    s = SensorModel(cutoff=math.inf)
    s.reset(DT, np.zeros(2), np.zeros(2))
    dqs = [np.array([0.0, 1.0]) * k * DT * 3.0 for k in range(5)]  # ddq = (0, 3)
    qs = [np.full(2, 0.1 * k) for k in range(5)]
    out = _feed(s, qs, dqs)
    for (qm, dqm, _), q, dq in zip(out, qs, dqs, strict=True):
        np.testing.assert_array_equal(qm, q)
        np.testing.assert_array_equal(dqm, dq)
    np.testing.assert_allclose(out[0][2], 0.0)
    for _, _, a in out[1:]:
        np.testing.assert_allclose(a, [0.0, 3.0], rtol=1e-9)


def test_delay_quantisation_and_filter():
    s = SensorModel(q_resolution=0.01, dq_resolution=0.5, delay=2, cutoff=50.0)
    s.reset(DT, np.zeros(1), np.zeros(1))
    qs = [np.array([0.1234 * k]) for k in range(6)]
    dqs = [np.array([0.7 * k]) for k in range(6)]
    out = _feed(s, qs, dqs)
    np.testing.assert_allclose(out[0][0], 0.0)  # the initial state, twice
    np.testing.assert_allclose(out[1][0], 0.0)
    np.testing.assert_allclose(out[3][0], [0.12])  # q of cycle 1 (0.1234), two cycles late
    np.testing.assert_allclose(out[5][0], [0.37])  # q of cycle 3 (0.3702) rounded to 0.01
    np.testing.assert_allclose(out[5][1], [2.0])  # dq of cycle 3 (2.1) rounded to 0.5
    # the low-pass: a step of the raw difference reaches 1 - (1 - β)^k
    s = SensorModel(cutoff=50.0)
    s.reset(DT, np.zeros(1), np.zeros(1))
    tau = 1.0 / (2 * math.pi * 50.0)
    beta = DT / (tau + DT)
    k = int(round(tau / DT))
    out = _feed(s, [np.zeros(1)] * (k + 1), [np.array([i * DT]) for i in range(k + 1)])
    np.testing.assert_allclose(out[-1][2], 1.0 - (1.0 - beta) ** k, rtol=1e-9)
    assert 0.6 < out[-1][2][0] < 0.66  # ~1 - 1/e after one time constant


def test_noise_is_seeded_and_restarts_with_reset():
    def run(seed):
        s = SensorModel(q_noise=1e-3, dq_noise=1e-2, seed=seed)
        s.reset(DT, np.zeros(3), np.zeros(3))
        return np.array([np.concatenate(s.measure(np.zeros(3), np.zeros(3))) for _ in range(50)])

    a, b, c = run(1), run(1), run(2)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    assert 0.5e-3 < a[:, :3].std() < 2e-3


@pytest.mark.parametrize("bad", [{"q_noise": -1.0}, {"delay": 1.5}, {"cutoff": 0.0}])
def test_bad_settings_are_refused(bad):
    with pytest.raises(ValueError):
        SensorModel(**bad)


def _paper_run(sensor, duration=2.0):
    # On the nominal motion: errors after 0.5 s measure the sensor, not the start from rest.
    s = get_scenario("paper-nominal-rfpt").replace(
        duration=duration, log_every=10, plant_engine="closed-form", sensor=sensor,
        initial_state="reference",
    )
    return s.run()


@pytest.fixture(scope="module")
def paper_runs():
    return {
        "ideal": _paper_run(False),
        "exact": _paper_run({"cutoff": math.inf}),
        "noisy": _paper_run(
            {"q_resolution": 2 * math.pi / 2**16, "q_noise": 1e-5, "dq_noise": 1e-3,
             "delay": 1, "cutoff": 200.0, "seed": 3}
        ),
    }


def test_runs_with_a_sensor_complete_and_record_it(paper_runs):
    for key in ("exact", "noisy"):
        r = paper_runs[key]
        assert r.status == "completed"
        assert r.metadata["sensor"]["cutoff"] in (math.inf, 200.0)
    # the logged e is the true tracking error, the logged q the true state
    r = paper_runs["noisy"]
    np.testing.assert_allclose(r.e, r.qN - r.q, atol=1e-15)


def test_exact_sensor_only_delays_the_acceleration_by_a_cycle(paper_runs):
    ideal, exact = paper_runs["ideal"], paper_runs["exact"]
    # the RFPT and the tuning see ddq one cycle late: close to the ideal run
    assert np.max(exact.max_abs_error(0.5)) < 3 * np.max(ideal.max_abs_error(0.5)) + 1e-5


def test_noise_degrades_but_does_not_break_tracking(paper_runs):
    ideal, noisy = paper_runs["ideal"], paper_runs["noisy"]
    e_ideal, e_noisy = np.max(ideal.max_abs_error(0.5)), np.max(noisy.max_abs_error(0.5))
    assert e_noisy > e_ideal
    assert e_noisy < 5e-3
    assert np.all(np.isfinite(noisy.theta_hat))


def test_simulate_takes_a_sensor_directly():
    built = get_scenario("paper-nominal-rfpt").replace(
        duration=0.05, plant_engine="closed-form"
    ).build()
    sensor = SensorModel(dq_noise=1e-3, seed=1)
    r1 = simulate(built.plant, built.controller, built.trajectory, duration=0.05, sensor=sensor)
    r2 = simulate(built.plant, built.controller, built.trajectory, duration=0.05, sensor=sensor)
    np.testing.assert_array_equal(r1.q, r2.q)  # reset restarts the noise
    r0 = simulate(built.plant, built.controller, built.trajectory, duration=0.05)
    assert not np.array_equal(r0.q, r1.q)
