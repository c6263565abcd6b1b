"""Continuous joints loaded as revolute joints on their angle: the same kinematics
and dynamics as Pinocchio's (cos θ, sin θ) model, and q + δt dq == pin.integrate."""

from __future__ import annotations

import contextlib
import io

import example_robot_data
import numpy as np
import pinocchio as pin
import pytest

from adaptive_rfpt.robots import RobotLoadError, load_robot
from adaptive_rfpt.robots.continuous_joints import (
    angles_to_configuration,
    configuration_to_angles,
    unbounded_joint_ids,
    with_revolute_joints,
)

#: Fixed-base example-robot-data robots with continuous joints -> those joints (a prefix).
CONTINUOUS = {
    "double_pendulum_continuous": ["joint1", "joint2"],
    "kinova": ["j2s6s200_joint_1", "j2s6s200_joint_4", "j2s6s200_joint_6"],
    "bravo7_no_ee": ["joint1", "joint4", "joint6"],
    "tiago_no_hand": ["wheel_left_joint", "wheel_right_joint"],
}

#: A continuous joint about an unaligned axis, then a revolute and a prismatic one.
UNALIGNED = """<?xml version="1.0"?>
<robot name="unaligned">
  <link name="base"/>
  <joint name="spin" type="continuous">
    <parent link="base"/><child link="a"/><axis xyz="0 0.6 0.8"/>
    <limit effort="7" velocity="3"/>
  </joint>
  <link name="a">
    <inertial><origin xyz="0.1 0 0.2"/><mass value="1"/>
      <inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.03" iyz="0" izz="0.025"/></inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="a"/><child link="b"/><origin xyz="0 0 0.3" rpy="0.1 0.2 0.3"/>
    <axis xyz="1 0 0"/><limit lower="-2" upper="2" effort="5" velocity="4"/>
  </joint>
  <link name="b">
    <inertial><origin xyz="0 0.1 0.1"/><mass value="0.5"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="slide" type="prismatic">
    <parent link="b"/><child link="c"/><origin xyz="0 0.2 0"/>
    <axis xyz="0 0 1"/><limit lower="-0.1" upper="0.1" effort="20" velocity="1"/>
  </joint>
  <link name="c">
    <inertial><mass value="0.3"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
</robot>
"""


def original_model(name: str):
    """The model example-robot-data builds, with its (cos θ, sin θ) joints."""
    with contextlib.redirect_stdout(io.StringIO()):
        return example_robot_data.load(name).model


@pytest.fixture(scope="module", params=[*CONTINUOUS, "unaligned"])
def models(request):
    """(original Pinocchio model, the loaded Robot) of each robot with continuous joints."""
    if request.param == "unaligned":
        return pin.buildModelFromXML(UNALIGNED), load_robot(UNALIGNED, gravity=9.81)
    original = original_model(request.param)
    original.gravity.linear = np.array([0.0, 0.0, -9.81])
    return original, load_robot(request.param)


def test_continuous_joints_load_as_one_coordinate_each(models):
    original, robot = models
    assert original.nq > original.nv
    assert robot.model.nq == robot.model.nv == original.nv == robot.n
    assert robot.joint_names == [str(original.names[i]) for i in range(1, original.njoints)]
    converted = [str(original.names[i]) for i in unbounded_joint_ids(original)]
    assert robot.continuous_joints == converted and converted
    for name in converted:
        j = robot.joint_names.index(name)
        assert robot.lower_limits[j] == -np.inf and robot.upper_limits[j] == np.inf
    # the other joints keep their limits; every joint keeps its effort and velocity limits
    kept = [j for j, name in enumerate(robot.joint_names) if name not in converted]
    lower = configuration_to_angles(original, original.lowerPositionLimit)
    np.testing.assert_array_equal(robot.lower_limits[kept], lower[kept])
    np.testing.assert_array_equal(robot.effort_limits, original.effortLimit)
    np.testing.assert_array_equal(robot.model.velocityLimit, original.velocityLimit)
    np.testing.assert_array_equal(robot.model.armature, original.armature)
    assert len(robot.model.frames) == len(original.frames)


def test_euler_step_on_the_angle_is_pin_integrate(models, rng):
    original, robot = models
    for _ in range(20):
        theta = rng.uniform(-10.0, 10.0, robot.n)
        dq = 3.0 * rng.standard_normal(robot.n)
        dt = rng.uniform(1e-4, 0.5)
        stepped = angles_to_configuration(original, theta + dt * dq)
        integrated = pin.integrate(original, angles_to_configuration(original, theta), dt * dq)
        np.testing.assert_allclose(stepped, integrated, rtol=0, atol=1e-12)


