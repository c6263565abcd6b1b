"""The one-cycle API refuses arrays of the wrong shape or dtype at its public
boundary (the compiled kernels inside read them unchecked)."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_rfpt.controllers import modified_slotine_li_rfpt
from adaptive_rfpt.controllers.boundary import JointArrayError, joint_vector
from adaptive_rfpt.dynamics import make_parameter_space
from adaptive_rfpt.errors import InputError
from adaptive_rfpt.simulation import ClosedLoop, Plant, simulate
from adaptive_rfpt.trajectories import SumOfSines

BAD = {
    "length 1": (np.zeros(1), "has shape (1,), expected (6,): one value per joint"),
    "length 5": (np.zeros(5), "has shape (5,), expected (6,)"),
    "length 0": (np.zeros(0), "has shape (0,), expected (6,)"),
    "scalar": (0.0, "has shape (), expected (6,)"),
    "2-D": (np.zeros((6, 1)), "has shape (6, 1), expected (6,)"),
    "strings": (np.array(["a"] * 6), "has dtype <U1, not real numbers"),
    "complex": (np.zeros(6, dtype=complex), "has dtype complex128, not real numbers"),
    "objects": ([None] * 6, "has dtype object, not real numbers"),
    "ragged": ([[1.0], [1.0, 2.0]], "is not an array of numbers"),
}


@pytest.fixture(scope="module")
def controller(ur5_dyn):
    space = make_parameter_space("base", ur5_dyn)
    ctrl = modified_slotine_li_rfpt(space, space.true_parameters(), Lambda=10.0, K_D=100.0,
                                    K_c=-1e5, A_c=1e-6)
    ctrl.reset(1e-3)
    return ctrl


@pytest.mark.parametrize("case", list(BAD))
@pytest.mark.parametrize("position", range(5))
def test_step_refuses_a_wrong_array_in_any_position(controller, case, position):
    value, fragment = BAD[case]
    args = [np.zeros(6) for _ in range(5)]
    args[position] = value
    name = ("q", "dq", "qN", "dqN", "ddqN")[position]
    with pytest.raises(JointArrayError, match=rf"^{name}: ") as info:
        controller.step(*args)
    assert fragment in str(info.value)
    assert isinstance(info.value, InputError)
    assert not controller.record[0]["stepped"]  # nothing of the cycle ran


def test_update_refuses_a_wrong_array_and_the_cycle_goes_on(controller):
    z = np.zeros(6)
    first = controller.step(z, z, z, z, z).tau
    for bad in (np.zeros(5), 0.0, np.zeros((2, 6))):
        with pytest.raises(JointArrayError, match=r"^ddq: has shape"):
            controller.update(bad)
        with pytest.raises(JointArrayError, match=r"^tau_applied: has shape"):
            controller.update(z, bad)
    controller.update(z)
    controller.reset(1e-3)
    again = controller.step(z, z, z, z, z).tau
    np.testing.assert_allclose(again, first, rtol=0, atol=0)  # the same, call after call
    controller.update(z)


def test_lists_and_integers_are_taken(controller):
    controller.reset(1e-3)
    expected = controller.step(np.zeros(6), np.zeros(6), np.full(6, 0.1), np.zeros(6),
                               np.zeros(6)).tau
    controller.update(np.zeros(6))
    controller.reset(1e-3)
    got = controller.step([0] * 6, np.zeros(6, dtype=np.int32), [0.1] * 6, (0,) * 6,
                          np.zeros(6)[::1]).tau
    controller.update([0] * 6)
    np.testing.assert_allclose(got, expected, rtol=0, atol=0)


def test_reset_refuses_a_wrong_theta0(controller):
    with pytest.raises(JointArrayError, match=r"theta0 has 3 entries but the parameter "
                                              r"space has"):
        controller.reset(1e-3, np.zeros(3))
    with pytest.raises(JointArrayError, match="theta0: is not an array of numbers"):
        controller.reset(1e-3, ["x"] * controller.space.dim)
    controller.reset(1e-3)


def test_joint_vector_copies_only_what_is_not_ready():
    ready = np.zeros(4)
    assert joint_vector(ready, 4, "q") is ready
    strided = np.zeros(8)[::2]
    out = joint_vector(strided, 4, "q")
    assert out is not strided and out.flags.c_contiguous and out.dtype == np.float64


def test_closed_loop_and_simulate_refuse_wrong_arrays(ur5_dyn):
    space = make_parameter_space("base", ur5_dyn)
    ctrl = modified_slotine_li_rfpt(space, space.true_parameters(), Lambda=10.0, K_D=100.0,
                                    K_c=-1e5, A_c=1e-6)
    plant = Plant(ur5_dyn)
    traj = SumOfSines(np.full((6, 1), 0.1), np.ones((6, 1)))
    loop = ClosedLoop(plant, ctrl, traj, dt=1e-3)
    with pytest.raises(JointArrayError, match=r"^q0: has shape \(2,\), expected \(6,\)"):
        loop.reset(np.zeros(2))
    with pytest.raises(JointArrayError, match=r"^dq0: has shape \(\), expected"):
        loop.reset(np.zeros(6), 1.0)
    short = SumOfSines(np.full((2, 1), 0.1), np.ones((2, 1)))
    with pytest.raises(JointArrayError, match=r"the trajectory's qN\(0\): has shape \(2,\)"):
        ClosedLoop(plant, ctrl, short, dt=1e-3).reset()
    with pytest.raises(JointArrayError, match=rf"^theta_true: has shape \(3,\), expected "
                                              rf"\({space.dim},\): one value per parameter"):
        simulate(plant, ctrl, traj, duration=0.01, dt=1e-3, theta_true=np.zeros(3))
    with pytest.raises(TypeError, match=r"events\[0\] is a int, not a plant event"):
        simulate(plant, ctrl, traj, duration=0.01, dt=1e-3, events=[1])
    result = simulate(plant, ctrl, traj, duration=0.01, dt=1e-3,
                      theta_true=space.true_parameters())
    assert result.parameter_error().shape == (10,)
