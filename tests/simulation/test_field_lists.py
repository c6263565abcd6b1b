"""One list of a cycle's logged fields: the result's arrays, the log's rows, a step's output."""

import dataclasses

from adaptive_rfpt import budget
from adaptive_rfpt.simulation import ARRAYS, JOINT_ARRAYS, SimulationResult
from adaptive_rfpt.simulation.closed_loop import CycleOutput
from adaptive_rfpt.simulation.cycle_log import JOINT_LOG


def test_the_result_arrays_are_the_result_fields():
    names = [f.name for f in dataclasses.fields(SimulationResult)]
    assert names[: len(ARRAYS)] == list(ARRAYS)
    assert ARRAYS == ("t", *JOINT_ARRAYS, "theta_hat")
    assert "q" in JOINT_ARRAYS and "friction" in JOINT_ARRAYS


def test_a_cycle_output_and_a_log_row_have_the_result_fields():
    fields = [f.name for f in dataclasses.fields(CycleOutput)]
    assert fields == ["t", *JOINT_ARRAYS, "theta"]
    assert JOINT_LOG.names == JOINT_ARRAYS
    assert budget.JOINT_ARRAYS == len(JOINT_ARRAYS)  # the run budget's count (layer 0)
