"""The rules that tie the loop's settings together, and the scenario layer reporting them
at the key."""

import math

import pytest

from adaptive_rfpt.budget import RunBudgetError, check_run_budget
from adaptive_rfpt.scenarios import Scenario, ScenarioError
from adaptive_rfpt.simulation.events import PayloadChange, event_cycle
from adaptive_rfpt.simulation.run_length import end_problem, run_cycles, step_problem
from adaptive_rfpt.simulation.sensors import fault_cycle


def test_step_problem():
    assert step_problem(1e-4, 1.0) is None and step_problem(1.0, 1.0) is None
    assert step_problem(0.5, 0.1) == "0.5 s is longer than the duration 0.1 s"


def test_end_problem_counts_cycles_as_the_loop_does():
    dt, duration = 0.3, 1.0
    cycles = run_cycles(duration, dt)
    assert cycles == 3  # round(3.33)
    # an event at 0.95 s is before the duration but after the last cycle (k = 4 >= 3)
    late = PayloadChange(time=0.95, mass=1.0)
    assert event_cycle(late, dt) == 4
    assert "not before the end of the run (0.9 s)" in end_problem(4, 0.95, cycles, dt)
    assert end_problem(event_cycle(PayloadChange(time=0.5, mass=1.0), dt), 0.5, cycles, dt) \
        is None
    # a fault starts at round(start / dt): 0.8 s is cycle 3, after the end too
    assert fault_cycle(0.8, dt) == 3 and end_problem(3, 0.8, cycles, dt) is not None
    assert fault_cycle(0.7, dt) == 2 and end_problem(2, 0.7, cycles, dt) is None


@pytest.mark.parametrize("data, match", [
    ({"duration": 1.0, "dt": 2.0}, r"dt: 2\.0 s is longer than the duration 1\.0 s"),
    ({"duration": 1.0, "dt": 0.3,
      "events": [{"type": "payload", "time": 0.95, "mass": 1.0}]},
     r"events\[0\]\.time: 0\.95 s is not before the end of the run \(0\.9 s\): it would "
     r"never happen"),
    ({"duration": 1.0, "dt": 0.3, "sensor": {"faults": [{"type": "nan", "start": 0.8}]}},
     r"sensor\.faults\[0\]\.start: 0\.8 s is not before the end of the run"),
    ({"duration": 1e308}, r"duration: 1e\+312 control cycles|duration: inf control cycles"),
    ({"duration": 0.01, "log_every": 1000}, r"log_every: log_every = 1000 leaves 1 logged row"),
])
def test_the_scenario_reports_each_rule_at_its_key(data, match):
    with pytest.raises(ScenarioError, match=match):
        Scenario.from_dict({"name": "x", **data})


def test_a_run_budget_error_names_the_setting_to_change():
    with pytest.raises(RunBudgetError, match="shorten the duration or raise dt") as info:
        check_run_budget(1e308, 1e-4)
    assert info.value.quantity == "cycles" and info.value.setting == "duration"
    with pytest.raises(RunBudgetError) as info:
        check_run_budget(0.01, 1e-4, 1000)
    assert info.value.quantity == "rows" and info.value.setting == "log_every"
    with pytest.raises(RunBudgetError, match="raise log_every or shorten the duration") as info:
        check_run_budget(1.0, 1e-4, 1, 6, 60, max_memory=1000)
    assert info.value.quantity == "memory" and info.value.setting == "log_every"
    assert math.isfinite(check_run_budget(1.0, 1e-4, 1, 6, 60).memory)
