"""``trajectory.hold_after``: every built-in arm scenario takes it, bad values name the key."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_rfpt.scenarios import BUILTIN_SCENARIOS, ScenarioError, scenario_from_dict
from adaptive_rfpt.scenarios.paths import parse_setting, set_path
from adaptive_rfpt.trajectories import HOLD_BLEND

ARM_SCENARIOS = [name for name, s in BUILTIN_SCENARIOS.items()
                 if s.trajectory.get("type") == "excitation"]


def _with_setting(name: str, text: str):
    data = BUILTIN_SCENARIOS[name].to_dict()
    path, value = parse_setting(text)
    set_path(data, path, value, cosmetic=True)
    return scenario_from_dict(data, source=f"{name} with --set {text}")


def test_the_arm_scenarios_are_found():
    assert {"ur5", "ur5-lugre", "panda"} <= set(ARM_SCENARIOS)


@pytest.mark.parametrize("name", ARM_SCENARIOS)
def test_every_arm_scenario_takes_hold_after(name):
    scenario = _with_setting(name, "trajectory.hold_after=1.0").replace(duration=0.002)
    built = scenario.build()
    assert built.trajectory.hold_after == 1.0
    result = built.run()
    assert result.status == "completed" and len(result.t) >= 2
    _, dq, ddq = built.trajectory(1.0 + HOLD_BLEND)
    np.testing.assert_array_equal(dq, 0.0)
    np.testing.assert_array_equal(ddq, 0.0)


def test_the_compiled_loop_holds_the_reference_still():
    scenario = _with_setting("ur5", "trajectory.hold_after=0.2").replace(duration=0.8,
                                                                         log_every=100)
    built = scenario.build()
    result = built.run()
    still = result.t >= 0.2 + HOLD_BLEND
    assert still.sum() >= 5
    np.testing.assert_allclose(result.qN[still], built.trajectory(0.8)[0][None, :].repeat(
        still.sum(), axis=0), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(result.dqN[still], 0.0)
    # on the blend the loop's reference is the trajectory's, bit for bit
    k = int(np.flatnonzero((result.t > 0.25) & (result.t < 0.2 + HOLD_BLEND))[0])
    np.testing.assert_array_equal(result.dqN[k], built.trajectory(float(result.t[k]))[1])


@pytest.mark.parametrize("text, message", [
    ("trajectory.hold_after=-1.0", "trajectory.hold_after.*>= 0"),
    ('trajectory.hold_after="soon"', "trajectory.hold_after.*number"),
    ("trajectory.hold_after=true", "trajectory.hold_after.*number"),
])
def test_bad_hold_after_is_a_scenario_error_naming_the_key(text, message):
    with pytest.raises(ScenarioError, match=message):
        _with_setting("ur5", text)


def test_hold_after_past_the_run_leaves_the_excitation_as_it_is():
    scenario = _with_setting("ur5", "trajectory.hold_after=100.0")
    built = scenario.build()
    free = BUILTIN_SCENARIOS["ur5"].build().trajectory
    for a, b in zip(built.trajectory(5.0), free(5.0), strict=True):
        np.testing.assert_array_equal(a, b)
