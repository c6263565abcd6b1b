"""Robots users bring: locking joints, meshes, limits, xacro and a fixed base.

The robot descriptions are the outside-style ones of ``conftest.OutsideRobots``.
"""

from __future__ import annotations

import sys
import warnings

import numpy as np
import pinocchio as pin
import pytest

from adaptive_rfpt.dynamics import RigidBodyDynamics
from adaptive_rfpt.robots import RobotLoadError, load_robot
from adaptive_rfpt.robots.meshes import (
    STAND_IN_RGBA,
    MissingMeshWarning,
    resolve_mesh,
    with_resolved_meshes,
)
from adaptive_rfpt.robots.urdf_limits import JointLimitWarning


def load_quietly(*args, **kwargs):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot = load_robot(*args, **kwargs)
    return robot, caught


def geometry_kinds(robot) -> dict[str, str]:
    return {str(g.name): type(g.geometry).__name__ for g in robot.visual_model.geometryObjects}


# -- item: the massless last link and a joint and link sharing a name --------------------
def test_a_massless_leaf_is_refused_naming_the_lock_that_fixes_it(outside_robots):
    with pytest.raises(RobotLoadError, match=r"joint 'J5' moves nothing.*lock_joints = \['J5'\]"):
        load_robot(outside_robots.urdf)


def test_locking_a_joint_that_shares_its_name_with_a_link(outside_robots):
    robot, _ = load_quietly(outside_robots.urdf, lock_joints=["J5"],
                            package_path=[outside_robots.workspace])
    assert robot.joint_names == ["J1", "J2"]
    # Every geometry survives the reduction, J5's sphere included, on its own link.
    kinds = geometry_kinds(robot)
    assert set(kinds) == {"base_0", "upper_0", "fore_0", "J5_0"}
    assert kinds["J5_0"] == "Sphere"
    # The sphere sits where the locked joint put the link: 0.4 + 0.3 m along x at q = 0.
    data, gdata = robot.model.createData(), pin.GeometryData(robot.visual_model)
    pin.updateGeometryPlacements(robot.model, data, robot.visual_model, gdata, np.zeros(2))
    k = robot.visual_model.getGeometryId("J5_0")
    np.testing.assert_allclose(gdata.oMg[k].translation, [0.7, 0.0, 0.0], atol=1e-12)


def test_a_description_without_any_inertial_is_one_message_with_the_count():
    links = "".join(f'<link name="l{i}"/>' for i in range(7))
    joints = "".join(
        f'<joint name="joint_{i}" type="revolute"><parent link="l{i - 1}"/><child link="l{i}"/>'
        '<axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>'
        for i in range(1, 7))
    with pytest.raises(RobotLoadError) as info:
        load_robot(f'<robot name="abb">{links}{joints}</robot>')
    message = str(info.value)
    assert message.count("moves nothing") == 1
    assert "6 joints move nothing (joint_1, joint_2, joint_3, joint_4, joint_5, joint_6)" \
        in message


# -- meshes ---------------------------------------------------------------------------------
def test_meshes_resolve_from_the_package_the_urdf_sits_in(outside_robots):
    robot, caught = load_quietly(outside_robots.urdf, lock_joints=["J5"])
    kinds = geometry_kinds(robot)
    assert kinds["upper_0"] == "BVHModelOBBRSS"  # the STL, loaded
    assert kinds["fore_0"] == "Box"  # the stand-in of the missing OBJ
    assert kinds["base_0"] == "Box" and kinds["J5_0"] == "Sphere"  # the URDF's own shapes
    missing = [w for w in caught if issubclass(w.category, MissingMeshWarning)]
    assert len(missing) == 1
    text = str(missing[0].message)
    assert "1 mesh file not found (package://outside_arm/meshes/fore.obj)" in text
    assert "the link fore as a stand-in shape" in text and "--package-path" in text
    assert [(m.link, m.filename) for m in robot.missing_meshes] == [
        ("fore", "package://outside_arm/meshes/fore.obj")]


