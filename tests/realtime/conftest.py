"""Fixtures of the paced loop: a virtual clock (deterministic runs) and the ur5
scenario built once."""

import pytest


class VirtualClock:
    """A clock [s] that advances by ``tick`` at every reading and by the time slept."""

    def __init__(self, tick: float = 1e-6):
        self.now = 0.0
        self.tick = tick
        self.slept = 0.0

    def __call__(self) -> float:
        self.now += self.tick
        return self.now

    def sleep(self, seconds: float) -> None:
        self.now += seconds
        self.slept += seconds


@pytest.fixture
def virtual_clock():
    return VirtualClock()


@pytest.fixture(scope="session")
def ur5_scenario():
    from adaptive_rfpt.scenarios import get_scenario

    return get_scenario("ur5")


@pytest.fixture
def ur5_built(ur5_scenario):
    """The ur5 scenario's objects, built anew (a run changes the controller's state)."""
    return ur5_scenario.build()
