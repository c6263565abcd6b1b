"""The closed loop of docs/method.md §12."""

import numpy as np
import pytest

from adaptive_rfpt.scenarios import get_scenario
from adaptive_rfpt.simulation import DivergenceError, SimulationInterrupted, SimulationResult


@pytest.fixture(scope="module")
def short_run():
    """0.05 s of paper-nominal-rfpt with LuGre, full logging."""
    return get_scenario("paper-lugre-rfpt").run(duration=0.05)


def test_closed_form_and_urdf_plants_agree():
    """The URDF plant with the paper space and the closed-form
    plant give the same paper-nominal-rfpt run over 2 s."""
    urdf = get_scenario("paper-nominal-rfpt").run(duration=2.0, log_every=10)
    closed = get_scenario("paper-nominal-rfpt").run(
        duration=2.0, log_every=10, plant_engine="closed-form"
    )
    assert len(urdf.t) == len(closed.t) == 2000
    e_scale = np.max(np.abs(urdf.e))
    assert np.max(np.abs(urdf.e - closed.e)) < 1e-8 * e_scale
    th_scale = np.max(np.abs(urdf.theta_hat))
    assert np.max(np.abs(urdf.theta_hat - closed.theta_hat)) < 1e-8 * th_scale


def test_logging_convention(short_run):
    """Row k is the state at t_k before its integration step (explicit Euler)."""
    r = short_run
    dt = 1e-4
    assert len(r.t) == 500
    np.testing.assert_allclose(r.t, np.arange(500) * dt, atol=1e-15)
    np.testing.assert_array_equal(r.q[0], np.zeros(3))
    np.testing.assert_allclose(r.q[1:], r.q[:-1] + dt * r.dq[:-1], rtol=0, atol=1e-15)
    np.testing.assert_allclose(r.dq[1:], r.dq[:-1] + dt * r.ddq[:-1], rtol=0, atol=1e-13)
    np.testing.assert_allclose(r.e, r.qN - r.q, atol=1e-15)
    # the estimate logged is the one the torque used: Θ^_0 at row 0
    np.testing.assert_allclose(r.theta_hat[0], [50, 175, 50, 80, 400], rtol=1e-12)
    assert np.any(r.friction[:, 0] != 0.0) and np.all(r.friction[:, 1:] == 0.0)
    assert r.joint_names == ["cart", "beam", "hamper"]
    assert r.parameter_names == ["Θ1", "Θ2", "Θ3", "Θ4", "Θ5"]
    np.testing.assert_allclose(r.theta_true, [20, 60, 20, 40, 200], rtol=1e-12)


def test_log_every_keeps_every_kth_row(short_run):
    sparse = get_scenario("paper-lugre-rfpt").run(duration=0.05, log_every=7)
    assert len(sparse.t) == len(range(0, 500, 7))
    for name in ("t", "q", "tau", "a", "theta_hat", "friction"):
        np.testing.assert_array_equal(getattr(sparse, name), getattr(short_run, name)[::7])


def test_integrators_agree_at_small_step():
    runs = {
        name: get_scenario("paper-nominal").run(duration=0.3, integrator=name, log_every=100,
                                                initial_state="reference")
        for name in ("euler", "semi-implicit-euler", "rk4")
    }
    for name in ("semi-implicit-euler", "rk4"):
        np.testing.assert_allclose(runs[name].q, runs["euler"].q, atol=1e-4)
    assert not np.array_equal(runs["rk4"].q, runs["euler"].q)


def test_unstable_setting_stops_with_partial_result(tmp_path):
    """K_c with the wrong sign diverges; the partial result survives."""
    s = get_scenario("paper-nominal-rfpt")
    gains = dict(s.gains, K_c=1e7)
    with pytest.raises(DivergenceError, match=r"diverged at t = 0\.0\d+ s") as info:
        s.run(gains=gains, duration=1.0)
    partial = info.value.result
    assert partial.status == "diverged" and "diverged at t" in partial.message
    assert 10 < len(partial.t) < 10000
    assert np.all(np.isfinite(partial.q))
    loaded = SimulationResult.load(partial.save(tmp_path / "partial.npz"))
    assert loaded.status == "diverged"
    np.testing.assert_array_equal(loaded.q, partial.q)


def test_interrupt_keeps_partial_result():
    def stop(progress):
        raise KeyboardInterrupt

    with pytest.raises(SimulationInterrupted) as info:
        get_scenario("paper-nominal").run(duration=5.0, progress=stop)
    assert info.value.result.status == "interrupted"
    assert 0 < len(info.value.result.t) < 50000


@pytest.mark.parametrize(
    "overrides, match",
    [
        ({"dt": 0.0}, "dt:? must be"),
        ({"dt": -1e-3}, "dt:? must be"),
        ({"dt": 0.5, "duration": 0.1}, "longer than the duration"),
        ({"duration": float("nan")}, "duration"),
        ({"log_every": 0}, "log_every"),
        ({"integrator": "leapfrog"}, "integrator.*'leapfrog'.*rk4"),
    ],
)
def test_bad_settings(overrides, match):
    with pytest.raises(ValueError, match=match):
        get_scenario("paper-nominal").run(**overrides)
