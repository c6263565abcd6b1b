"""The URDF's joint damping and friction in the plant, and the excitation inside the
velocity limits (docs/method.md §10, §13)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from adaptive_rfpt.dynamics import RigidBodyDynamics
from adaptive_rfpt.robots import load_robot
from adaptive_rfpt.scenarios import Scenario
from adaptive_rfpt.scenarios.builder import JointFrictionWarning
from adaptive_rfpt.simulation.urdf_friction import (
    COULOMB_STIFFNESS,
    COULOMB_V_EPS,
    StiffDampingWarning,
    urdf_joint_friction,
)
from adaptive_rfpt.trajectories import VELOCITY_LOAD, excitation_trajectory, peak_velocity


def outside_scenario(outside_robots, **robot):
    return Scenario(name="outside", robot={"name": str(outside_robots.urdf),
                                           "lock_joints": ["J5"], **robot},
                    trajectory={"type": "excitation"}, duration=0.01,
                    parameter_space={"kind": "base", "viscous": "all", "coulomb": "all"})


def built(scenario):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = scenario.build()
    return result, [w for w in caught]


def test_the_plant_applies_the_urdf_damping_and_friction(outside_robots):
    build, _ = built(outside_scenario(outside_robots, urdf_friction=True))
    [model] = build.plant.friction
    assert model.joints == [0] and model.viscous == 0.5 and model.coulomb == 0.2
    q, dq, tau = np.array([0.2, -0.4]), np.array([0.7, -0.3]), np.array([1.0, 2.0])
    ddq, force, _ = build.plant.acceleration(0.0, q, dq, build.plant.initial_state(), tau)
    friction = np.array([0.5 * 0.7 + 0.2 * np.tanh(0.7 / model.v_eps), 0.0])
    np.testing.assert_allclose(force, friction, rtol=1e-12, atol=1e-15)
    plain = RigidBodyDynamics(build.robot)
    np.testing.assert_allclose(ddq, plain.forward_dynamics(q, dq, tau - friction),
                               rtol=1e-12, atol=1e-12)
    # The plant's Θ holds them in the friction columns.
    names = list(build.controller.space.names)
    np.testing.assert_allclose(build.theta_true[names.index("J1.F_v")], 0.5, rtol=1e-9)
    np.testing.assert_allclose(build.theta_true[names.index("J1.F_c")], 0.2, rtol=1e-9)
    np.testing.assert_allclose(build.theta_true[names.index("J2.F_v")], 0.0, atol=1e-9)


def test_without_urdf_friction_the_plant_leaves_them_out_and_says_so(outside_robots):
    build, caught = built(outside_scenario(outside_robots))
    assert build.plant.friction == []
    [warning] = [w for w in caught if issubclass(w.category, JointFrictionWarning)]
    assert "joint damping or friction at 1 joints (J1)" in str(warning.message)
    assert "robot.urdf_friction = true" in str(warning.message)
    names = list(build.controller.space.names)
    assert build.theta_true[names.index("J1.F_v")] == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize(("name", "warned"), [("panda", False), ("talos_arm", True)])
def test_urdf_friction_left_out_is_a_warning_only_where_it_matters(name, warned):
    """panda's damping (0.003 N m s/rad against 87 N m) is below 1 % of its effort
    limits; talos_arm's wrist friction (1 N m against 1 N m) is not."""
    import warnings

    from adaptive_rfpt.robots import load_robot
    from adaptive_rfpt.scenarios.builder import warn_urdf_friction_ignored

    robot = load_robot(name)
    assert np.any(robot.joint_damping > 0.0) or np.any(robot.joint_friction > 0.0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        warn_urdf_friction_ignored(robot)
    assert any(issubclass(w.category, JointFrictionWarning) for w in caught) == warned


def test_the_coulomb_smoothing_keeps_a_light_joint_stable():
    text = """<robot name="wrist"><link name="a"/>
      <joint name="roll" type="revolute"><parent link="a"/><child link="b"/><axis xyz="1 0 0"/>
        <limit lower="-3" upper="3" effort="5" velocity="2"/>
        <dynamics damping="0.01" friction="1"/></joint>
      <link name="b"><inertial><origin xyz="0 0 0.05"/><mass value="0.1"/>
        <inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link>
      </robot>"""
    robot = load_robot(text)
    dt = 1e-4
    [model] = urdf_joint_friction(robot, dt)
    mobility = 1.0 / RigidBodyDynamics(robot).inertia(robot.neutral())[0, 0]
    assert model.v_eps > COULOMB_V_EPS
    np.testing.assert_allclose(model.coulomb / model.v_eps * mobility * dt, COULOMB_STIFFNESS,
                               rtol=1e-9)
    # A heavy joint keeps the default smoothing.
    heavy = load_robot(text.replace('value="0.1"', 'value="100"').replace("1e-5", "1"))
    assert urdf_joint_friction(heavy, dt)[0].v_eps == COULOMB_V_EPS
    # Damping too stiff for the step is reported with the fix.
    stiff = load_robot(text.replace('damping="0.01"', 'damping="5"'))
    with pytest.warns(StiffDampingWarning, match=r"too stiff for dt = 0.0001 s.*roll.*lower dt"):
        urdf_joint_friction(stiff, dt)


def test_the_default_excitation_stays_inside_the_velocity_limits(outside_robots):
    build, _ = built(outside_scenario(outside_robots))
    robot, trajectory = build.robot, build.trajectory
    peak = peak_velocity(trajectory)
    # J2's limit is 0.3 rad/s: scaled to 80 % of it; J1 (2 rad/s) keeps its amplitudes.
    np.testing.assert_allclose(peak[1], VELOCITY_LOAD * 0.3, rtol=1e-12)
    free = excitation_trajectory(robot.lower_limits, robot.upper_limits, robot.neutral())
    np.testing.assert_allclose(trajectory.amplitudes[0], free.amplitudes[0], rtol=0, atol=0)
    assert peak_velocity(free)[1] > 0.3  # the motion that was too fast
    # The sampled speed never exceeds the bound.
    speeds = np.array([trajectory(t)[1] for t in np.linspace(0.0, 30.0, 3001)])
    assert np.max(np.abs(speeds[:, 1])) <= VELOCITY_LOAD * 0.3 + 1e-12