def test_package_path_finds_the_meshes_of_a_urdf_outside_its_package(outside_robots):
    alone, caught = load_quietly(outside_robots.elsewhere, lock_joints=["J5"])
    assert geometry_kinds(alone)["upper_0"] == "Box"
    assert "2 mesh files not found" in str(
        next(w.message for w in caught if issubclass(w.category, MissingMeshWarning)))
    found, _ = load_quietly(outside_robots.elsewhere, lock_joints=["J5"],
                            package_path=[str(outside_robots.workspace)])
    assert geometry_kinds(found)["upper_0"] == "BVHModelOBBRSS"
    assert found.spec["package_path"] == [str(outside_robots.workspace.resolve())]
    # The spec rebuilds the same robot, meshes included.
    again, _ = load_quietly(found.spec)
    assert geometry_kinds(again) == geometry_kinds(found)


def test_ros_package_path_is_searched_too(outside_robots, monkeypatch):
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(outside_robots.workspace))
    uri = "package://outside_arm/meshes/upper.stl"
    expected = (outside_robots.workspace / "outside_arm/meshes/upper.stl").resolve()
    assert resolve_mesh(uri, outside_robots.root) == expected
    monkeypatch.delenv("ROS_PACKAGE_PATH")
    assert resolve_mesh(uri, outside_robots.root) is None


