"""Faults the simulation survives or reports: torque saturation, a sudden
payload, sensor faults, the RFPT leaving its convergence region."""

from __future__ import annotations

import math

import numpy as np
import pytest
from matplotlib.image import imread

from adaptive_rfpt.controllers import RFPTDeformation
from adaptive_rfpt.dynamics import RigidBodyDynamics
from adaptive_rfpt.plotting import (
    parameter_error_to_current_plant,
    plot_event_response,
    save_figure,
)
from adaptive_rfpt.robots import load_robot
from adaptive_rfpt.robots.perturbation import physically_consistent, with_payload
from adaptive_rfpt.scenarios import get_scenario
from adaptive_rfpt.simulation import ARRAYS, DivergenceError, simulate
from adaptive_rfpt.simulation.events import PayloadChange, payload_response
from adaptive_rfpt.simulation.sensors import SensorModel

# -- torque saturation ---------------------------------------------------------------


def test_saturation_clips_logs_counts_and_tunes_with_the_applied_torque(user_loop):
    built = get_scenario("paper-nominal-rfpt").replace(duration=0.3, log_every=1).build()
    assert built.plant.torque_limit is None  # auto: off for the paper plant
    limit = np.array([60.0, 150.0, 20.0])
    built.plant.torque_limit = limit
    result = built.run()
    sat = result.metadata["saturation"]
    assert sat["limit"] == limit.tolist() and sat["cycles"] == 3000
    counts = np.array(sat["saturated_cycles"])
    assert counts.sum() > 0 and sat["first_time"] is not None
    assert np.all(np.abs(result.tau) <= limit + 1e-12)  # the logged torque is the applied one
    at_limit = np.isclose(np.abs(result.tau), limit, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(at_limit.sum(axis=0), counts)
    # the tuning got exactly the applied torque, every cycle: the same estimates as a
    # loop that gives the controller's update() the clipped torque, and not the
    # estimates of one that gives it the commanded torque
    run = dict(cycles=3000, dt=1e-4, q0=built.q0, dq0=built.dq0)
    thetas, taus = user_loop(built.plant, built.controller, built.trajectory, **run)
    np.testing.assert_array_equal(taus, result.tau)
    np.testing.assert_array_equal(thetas, result.theta_hat)
    first = int(round(sat["first_time"] / 1e-4))
    run["cycles"] = first + 20
    commanded, _ = user_loop(built.plant, built.controller, built.trajectory,
                             use_applied=False, **run)
    np.testing.assert_array_equal(commanded[:first + 1], result.theta_hat[:first + 1])
    assert not np.array_equal(commanded[first + 1:], result.theta_hat[first + 1:first + 20])


def test_saturation_is_on_for_arms_and_off_for_the_paper_plant():
    ur5 = get_scenario("ur5").replace(duration=0.02)
    on, off = ur5.run(), ur5.replace(saturation=False).run()
    assert on.metadata["saturation"]["limit"] == [150.0, 150.0, 150.0, 28.0, 28.0, 28.0]
    assert on.metadata["saturation"]["saturated_cycles"] == [0] * 6
    assert "saturation" not in off.metadata
    for name in ARRAYS:  # nothing saturates: the numbers are the same
        np.testing.assert_array_equal(getattr(on, name), getattr(off, name), err_msg=name)
    paper = get_scenario("paper-nominal").run(duration=0.01)
    assert "saturation" not in paper.metadata
    forced = get_scenario("paper-nominal").replace(saturation=True).run(duration=0.01)
    assert forced.metadata["saturation"]["limit"] == [1e6, 1e6, 1e6]


# -- a sudden payload ------------------------------------------------------------------


def test_with_payload_adds_a_rigid_body_and_can_remove_it():
    ur5 = load_robot("ur5")
    before = ur5.model.inertias[6]
    heavy = with_payload(ur5, 2.0, com=[0.0, 0.0, 0.05], inertia=[0.01, 0.01, 0.01])
    after = heavy.model.inertias[6]
    assert after.mass == pytest.approx(before.mass + 2.0)
    assert physically_consistent(heavy)
    assert heavy.spec["payloads"][0]["joint"] == "wrist_3_joint"
    assert ur5.model.inertias[6].mass == before.mass  # the original is untouched
    back = with_payload(heavy, -2.0, com=[0.0, 0.0, 0.05], inertia=[0.01, 0.01, 0.01])
    np.testing.assert_allclose(back.model.inertias[6].toDynamicParameters(),
                               before.toDynamicParameters(), atol=1e-12)
    with pytest.raises(ValueError, match="non-physical"):
        with_payload(ur5, -1.0)
    with pytest.raises(ValueError, match="not a joint"):
        with_payload(ur5, 1.0, joint="gripper")


def test_payload_on_the_paper_plant_switches_the_true_parameters():
    """+5 kg on the hamper's axle with 10 kg m² about it: m 10 -> 15, θ 20 -> 30
    (the controller starts with the exact model on the nominal motion, so the payload
    is all it must learn)."""
    event = {"type": "payload", "time": 1.0, "mass": 5.0, "inertia": [5.0, 10.0, 5.0]}
    scenario = get_scenario("paper-nominal").replace(duration=3.0, log_every=10, events=[event],
                                                     model={}, initial_state="reference")
    built = scenario.build()
    original = built.plant.dynamics
    result = built.run()
    assert built.plant.dynamics is original  # restored after the run
    (record,) = result.metadata["events"]
    assert record["applied_at"] == pytest.approx(1.0)
    np.testing.assert_allclose(record["theta_true"], [30, 90, 30, 45, 300], rtol=1e-9)
    # the closed-form plant takes the same payload and gives the same run
    closed = scenario.replace(plant_engine="closed-form").run()
    np.testing.assert_allclose(closed.e, result.e, atol=1e-8 * np.abs(result.e).max())
    r = payload_response(result, 1.0)
    assert r["spike_ratio"] > 3  # the modified Slotine-Li feels the payload ...
    perr = parameter_error_to_current_plant(result)
    at = int(np.searchsorted(result.t, 1.0))
    assert perr[-1] < 0.9 * perr[at]  # ... and re-adapts towards the new plant (slowly)


def test_payload_on_the_ur5_spikes_the_error_and_the_rfpt_limits_it(tmp_path):
    event = {"type": "payload", "time": 0.5, "mass": 5.0}
    base = get_scenario("ur5").replace(model={}, duration=1.5, log_every=10, events=[event])
    runs = {"modified Slotine-Li": base.replace(controller="modified-slotine-li").run(),
            "+ RFPT": base.run()}
    spikes = {k: payload_response(r, 0.5) for k, r in runs.items()}
    assert spikes["modified Slotine-Li"]["spike_ratio"] > 100
    assert max(spikes["+ RFPT"]["spike"]) < 0.3 * max(spikes["modified Slotine-Li"]["spike"])
    for r in runs.values():
        assert r.status == "completed" and len(r.metadata["events"]) == 1
        assert r.metadata["saturation"]["saturated_cycles"] == [0] * 6
    # the figure, with the plotting module
    path = save_figure(plot_event_response({"ur5": runs}), tmp_path / "payload.png")
    image = imread(path)
    assert image.shape[:2] == (880, 700) and image[..., :3].std() > 0.05


def test_payload_event_checks():
    with pytest.raises(ValueError, match="mass must not be 0"):
        PayloadChange(time=1.0, mass=0.0)
    with pytest.raises(ValueError, match=">= 0"):
        PayloadChange(time=-1.0, mass=1.0)
    built = get_scenario("paper-nominal").replace(duration=0.01).build()
    late = PayloadChange(time=0.5, mass=1.0)
    with pytest.raises(ValueError, match="never happen"):
        simulate(built.plant, built.controller, built.trajectory, duration=0.01, events=[late])
    offset = PayloadChange(time=0.0, mass=1.0, com=[0.1, 0.0, 0.0])
    closed = get_scenario("paper-nominal").replace(plant_engine="closed-form").build()
    with pytest.raises(ValueError, match="axle"):
        offset.dynamics_after(closed.plant.dynamics)
    assert isinstance(offset.dynamics_after(built.plant.dynamics), RigidBodyDynamics)


# -- sensor faults ---------------------------------------------------------------------

FAULTS = [
    {"type": "nan", "start": 0.05, "cycles": 5, "joints": ["beam"]},
    {"type": "drop", "start": 0.1, "cycles": 10},
    {"type": "freeze", "start": 0.15, "cycles": 20, "joints": [0]},
]


def test_sensor_faults_are_detected_held_and_counted():
    s = get_scenario("paper-nominal-rfpt").replace(
        duration=0.3, plant_engine="closed-form", sensor={"cutoff": math.inf, "faults": FAULTS})
    built = s.build()
    assert built.sensor.faults[0]["joints"] == [1]  # the name, as a model index
    result = built.run()
    assert result.status == "completed"
    assert np.all(np.isfinite(result.tau)) and np.all(np.isfinite(result.theta_hat))
    stats = result.metadata["sensor_faults"]
    assert stats["policy"] == "hold last valid value"
    assert stats["injected"] == {"drop": 30, "freeze": 20, "nan": 5}
    assert stats["detected"] == stats["injected"] and stats["undetected"] == 0
    assert stats["held_cycles"] == [10 + 20, 10 + 5, 10]
    assert stats["first_time"] == pytest.approx(0.05)
    assert stats["last_time"] == pytest.approx(0.1519)  # the freeze's 20th cycle
    # a few held cycles barely disturb the tracking
    clean = s.replace(sensor={"cutoff": math.inf}).run()
    assert np.max(np.abs(result.e)) < 2 * np.max(np.abs(clean.e)) + 1e-5


def test_a_nan_measurement_never_reaches_the_controller():
    sensor = SensorModel(cutoff=math.inf, faults=[{"type": "nan", "start": 0.0, "cycles": 3}])
    sensor.reset(1e-4, np.array([0.1, 0.2]), np.array([1.0, 2.0]))
    for k in range(4):
        q, dq = sensor.measure(np.array([0.1, 0.2]) + k, np.array([1.0, 2.0]) + k)
        assert np.all(np.isfinite(q)) and np.all(np.isfinite(dq))
        assert np.all(np.isfinite(sensor.acceleration()))
        if k < 3:  # held: the initial state, the only valid value so far
            np.testing.assert_array_equal(q, [0.1, 0.2])
    # the first valid sample: the difference over the gap, (dq_3 - dq_0) / (4 dt)
    np.testing.assert_allclose(sensor.acceleration(), [3.0 / 4e-4] * 2)
    with pytest.raises(ValueError, match="type"):
        SensorModel(faults=[{"type": "glitch", "start": 0.0}])
    with pytest.raises(ValueError, match="joint 5"):
        SensorModel(faults=[{"type": "nan", "start": 0.0, "joints": [5]}]).reset(
            1e-4, np.zeros(2), np.zeros(2))


def test_the_loop_refuses_a_non_finite_torque():
    built = get_scenario("paper-nominal").replace(duration=0.01).build()
    built.controller.theta0 = np.full(5, 1e308)  # finite, but Y Θ^ overflows
    with pytest.raises(DivergenceError, match="torque is not finite") as info:
        built.run()
    assert info.value.result.status == "diverged" and len(info.value.result.t) == 0


# -- the RFPT's convergence region -----------------------------------------------------


def test_rfpt_monitor_flags_geometric_growth_only():
    rfpt = RFPTDeformation(K_c=-1e7, B_c=1.0, A_c=1e-8)
    rfpt.reset()
    rfpt.command(np.zeros(2))
    for k in range(40):  # slow drift: 1 % a cycle -> no warning
        rfpt.observe(np.array([1e-3 * 1.01**k, 0.0]))
        rfpt.command(np.zeros(2))
    assert rfpt.warning_count == 0
    for k in range(40):  # geometric divergence: 1.8x a cycle -> a warning
        rfpt.observe(np.array([1e-3 * 1.8**k, 0.0]))
        rfpt.command(np.zeros(2))
    assert rfpt.warning_count >= 1
    w = rfpt.diagnostics(1e-4)["warnings"][0]
    assert w["growth"] >= 1e3 and w["rising_cycles"] >= 15 and w["time"] > 40e-4
    with pytest.raises(ValueError, match="fallback"):
        rfpt.with_monitor(fallback="panic")


def test_rfpt_leaving_its_region_is_reported_and_the_fallback_rescues_the_run():
    """K_c with the wrong sign: the RFPT diverges; detected ~7 ms before the state does."""
    s = get_scenario("paper-nominal-rfpt")
    wrong = s.replace(gains=dict(s.gains, K_c=1e7), duration=0.5, initial_state="reference")
    with pytest.raises(DivergenceError, match="left its convergence region first at t = 0.0024"
                       ) as info:
        wrong.run()
    meta = info.value.result.metadata
    assert meta["rfpt_monitor"]["count"] >= 1 and meta["rfpt_warnings"][0]["fallback"] == "none"
    rescued = wrong.replace(rfpt_monitor={"fallback": "off"}).run()
    assert rescued.status == "completed"
    assert rescued.metadata["rfpt_monitor"]["count"] == 1
    assert np.max(np.abs(rescued.e)) < 0.05


def test_rfpt_monitor_leaves_the_paper_results_unchanged():
    s = get_scenario("paper-lugre-rfpt").replace(duration=0.2)
    on, off = s.run(), s.replace(rfpt_monitor=False).run()
    assert on.metadata["rfpt_monitor"]["count"] == 0 and on.metadata["rfpt_warnings"] == []
    assert off.metadata["rfpt_monitor"]["window"] is None
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(on, name), getattr(off, name), err_msg=name)
