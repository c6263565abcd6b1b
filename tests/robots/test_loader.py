"""load_robot: every kind of source, the options, and a clear error for bad input."""

from __future__ import annotations

import dataclasses
import json
import re

import numpy as np
import pinocchio as pin
import pytest

from adaptive_rfpt.dynamics import RigidBodyDynamics
from adaptive_rfpt.robots import (
    BUNDLED,
    DEFAULT_GRAVITY,
    Robot,
    RobotLoadError,
    available_robots,
    bundled_urdf_path,
    cart_beam_hamper_urdf,
    load_robot,
)

#: A URDF whose revolute joint has no <limit>: urdfdom refuses it.
URDF_WITHOUT_LIMITS = """<?xml version="1.0"?>
<robot name="broken">
  <link name="base"/>
  <link name="arm"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
  </joint>
</robot>
"""


def inertia_at(robot, q):
    return RigidBodyDynamics(robot).inertia(q)


def assert_same_dynamics(a: Robot, b: Robot, rng):
    assert a.joint_names == b.joint_names
    np.testing.assert_allclose(a.gravity, b.gravity, rtol=0, atol=0)
    da, db = RigidBodyDynamics(a), RigidBodyDynamics(b)
    q = rng.uniform(-1.0, 1.0, a.n)
    dq, ddq = rng.standard_normal(a.n), rng.standard_normal(a.n)
    np.testing.assert_allclose(db.inertia(q), da.inertia(q), rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        db.inverse_dynamics(q, dq, ddq), da.inverse_dynamics(q, dq, ddq), rtol=0, atol=1e-12
    )


# -- sources ---------------------------------------------------------------------------
def test_available_robots_lists_bundled_first_then_example_robot_data():
    names = available_robots()
    assert names[0] == "cart_beam_hamper"
    assert {"ur5", "panda", "solo12"} <= set(names)
    assert len(names) == len(set(names))


def test_bundled_robot(cbh_robot):
    assert cbh_robot.name == "cart_beam_hamper"
    assert cbh_robot.n == 3
    assert cbh_robot.joint_names == ["cart", "beam", "hamper"]
    assert cbh_robot.model.nq == cbh_robot.model.nv == 3
    assert cbh_robot.visual_model.ngeoms == 5
    assert cbh_robot.neutral().shape == (3,)
    np.testing.assert_allclose(cbh_robot.lower_limits, [-5, -np.pi, -np.pi], rtol=0, atol=1e-13)
    np.testing.assert_allclose(cbh_robot.upper_limits, [5, np.pi, np.pi], rtol=0, atol=1e-13)
    assert cbh_robot.effort_limits.shape == (3,)


def test_path_string_and_name_give_the_same_model(cbh_robot, tmp_path, rng):
    path = bundled_urdf_path("cart_beam_hamper")
    from_path = load_robot(path, gravity=10.0)
    from_str_path = load_robot(str(path), gravity=10.0)
    from_text = load_robot(cart_beam_hamper_urdf(), gravity=10.0)
    assert from_path.name == "cart_beam_hamper"
    for other in (from_path, from_str_path, from_text):
        assert_same_dynamics(cbh_robot, other, rng)
    # A copy in another folder is a plain URDF file.
    copy = tmp_path / "copy.urdf"
    copy.write_text(path.read_text())
    assert load_robot(copy).name == "copy"


def test_urdf_string_with_leading_whitespace(pendulum_urdf):
    robot = load_robot("\n   " + pendulum_urdf)
    assert robot.joint_names == ["swing"]


def test_panda_has_seven_joints_with_fingers_locked(panda_robot):
    assert panda_robot.n == 7
    assert panda_robot.joint_names == [f"panda_joint{i}" for i in range(1, 8)]
    assert panda_robot.spec["lock_joints"] == ["panda_finger_joint1", "panda_finger_joint2"]


def test_lock_joints_on_ur5(ur5_robot):
    robot = load_robot("ur5", lock_joints=["wrist_3_joint"])
    assert robot.n == 5
    assert robot.joint_names == ur5_robot.joint_names[:5]
    assert robot.spec["lock_joints"] == ["wrist_3_joint"]


