"""The pacer: releases on a fixed grid, sleep then spin, late cycles released at once."""

import pytest

from adaptive_rfpt.realtime import Pacer


def test_wait_sleeps_until_the_spin_then_spins_to_the_release(virtual_clock):
    pacer = Pacer(1e-3, spin=200e-6, clock=virtual_clock, sleep=virtual_clock.sleep)
    pacer.start(0.0)
    for k in range(1, 6):
        before = virtual_clock.slept
        now = pacer.wait(k)
        assert now >= pacer.release(k)
        assert now - pacer.release(k) <= 2 * virtual_clock.tick  # spun, not slept past it
        # It slept all of the period but the spin (less the clock readings' ticks).
        assert virtual_clock.slept - before == pytest.approx(1e-3 - 200e-6,
                                                             abs=10 * virtual_clock.tick)


def test_release_and_deadline_grid():
    pacer = Pacer(2e-3, clock=lambda: 10.0)
    pacer.start()
    assert pacer.release(0) == 10.0
    assert pacer.release(3) == pytest.approx(10.006)
    assert pacer.deadline(3) == pytest.approx(10.008)


def test_a_late_cycle_is_released_at_once_and_the_grid_stays(virtual_clock):
    pacer = Pacer(1e-3, clock=virtual_clock, sleep=virtual_clock.sleep)
    pacer.start(0.0)
    virtual_clock.now = 3.5e-3  # cycle 1 overran into cycle 3's period
    slept = virtual_clock.slept
    assert pacer.wait(2) == pytest.approx(3.5e-3, abs=1e-5)
    assert virtual_clock.slept == slept
    assert pacer.wait(4) >= 4e-3  # back on the grid
    assert pacer.wait(4) - 4e-3 < 1e-5


@pytest.mark.parametrize("period, spin", [(0.0, 1e-4), (-1e-3, 1e-4), (1e-3, -1.0)])
def test_bad_settings_are_refused(period, spin):
    with pytest.raises(ValueError):
        Pacer(period, spin=spin)
