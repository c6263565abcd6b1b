"""identified.urdf: inertials per moving link, fixed links merged, locked joints fixed."""

from __future__ import annotations

import numpy as np

from adaptive_rfpt.dynamics import RigidBodyDynamics
from adaptive_rfpt.dynamics.mujoco_dynamics import locked_joint_names, robot_urdf_text
from adaptive_rfpt.identification.urdf_writer import identified_urdf, link_inertial
from adaptive_rfpt.robots import load_robot


def test_the_robots_own_parameters_give_the_same_dynamics(panda_robot, panda_dyn, tmp_path):
    phi = panda_dyn.inertial_parameters()
    text = identified_urdf(robot_urdf_text(panda_robot), panda_robot.joint_names, phi,
                           friction={"panda_joint1": (0.5, 0.25)},
                           locked_joints=locked_joint_names(panda_robot))
    path = tmp_path / "panda.urdf"
    path.write_text(text)
    robot = load_robot(str(path))  # the fingers are fixed joints now, nothing to lock
    assert robot.joint_names == panda_robot.joint_names
    np.testing.assert_allclose(RigidBodyDynamics(robot).inertial_parameters(), phi,
                               rtol=1e-12, atol=1e-14)
    assert robot.model.damping[0] == 0.5 and robot.model.friction[0] == 0.25


def test_link_inertial_is_about_the_centre_of_mass():
    m, c = 2.0, np.array([0.1, -0.2, 0.3])
    inertia_c = np.diag([0.01, 0.02, 0.025])
    about_origin = inertia_c + m * (c @ c * np.eye(3) - np.outer(c, c))
    phi = np.array([m, *(m * c), about_origin[0, 0], about_origin[0, 1], about_origin[1, 1],
                    about_origin[0, 2], about_origin[1, 2], about_origin[2, 2]])
    mass, centre, inertia = link_inertial(phi)
    assert mass == m
    np.testing.assert_allclose(centre, c, rtol=1e-14)
    np.testing.assert_allclose(inertia, inertia_c, rtol=0, atol=1e-15)