# -- gravity ---------------------------------------------------------------------------
def test_gravity_defaults(cbh_robot, ur5_robot, pendulum_urdf):
    assert BUNDLED["cart_beam_hamper"][1] == 10.0
    assert DEFAULT_GRAVITY == 9.81
    np.testing.assert_array_equal(cbh_robot.gravity, [0.0, 0.0, -10.0])
    np.testing.assert_array_equal(ur5_robot.gravity, [0.0, 0.0, -9.81])
    # A URDF that is not a bundled name gets the generic default.
    np.testing.assert_array_equal(load_robot(pendulum_urdf).gravity, [0.0, 0.0, -9.81])


def test_gravity_option_overrides(rng, pendulum_urdf):
    np.testing.assert_array_equal(load_robot("cart_beam_hamper", gravity=8).gravity, [0, 0, -8.0])
    np.testing.assert_array_equal(load_robot("ur5", gravity=3.5).gravity, [0, 0, -3.5])
    np.testing.assert_array_equal(load_robot(pendulum_urdf, gravity=0).gravity, [0, 0, 0.0])
    # The plant parameter g sets the gravity; the explicit option wins over it.
    np.testing.assert_array_equal(load_robot("cart_beam_hamper", g=8).gravity, [0, 0, -8.0])
    np.testing.assert_array_equal(
        load_robot("cart_beam_hamper", g=8, gravity=2).gravity, [0, 0, -2.0]
    )


def test_gravity_acts_on_the_torques(pendulum_urdf):
    """The pendulum's gravity torque at 90 degrees is m g l = 1 * g * 0.5."""
    q = np.array([np.pi / 2])
    for g in (9.81, 4.0):
        tau = RigidBodyDynamics(load_robot(pendulum_urdf, gravity=g)).gravity(q)
        np.testing.assert_allclose(np.abs(tau), [0.5 * g], rtol=0, atol=1e-12)


# -- spec round trips ---------------------------------------------------------------------
@pytest.mark.parametrize(
    "make",
    [
        lambda pendulum: load_robot("cart_beam_hamper"),
        lambda pendulum: load_robot("cart_beam_hamper", gravity=7.0),
        lambda pendulum: load_robot("cart_beam_hamper", M=60, m=20, theta=50, L=2.5, g=8),
        lambda pendulum: load_robot(bundled_urdf_path("cart_beam_hamper"), gravity=3.0),
        lambda pendulum: load_robot(pendulum, gravity=4.0),
        lambda pendulum: load_robot("ur5", gravity=5.0),
        lambda pendulum: load_robot("panda"),
    ],
    ids=["bundled", "bundled-gravity", "bundled-parameters", "file", "string", "ur5", "panda"],
)
def test_spec_round_trips(make, rng, pendulum_urdf):
    robot = make(pendulum_urdf)
    spec = json.loads(json.dumps(robot.spec))  # JSON-able
    again = load_robot(spec)
    assert again.spec == robot.spec
    assert_same_dynamics(robot, again, rng)


def test_spec_round_trip_distinguishes_parameters(rng):
    """The round trip of the approximate model is not the true plant (the test can fail)."""
    approx = load_robot("cart_beam_hamper", M=60, m=20, theta=50, L=2.5, g=8)
    true = load_robot(load_robot("cart_beam_hamper").spec)
    q = rng.uniform(-1, 1, 3)
    assert np.abs(inertia_at(approx, q) - inertia_at(true, q)).max() > 1.0


# -- bad input: each with its clear error --------------------------------------------------
def test_unknown_robot_lists_the_valid_names():
    with pytest.raises(RobotLoadError, match="unknown robot 'no_such_robot'") as info:
        load_robot("no_such_robot")
    message = str(info.value)
    assert "cart_beam_hamper" in message
    assert "ur5" in message
    assert "panda" in message


def test_missing_file(tmp_path):
    path = tmp_path / "nope.urdf"
    with pytest.raises(RobotLoadError, match=f"not found: {re.escape(str(path))}"):
        load_robot(path)
    with pytest.raises(RobotLoadError, match="not found"):
        load_robot(str(path))


