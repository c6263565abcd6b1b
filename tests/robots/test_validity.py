"""Physically invalid URDFs are refused naming the link; dubious ones warn."""

from __future__ import annotations

import warnings

import pytest

from adaptive_rfpt.errors import InputError
from adaptive_rfpt.robots import (
    PhysicallyDubiousWarning,
    RobotLoadError,
    fixed_base_robots,
    load_robot,
)


def test_the_template_is_valid_and_quiet(two_links):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        robot = load_robot(two_links())
    assert robot.joint_names == ["shoulder", "slide"]


# -- invalid: RobotLoadError (an InputError, exit 2) naming the link and the fix -----------------
INVALID = {
    "mass nan": (dict(tool_inertial={"mass": "nan"}), r"mass \[nan\] is not a float.*tool"),
    "mass inf": (dict(upper_inertial={"mass": "inf"}), r"mass \[inf\] is not a float.*upper"),
    "negative mass": (dict(tool_inertial={"mass": "-1"}), r"link 'tool'.*negative mass"),
    "no inertial on the leaf": (
        dict(tool_inertial=""),
        r"joint 'slide' moves nothing: its link has no mass and no inertia.*"
        r"give link 'tool' an <inertial>",
    ),
    "zero-mass zero-inertia subtree": (
        dict(upper_inertial="", tool_inertial={"mass": "0", "ixx": "0", "iyy": "0", "izz": "0"}),
        r"joint 'shoulder' moves nothing: its link and every link after it have no mass",
    ),
    "zero-mass prismatic leaf": (
        dict(tool_inertial={"mass": "0"}),
        r"joint 'slide' moves nothing: it slides links without mass",
    ),
    "zero axis": (dict(axis="0 0 0"), r"joint 'shoulder' has the axis \[0.0, 0.0, 0.0\].*<axis"),
}


@pytest.mark.parametrize("change, pattern", INVALID.values(), ids=list(INVALID))
def test_invalid_urdf_is_a_load_error_naming_the_link(change, pattern, two_links):
    with pytest.raises(RobotLoadError, match=pattern) as info:
        load_robot(two_links(**change))
    assert isinstance(info.value, InputError)
    assert "\n" not in str(info.value)


def test_point_mass_on_the_axis_of_a_last_revolute_joint_is_invalid():
    text = """<robot name="bead"><link name="base"/>
      <joint name="spin" type="revolute"><parent link="base"/><child link="bead"/>
        <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <link name="bead"><inertial><origin xyz="0 0 0.3"/><mass value="1"/>
        <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link></robot>"""
    with pytest.raises(RobotLoadError, match="no inertia about the joint's axis"):
        load_robot(text)
    # off the axis, the same point mass is a valid pendulum bob
    load_robot(text.replace('xyz="0 0 0.3"', 'xyz="0.2 0 0.3"'))


def test_the_massless_beam_of_the_paper_plant_stays_valid(cbh_robot):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_robot("cart_beam_hamper", M=60, m=20, theta=50, L=2.5, g=8)
    assert cbh_robot.model.inertias[2].mass == 0.0


def test_a_zero_mass_link_that_carries_others_is_valid(two_links):
    robot = load_robot(two_links(upper_inertial=""))
    assert robot.model.inertias[1].mass == 0.0


def test_locking_the_joints_of_massless_links_makes_the_robot_valid(two_links):
    with pytest.raises(RobotLoadError, match="joint 'slide' moves nothing"):
        load_robot(two_links(tool_inertial=""))
    assert load_robot(two_links(tool_inertial=""), lock_joints=["slide"]).n == 1


# -- dubious: a warning naming the link -------------------------------------------------------
DUBIOUS = {
    "negative principal moment": (
        dict(upper_inertial={"ixx": "-0.01"}),
        r"link 'upper' \(moved by joint 'shoulder'\) has a negative principal moment",
    ),
    "triangle inequality": (
        dict(tool_inertial={"mass": "0.5", "ixx": "0.05"}),
        r"link 'tool'.*break the triangle inequality",
    ),
    "lower above upper": (
        dict(lower="3"),
        r"joint 'shoulder' has its lower position limit 3 above its upper limit 2",
    ),
}


@pytest.mark.parametrize("change, pattern", DUBIOUS.values(), ids=list(DUBIOUS))
def test_dubious_urdf_loads_with_a_warning_naming_the_link(change, pattern, two_links):
    with pytest.warns(PhysicallyDubiousWarning, match=pattern):
        robot = load_robot(two_links(**change))
    assert robot.n == 2


# -- parser errors: one line ------------------------------------------------------------------
def test_parser_error_is_one_line_with_urdfdoms_reason(two_links):
    text = two_links().replace('<limit lower="-2" upper="2" effort="10" velocity="10"/>', "")
    with pytest.raises(RobotLoadError) as info:
        load_robot(text)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith("malformed URDF <string>: Joint [shoulder] is of type REVOLUTE "
                              "but it does not specify limits")
    assert "at line" not in message and message.endswith("fix the URDF")


@pytest.mark.slow
def test_every_fixed_base_zoo_robot_is_valid_and_quiet():
    """The zoo loads without an error or a warning (bravo7_gripper's massless
    fingers are locked by default)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", PhysicallyDubiousWarning)
        for name in fixed_base_robots():
            assert load_robot(name).n > 0
