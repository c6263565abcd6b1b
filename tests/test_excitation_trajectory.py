"""The default excitation motion of any robot: inside the limits, incommensurate."""

import numpy as np
import pytest

from adaptive_rfpt.dynamics import RigidBodyDynamics
from adaptive_rfpt.robots import STANDARD_ARMS, load_robot
from adaptive_rfpt.scenarios import Scenario
from adaptive_rfpt.trajectories import (
    EXCITATION_BAND,
    HOME_LOAD,
    MARGIN_FRACTION,
    MOTION_LOAD,
    effort_load,
    excitation_trajectory,
    home_position,
    joint_margins,
    robot_excitation_trajectory,
)


@pytest.mark.parametrize("name", ["cart_beam_hamper", *STANDARD_ARMS])
def test_excitation_stays_inside_the_limits_with_margin(name):
    robot = load_robot(name)
    traj = robot_excitation_trajectory(robot, margin=0.1)
    assert traj.n == robot.n
    lo, hi = robot.lower_limits, robot.upper_limits
    finite = np.isfinite(lo) & np.isfinite(hi) & (hi > lo)
    q = np.array([traj(t)[0] for t in np.linspace(0.0, 120.0, 1201)])
    # the bound of the motion: offset ± sum of amplitudes
    reach = np.sum(np.abs(traj.amplitudes), axis=1)
    assert np.all(q.max(axis=0) <= traj.offsets + reach + 1e-12)
    assert np.all(traj.offsets - reach >= np.where(finite, lo + 0.1 - 1e-12, -np.inf))
    assert np.all(traj.offsets + reach <= np.where(finite, hi - 0.1 + 1e-12, np.inf))
    # every joint moves, with frequencies in the band, none repeated
    assert np.all(reach > 0.05)
    w = traj.frequencies
    assert w.min() >= EXCITATION_BAND[0] and w.max() <= EXCITATION_BAND[1]
    assert len(np.unique(np.round(w, 12))) == w.size


def test_home_is_the_middle_of_narrow_ranges_and_neutral_otherwise():
    lower = np.array([-2 * np.pi, -3.07, 0.0, 0.0])
    upper = np.array([2 * np.pi, -0.07, 2.97, 0.0])  # the last joint: no limits
    home = home_position(lower, upper, np.zeros(4))
    np.testing.assert_allclose(home, [0.0, -1.57, 1.485, 0.0])


def test_excitation_options_and_errors():
    traj = excitation_trajectory(
        np.full(2, -1.0), np.full(2, 1.0), np.zeros(2), amplitude=0.3, sines=2,
        band=(0.5, 1.0), phase_seed=1,
    )
    assert traj.amplitudes.shape == (2, 2)
    np.testing.assert_allclose(traj.amplitudes.sum(axis=1), 0.3)
    assert np.all(traj.phases != 0.0)
    with pytest.raises(ValueError, match="no room.*move the home inside the limits"):
        excitation_trajectory(np.full(1, -0.05), np.full(1, 0.05), np.zeros(1), home=[0.05])
    with pytest.raises(ValueError, match="band"):
        excitation_trajectory(np.full(1, -1.0), np.full(1, 1.0), np.zeros(1), band=(0.0, 1.0))


def test_scenario_excitation_trajectory_and_auto_space():
    s = Scenario(name="t", robot={"name": "z1"}, trajectory={"type": "excitation",
                                                           "amplitude": 0.2})
    assert s.parameter_space == "base"
    built = s.build()
    q0 = built.trajectory(0.0)[0]
    robot = built.robot
    assert np.all(q0 >= robot.lower_limits) and np.all(q0 <= robot.upper_limits)
    assert np.sum(built.trajectory.amplitudes, axis=1).max() <= 0.2 + 1e-12