def test_malformed_urdf_file_names_file_and_parser_message(tmp_path):
    path = tmp_path / "broken.urdf"
    path.write_text(URDF_WITHOUT_LIMITS)
    with pytest.raises(Exception) as direct:  # what Pinocchio itself says
        pin.buildModelFromXML(URDF_WITHOUT_LIMITS)
    with pytest.raises(RobotLoadError, match="malformed URDF") as info:
        load_robot(path)
    message = str(info.value)
    assert str(path) in message
    assert str(direct.value) in message
    # urdfdom's own explanation (written by C++ to stderr) is in the message too.
    assert "does not specify limits" in message


def test_malformed_urdf_string():
    with pytest.raises(RobotLoadError, match="malformed URDF <string>"):
        load_robot("<robot name='x'><link name='a'>")  # not even XML
    with pytest.raises(RobotLoadError, match="does not specify limits"):
        load_robot(URDF_WITHOUT_LIMITS)


@pytest.mark.parametrize("text", ["", "   ", "\n\t"])
def test_empty_source(text):
    with pytest.raises(RobotLoadError, match="empty"):
        load_robot(text)


def test_empty_urdf_string_in_spec():
    with pytest.raises(RobotLoadError, match="URDF <string> is empty"):
        load_robot({"kind": "urdf_string", "source": "  "})


def test_empty_urdf_file(tmp_path):
    path = tmp_path / "empty.urdf"
    path.write_text("")
    with pytest.raises(RobotLoadError, match=f"URDF {re.escape(str(path))} is empty"):
        load_robot(path)


def test_source_of_wrong_type():
    with pytest.raises(RobotLoadError, match="not int"):
        load_robot(42)


def test_floating_base_is_refused():
    with pytest.raises(RobotLoadError, match="floating base.*only fixed-base"):
        load_robot("solo12")


def test_continuous_joint_in_urdf_string_loads_on_its_angle(pendulum_urdf):
    text = pendulum_urdf.replace('type="revolute"', 'type="continuous"')
    robot = load_robot(text)
    assert robot.model.nq == robot.model.nv == 1
    assert robot.continuous_joints == ["swing"]
    assert robot.lower_limits[0] == -np.inf and robot.upper_limits[0] == np.inf
    np.testing.assert_array_equal(robot.effort_limits, [10.0])


def test_urdf_without_moving_joint():
    text = '<robot name="still"><link name="base"/></robot>'
    with pytest.raises(RobotLoadError, match="no moving joint"):
        load_robot(text)


@pytest.mark.parametrize("name", ["M", "m", "theta", "L", "g"])
def test_non_positive_plant_parameter_is_named(name):
    with pytest.raises(RobotLoadError, match=rf"parameter {name}=0\.0 must be a positive"):
        load_robot("cart_beam_hamper", **{name: 0})


def test_unknown_plant_parameter():
    with pytest.raises(RobotLoadError, match="takes the parameters M, m, theta, L, g"):
        load_robot("cart_beam_hamper", mass=3)


def test_plant_parameters_only_for_cart_beam_hamper(pendulum_urdf):
    with pytest.raises(RobotLoadError, match=r"\['L'\] apply only to 'cart_beam_hamper'"):
        load_robot(pendulum_urdf, L=2.0)


def test_unknown_lock_joint_lists_the_joints(pendulum_urdf):
    with pytest.raises(RobotLoadError, match="cannot lock joint 'elbow'") as info:
        load_robot(pendulum_urdf, lock_joints=["elbow"])
    assert "has the joints swing" in str(info.value)


def test_non_finite_gravity():
    with pytest.raises(RobotLoadError, match="gravity must be finite"):
        load_robot("cart_beam_hamper", gravity=float("nan"))


def test_bad_specs():
    with pytest.raises(RobotLoadError, match="needs the keys 'kind' and 'source'"):
        load_robot({"source": "ur5"})
    with pytest.raises(RobotLoadError, match=r"unknown keys \['colour'\]"):
        load_robot({"kind": "bundled", "source": "cart_beam_hamper", "colour": "red"})


def test_robot_load_error_is_a_value_error():
    assert issubclass(RobotLoadError, ValueError)


def test_robot_is_a_dataclass_with_spec(cbh_robot):
    assert dataclasses.is_dataclass(cbh_robot)
    assert cbh_robot.spec == {"kind": "bundled", "source": "cart_beam_hamper", "gravity": 10.0}
