"""Lost tracking (docs/method.md §15): a completed run that ends farther from its
nominal motion than the motion is large says so."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_rfpt.scenarios import get_scenario
from adaptive_rfpt.simulation import LOST_TRACKING, STATUSES, SimulationResult, lost_tracking
from adaptive_rfpt.simulation.tracking import FINAL_WINDOW, SIZE_FLOOR

T = np.linspace(0.0, 1.0, 101)
#: Joint a moves over [−1, 1] (size 2), joint b over [0, 0.5] (size 0.5).
QN = np.column_stack([np.sin(2 * np.pi * T), 0.25 * (1 - np.cos(2 * np.pi * T))])


def _error(final_a: float, final_b: float = 0.0) -> np.ndarray:
    e = np.zeros_like(QN)
    e[-5:] = [final_a, final_b]  # within the final 10 %
    return e


def test_a_run_that_stays_within_its_motion_tracked():
    assert lost_tracking(T, _error(1.9, 0.49), QN, ["a", "b"]) is None
    # an error before the final window does not count
    e = np.zeros_like(QN)
    e[50] = [100.0, 100.0]
    assert lost_tracking(T, e, QN, ["a", "b"]) is None


def test_an_error_beyond_the_motion_at_the_end_is_lost_tracking():
    message = lost_tracking(T, _error(2.1, 0.2), QN, ["a", "b"])
    assert message.startswith(f"lost tracking: over the last {FINAL_WINDOW:.0%} of the run")
    assert "1 joint(s): a 2.1 (its motion spans 2)" in message and " b " not in message
    assert "b nan" in lost_tracking(T, _error(0.0, np.nan), QN, ["a", "b"])


def test_the_initial_error_counts_as_motion():
    e = _error(2.9)
    e[0, 0] = 1.0  # started 1 off: size 2 + 1
    assert lost_tracking(T, e, QN, ["a", "b"]) is None


def test_a_still_joint_is_judged_against_the_floor():
    """A joint that should not move: a tracking error of a few µrad (or one that
    started a nanometre off) is not lost; an error beyond SIZE_FLOOR is; NaN is."""
    still = np.column_stack([QN[:, 0], np.zeros_like(T)])
    e = _error(0.0, 5.6e-5)
    e[0, 1] = 1e-9
    assert lost_tracking(T, e, still, ["a", "b"]) is None
    assert "b 0.5 (its motion spans 0.001)" in lost_tracking(T, _error(0.0, 0.5), still,
                                                              ["a", "b"])
    assert "b nan" in lost_tracking(T, _error(0.0, np.nan), still, ["a", "b"])
    assert SIZE_FLOOR == 1e-3
    nominal = still.copy()
    nominal[-1, 1] = np.nan  # a non-finite nominal motion cannot be tracked either
    assert lost_tracking(T, _error(0.0, 0.0), nominal, ["a", "b"]) is not None


@pytest.fixture(scope="module")
def lost_run():
    """The paper plant under computed torque with a model 20 times too light: the
    inverted pendulum falls over and swings, far off its motion."""
    return get_scenario("paper-nominal").replace(
        controller="computed-torque", model={"mass_scale": 0.05}, duration=2.0,
        log_every=10).run()


def test_simulate_reports_lost_tracking(lost_run, tmp_path):
    assert LOST_TRACKING in STATUSES
    assert lost_run.status == "lost-tracking"
    assert "beam" in lost_run.message and "hamper" in lost_run.message
    assert lost_run.summary()["status"] == "lost-tracking"
    loaded = SimulationResult.load(lost_run.save(tmp_path / "r.npz"))
    assert (loaded.status, loaded.message) == (lost_run.status, lost_run.message)


def test_a_run_that_tracks_is_completed():
    r = get_scenario("paper-nominal-rfpt").run(duration=2.0, log_every=10)
    assert r.status == "completed" and r.message == ""