def test_the_stand_in_is_the_box_of_the_links_inertia(outside_robots):
    text, missing = with_resolved_meshes(outside_robots.elsewhere.read_text(), None)
    assert {m.link for m in missing} == {"upper", "fore"}
    robot, _ = load_quietly(text, lock_joints=["J5"])
    fore = robot.visual_model.geometryObjects[robot.visual_model.getGeometryId("fore_0")]
    # A uniform box with the link's mass 1 kg and moments (0.001, 0.01, 0.01) kg m^2.
    sides = 2.0 * np.array(fore.geometry.halfSide)
    m = 1.0
    moments = m / 12.0 * np.array([sides[1] ** 2 + sides[2] ** 2, sides[0] ** 2 + sides[2] ** 2,
                                   sides[0] ** 2 + sides[1] ** 2])
    np.testing.assert_allclose(np.sort(moments), [0.001, 0.01, 0.01], rtol=1e-5)
    np.testing.assert_allclose(fore.placement.translation, [0.15, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(fore.meshColor, [float(x) for x in STAND_IN_RGBA.split()],
                               atol=1e-6)


def test_the_dynamics_do_not_depend_on_the_meshes(outside_robots):
    found, _ = load_quietly(outside_robots.urdf, lock_joints=["J5"])
    alone, _ = load_quietly(outside_robots.elsewhere, lock_joints=["J5"])
    q = np.array([0.3, -0.7])
    np.testing.assert_allclose(RigidBodyDynamics(found).inertia(q),
                               RigidBodyDynamics(alone).inertia(q), rtol=0, atol=0)


# -- what the URDF says: damping, friction, zero limits --------------------------------------
def test_damping_friction_and_limits_are_read(outside_robots):
    robot, caught = load_quietly(outside_robots.urdf, lock_joints=["J5"])
    np.testing.assert_allclose(robot.joint_damping, [0.5, 0.0], rtol=0, atol=0)
    np.testing.assert_allclose(robot.joint_friction, [0.2, 0.0], rtol=0, atol=0)
    np.testing.assert_allclose(robot.velocity_limits, [2.0, 0.3], rtol=0, atol=0)
    # J5 is locked: its zero limits concern no joint of the run.
    assert not [w for w in caught if issubclass(w.category, JointLimitWarning)]


def test_a_zero_effort_or_velocity_limit_is_reported():
    text = ('<robot name="r"><link name="a"/>' +
            '<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
            '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="0" velocity="0"/></joint>'
            '<link name="b"><inertial><origin xyz="0.2 0 0"/><mass value="1"/>'
            '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>'
            '</link></robot>')
    with pytest.warns(JointLimitWarning, match=r'effort="0" at j \(taken as no effort limit.*'
                                               r'velocity="0" at j'):
        load_robot(text)


# -- xacro -----------------------------------------------------------------------------------
def test_a_xacro_file_is_expanded_with_find_through_its_package(outside_robots):
    pytest.importorskip("xacro")  # the [xacro] extra, in the test extra
    robot = load_robot(outside_robots.xacro)
    assert robot.name == "arm" and robot.joint_names == ["shoulder", "elbow"]
    np.testing.assert_allclose(robot.model.inertias[2].mass, 1.0, rtol=0, atol=0)
    np.testing.assert_allclose(robot.model.inertias[2].lever, [0.1, 0.0, 0.0], atol=1e-12)
    assert robot.spec["kind"] == "urdf_file"
    assert load_robot(robot.spec).joint_names == robot.joint_names


def test_find_of_a_package_that_is_nowhere_names_package_path(outside_robots, tmp_path):
    pytest.importorskip("xacro")
    lonely = tmp_path / "lonely.urdf.xacro"
    lonely.write_text(outside_robots.xacro.read_text())
    with pytest.raises(RobotLoadError, match=r"\$\(find outside_arm\) found no folder.*"
                                             r"--package-path"):
        load_robot(lonely)
    assert load_robot(lonely, package_path=[outside_robots.workspace]).n == 2


def test_without_the_xacro_package_the_message_says_to_install_it(outside_robots,
                                                                  monkeypatch):
    monkeypatch.setitem(sys.modules, "xacro", None)
    with pytest.raises(RobotLoadError, match=r"needs the xacro package \(pip install "
                                             r"'adaptive-rfpt\[xacro\]'"):
        load_robot(outside_robots.xacro)


# -- floating bases ---------------------------------------------------------------------------
@pytest.mark.slow  # example-robot-data's so101 loads its meshes in ~7 s, three times
def test_fix_base_welds_a_floating_base_at_the_root_pose():
    robot = load_robot("so101", fix_base=True)
    assert robot.n == 6 and robot.model.joints[1].shortname() != "JointModelFreeFlyer"
    raised = load_robot("so101", fix_base=True, root_pose=[0.0, 0.0, 1.0])

    def tip(r):
        data = r.model.createData()
        pin.forwardKinematics(r.model, data, r.neutral())
        return np.array(data.oMi[r.n].translation)

    np.testing.assert_allclose(tip(raised) - tip(robot), [0.0, 0.0, 1.0], atol=1e-12)
    assert raised.spec["fix_base"] is True and raised.spec["root_pose"] == [0.0, 0.0, 1.0]
    assert load_robot(raised.spec).n == 6


def test_a_root_pose_is_three_or_six_numbers():
    from adaptive_rfpt.robots.loader import _root_configuration

    with pytest.raises(RobotLoadError, match="root_pose must be"):
        _root_configuration([0.0, 1.0])
    q = _root_configuration([1.0, 2.0, 3.0, 0.0, 0.0, np.pi / 2])
    np.testing.assert_allclose(q, [1, 2, 3, 0, 0, np.sqrt(0.5), np.sqrt(0.5)], atol=1e-12)


def test_a_fixed_joint_and_a_link_sharing_a_name_survive_a_lock(outside_robots):
    """Pinocchio's own reduction fails on such a model ("Several frames match")."""
    text = outside_robots.urdf.read_text().replace(
        "</robot>", '<joint name="flange" type="fixed"><parent link="J5"/>'
        '<child link="flange"/><origin xyz="0.1 0 0"/></joint><link name="flange">'
        '<visual><geometry><sphere radius="0.01"/></geometry></visual></link>'
        '<joint name="tip" type="fixed"><parent link="flange"/><child link="tip"/></joint>'
        '<link name="tip"/></robot>')
    with pytest.raises(ValueError, match="Several frames match"):
        model = pin.buildModelFromXML(text)
        pin.buildReducedModel(model, [model.getJointId("J5")], pin.neutral(model))
    robot, _ = load_quietly(text, lock_joints=["J5"])
    frames = [(str(f.name), f.type) for f in robot.model.frames]
    assert ("flange", pin.FrameType.FIXED_JOINT) in frames
    assert ("flange", pin.FrameType.BODY) in frames
    assert "flange_0" in geometry_kinds(robot)
    data, gdata = robot.model.createData(), pin.GeometryData(robot.visual_model)
    pin.updateGeometryPlacements(robot.model, data, robot.visual_model, gdata, np.zeros(2))
    k = robot.visual_model.getGeometryId("flange_0")
    np.testing.assert_allclose(gdata.oMg[k].translation, [0.8, 0.0, 0.0], atol=1e-12)


def test_the_mujoco_plant_builds_from_a_xacro_file(outside_robots):
    pytest.importorskip("xacro")
    pytest.importorskip("mujoco")
    from adaptive_rfpt.dynamics.mujoco_dynamics import MuJoCoDynamics

    robot = load_robot(outside_robots.xacro)
    q = np.array([0.4, -0.9])
    np.testing.assert_allclose(MuJoCoDynamics(robot).inertia(q),
                               RigidBodyDynamics(robot).inertia(q), rtol=1e-9, atol=1e-12)
