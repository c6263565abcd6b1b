"""The safeguard's upper bound ``H^ ⪯ κ H^_0``: it keeps the RFPT inside its region on a
light wrist, and changes nothing where it is not reached (docs/method.md §9)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from adaptive_rfpt.controllers.safeguard import UPPER, InertiaSafeguard, admissible
from adaptive_rfpt.dynamics.inertia_basis import InertiaBasis
from adaptive_rfpt.scenarios import get_scenario, robot_scenario

LIGHT_WRIST = Path(__file__).resolve().parents[1] / "data" / "light_wrist_arm.urdf"


def _admissible(guard: InertiaSafeguard, theta, theta0) -> bool:
    B = InertiaBasis([[0], [1]], 2)  # column k on joint k alone: H^(Θ) = diag(Θ)
    B.values[:] = 1.0
    H0, H, D, L = (np.zeros((2, 2)) for _ in range(4))
    H0[:] = np.diag(theta0)
    return bool(admissible(guard.record, B.kernel_data, np.asarray(theta, float), H0, H, D, L))


def test_the_upper_bound_rejects_an_inertia_beyond_kappa_times_the_start():
    theta0 = np.array([1.0, 2.0])
    assert InertiaSafeguard().upper == UPPER == 10.0
    guard = InertiaSafeguard(upper=10.0)
    assert _admissible(guard, [9.9, 2.0], theta0)
    assert not _admissible(guard, [10.1, 2.0], theta0)
    assert not _admissible(guard, [1.0, 20.5], theta0)
    assert _admissible(InertiaSafeguard(upper=0), [10.1, 2.0], theta0)  # off
    assert not _admissible(guard, [0.05, 2.0], theta0)  # the lower bound still holds
    for bad in (1.0, 0.5, -2.0):
        with pytest.raises(ValueError, match="upper"):
            InertiaSafeguard(upper=bad)
    assert InertiaSafeguard(upper=5.0).to_dict()["upper"] == 5.0


def _light_wrist(upper=None):
    scenario = robot_scenario(str(LIGHT_WRIST), duration=1.0).replace(
        model={"mass_scale": 1.5})
    if upper is not None:
        scenario = scenario.replace(safeguard={**scenario.to_dict()["safeguard"],
                                               "upper": upper})
    return scenario.run()


@pytest.mark.slow
def test_a_light_wrist_holds_with_the_upper_bound_and_not_without():
    unbounded = _light_wrist(upper=0)
    saturated = unbounded.metadata["saturation"]["saturated_cycles"]
    assert saturated[6] > 100  # joint_7 hits its 9 N m
    assert unbounded.metadata["rfpt_monitor"]["count"] >= 1
    held = _light_wrist()
    assert held.metadata["saturation"]["saturated_cycles"] == [0] * 7
    assert held.metadata["rfpt_monitor"]["count"] == 0
    assert held.metadata["safeguard"]["interventions"] > 0
    assert np.max(held.max_abs_error(0.1)) < 1e-2


@pytest.mark.slow
def test_the_upper_bound_changes_nothing_where_it_is_not_reached():
    base = get_scenario("ur5-lugre").replace(duration=0.5)
    off = base.replace(safeguard={**base.to_dict()["safeguard"], "upper": 0}).run()
    on = base.run()
    np.testing.assert_array_equal(on.theta_hat, off.theta_hat)
    np.testing.assert_array_equal(on.q, off.q)
    assert on.metadata["safeguard"]["upper"] == UPPER
