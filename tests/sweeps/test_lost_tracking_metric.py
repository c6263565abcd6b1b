"""The sweeps' ``lost_tracking`` metric and status (docs/method.md §15)."""

from __future__ import annotations

from adaptive_rfpt.sweeps import METRICS
from adaptive_rfpt.sweeps.table import DONE_STATUSES, format_cell, outcome_values, parse_metric


def test_lost_tracking_is_a_metric_and_a_finished_status():
    assert "lost_tracking" in METRICS and "lost-tracking" in DONE_STATUSES
    outcome = {"status": "lost-tracking", "joint_names": ["a"], "max_abs_error": [3.0]}
    values = outcome_values(outcome, ["max_abs_error", "diverged", "lost_tracking"], ["a"])
    assert values == {"max_abs_error": 3.0, "max_abs_error[a]": 3.0, "diverged": False,
                      "lost_tracking": True}
    assert outcome_values({"status": "completed"}, ["lost_tracking"], [])["lost_tracking"] is False
    assert parse_metric("lost_tracking", format_cell(True)) is True
    assert parse_metric("lost_tracking", format_cell(False)) is False