def test_margin_scales_with_a_narrow_range():
    lower = np.array([-2.0, 0.0, -0.0104, 0.0])
    upper = np.array([2.0, 0.04, 0.0104, 0.0])  # the last joint: no limits
    np.testing.assert_allclose(
        joint_margins(lower, upper, 0.1), [0.1, 0.01, 0.0052, 0.1], rtol=1e-12
    )
    traj = excitation_trajectory(lower, upper, np.zeros(4), margin=0.1)
    total = traj.amplitudes.sum(axis=1)
    # a narrow joint centred in its range sweeps the middle half of it
    np.testing.assert_allclose(total, [0.5, 0.01, 0.0052, 0.5], rtol=1e-12)
    np.testing.assert_allclose(traj.offsets, [0.0, 0.02, 0.0, 0.0], atol=1e-15)
    assert MARGIN_FRACTION == 0.25


@pytest.mark.parametrize(
    "name, narrow",
    [
        ("panda_collision", ["panda_finger_joint1", "panda_finger_joint2"]),
        ("baxter", ["l_gripper_l_finger_joint", "l_gripper_r_finger_joint",
                    "r_gripper_l_finger_joint", "r_gripper_r_finger_joint"]),
    ],
)
def test_gripper_fingers_get_an_excitation_inside_their_limits(name, narrow):
    robot = load_robot(name)
    traj = robot_excitation_trajectory(robot)
    lo, hi = robot.lower_limits, robot.upper_limits
    margins = joint_margins(lo, hi)
    assert [robot.joint_names[j] for j in np.where(margins < 0.1)[0]] == narrow
    q = np.array([traj(t)[0] for t in np.linspace(0.0, 60.0, 3001)])
    finite = np.isfinite(lo) & np.isfinite(hi) & (hi > lo)
    assert np.all(q[:, finite] >= lo[finite] + margins[finite] - 1e-12)
    assert np.all(q[:, finite] <= hi[finite] - margins[finite] + 1e-12)
    for name_ in narrow:
        j = robot.joint_names.index(name_)
        width = hi[j] - lo[j]
        # the finger moves over a good part of the middle half of its range
        assert 0.3 * width < np.ptp(q[:, j]) <= 0.5 * width + 1e-12


def _loads(robot, dynamics, traj):
    effort = np.asarray(robot.effort_limits, dtype=float)
    home = effort_load(dynamics.gravity(traj.offsets), effort)
    motion = max(effort_load(dynamics.inverse_dynamics(*traj(float(t))), effort)
                 for t in np.arange(0.0, 30.0, 0.05))
    return home, motion


@pytest.mark.parametrize("name", ["talos_arm", "bravo7_no_ee"])
def test_the_default_excitation_respects_the_effort_limits(name):
    """talos_arm's and bravo7's mid-range homes hold the shoulder horizontal: gravity
    alone needs 97 % / 125 % of its effort limit there, so the plain excitation
    saturates; with the robot's dynamics the home moves to a lower gravity load."""
    robot = load_robot(name)
    dynamics = RigidBodyDynamics(robot)
    plain = robot_excitation_trajectory(robot)
    assert _loads(robot, dynamics, plain)[0] > 0.9
    aware = robot_excitation_trajectory(robot, dynamics)
    home, motion = _loads(robot, dynamics, aware)
    assert home <= HOME_LOAD and motion <= MOTION_LOAD, (home, motion)
    q = np.array([aware(t)[0] for t in np.linspace(0.0, 60.0, 3001)])
    lo, hi = robot.lower_limits, robot.upper_limits
    finite = np.isfinite(lo) & np.isfinite(hi) & (hi > lo)
    assert np.all(q[:, finite] > lo[finite]) and np.all(q[:, finite] < hi[finite])


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_a_lightly_loaded_robot_keeps_its_excitation(name):
    robot = load_robot(name)
    plain = robot_excitation_trajectory(robot)
    aware = robot_excitation_trajectory(robot, RigidBodyDynamics(robot))
    np.testing.assert_array_equal(aware.offsets, plain.offsets)
    np.testing.assert_array_equal(aware.amplitudes, plain.amplitudes)