def test_difference_is_the_wrapped_angle_difference(models, rng):
    original, robot = models
    converted = [robot.joint_names.index(n) for n in robot.continuous_joints]
    for _ in range(20):
        a, b = rng.uniform(-10.0, 10.0, robot.n), rng.uniform(-10.0, 10.0, robot.n)
        delta = b - a
        delta[converted] = np.angle(np.exp(1j * delta[converted]))  # wrapped to (-π, π]
        difference = pin.difference(
            original, angles_to_configuration(original, a), angles_to_configuration(original, b)
        )
        np.testing.assert_allclose(difference, delta, rtol=0, atol=1e-12)


def test_configuration_round_trip(models, rng):
    original, robot = models
    theta = rng.uniform(-np.pi, np.pi, robot.n)
    again = configuration_to_angles(original, angles_to_configuration(original, theta))
    np.testing.assert_allclose(again, theta, rtol=0, atol=1e-14)


def test_same_dynamics_and_regressor_at_corresponding_configurations(models, rng):
    original, robot = models
    new = robot.model
    d_orig, d_new = original.createData(), new.createData()
    for _ in range(5):
        theta = rng.uniform(-10.0, 10.0, robot.n)
        dq, ddq = rng.standard_normal(robot.n), rng.standard_normal(robot.n)
        q = angles_to_configuration(original, theta)
        np.testing.assert_allclose(
            pin.crba(new, d_new, theta), pin.crba(original, d_orig, q), rtol=0, atol=1e-12
        )
        np.testing.assert_allclose(
            pin.rnea(new, d_new, theta, dq, ddq), pin.rnea(original, d_orig, q, dq, ddq),
            rtol=0, atol=1e-12,
        )
        np.testing.assert_allclose(
            pin.computeJointTorqueRegressor(new, d_new, theta, dq, ddq),
            pin.computeJointTorqueRegressor(original, d_orig, q, dq, ddq),
            rtol=0, atol=1e-12,
        )
        # the frames (and so the visual geometry) are where the original puts them
        pin.framesForwardKinematics(new, d_new, theta)
        pin.framesForwardKinematics(original, d_orig, q)
        for k in range(len(original.frames)):
            np.testing.assert_allclose(
                d_new.oMf[k].homogeneous, d_orig.oMf[k].homogeneous, rtol=0, atol=1e-12
            )


def test_a_model_without_continuous_joints_is_returned_as_is(ur5_robot):
    model, names = with_revolute_joints(ur5_robot.model)
    assert model is ur5_robot.model and names == []


def test_locked_continuous_joints_are_not_converted():
    robot = load_robot("tiago_no_hand", lock_joints=["wheel_left_joint", "wheel_right_joint"])
    assert robot.continuous_joints == []
    assert "wheel_left_joint" not in robot.joint_names
    assert np.all(np.isfinite(robot.lower_limits))


def test_reference_configurations_become_angles():
    original = pin.buildModelFromXML(UNALIGNED)
    original.referenceConfigurations["home"] = angles_to_configuration(
        original, np.array([2.5, 0.3, 0.05])
    )
    new, _ = with_revolute_joints(original)
    (entry,) = list(new.referenceConfigurations)
    assert entry.key() == "home"
    np.testing.assert_allclose(entry.data(), [2.5, 0.3, 0.05], rtol=0, atol=1e-15)


# -- joints that stay refused ----------------------------------------------------------------
def _urdf_with(joint_type: str) -> str:
    return f"""<robot name="odd"><link name="base"/>
      <joint name="ball" type="{joint_type}"><parent link="base"/><child link="b"/></joint>
      <link name="b"><inertial><mass value="1"/>
        <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
    </robot>"""


def test_planar_joint_is_refused_naming_it():
    with pytest.raises(RobotLoadError, match=r"\(ball: planar\).*lock them with lock_joints"):
        load_robot(_urdf_with("planar"))


def test_spherical_joint_is_refused_naming_it(monkeypatch):
    """URDF has no spherical joint: build one into a model the loader finishes."""
    from adaptive_rfpt.robots import loader

    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "shoulder")
    model.appendBodyToJoint(joint, pin.Inertia.Random(), pin.SE3.Identity())
    robot = loader.Robot(name="ball", model=model, visual_model=pin.GeometryModel())
    with pytest.raises(RobotLoadError, match=r"neither revolute.*\(shoulder: spherical\)"):
        loader._finish(robot, "ball robot", loader.LoadOptions())


def test_floating_base_keeps_its_message():
    with pytest.raises(RobotLoadError, match="floating base.*only fixed-base"):
        load_robot("solo12")
    with pytest.raises(RobotLoadError, match="<string> has a floating base"):
        load_robot(_urdf_with("floating"))
