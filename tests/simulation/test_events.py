"""Plant events: how many a run takes (adaptive_rfpt.simulation.events)."""

import pytest

from adaptive_rfpt.simulation.events import MAX_EVENTS, PayloadChange, checked_events


def test_a_run_refuses_more_events_than_it_takes():
    """simulate() and ClosedLoop take their events through checked_events."""
    change = PayloadChange(time=0.5, mass=1.0)
    assert len(checked_events([change] * MAX_EVENTS)) == MAX_EVENTS
    with pytest.raises(ValueError, match=f"101 plant events: a run takes at most {MAX_EVENTS}"):
        checked_events([change] * (MAX_EVENTS + 1))

