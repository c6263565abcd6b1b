"""Identification end to end on logs of a perturbed plant with friction."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_rfpt.dynamics import RigidBodyDynamics
from adaptive_rfpt.dynamics.mujoco_dynamics import MuJoCoDynamics
from adaptive_rfpt.identification import IdentifySettings, identify
from adaptive_rfpt.identification.outputs import urdf_text
from adaptive_rfpt.identification.synthetic import with_sensor_noise
from adaptive_rfpt.robots import load_robot


@pytest.fixture(scope="module")
def clean_fit(ur5_robot, ur5_clean_log):
    return identify(ur5_clean_log, ur5_robot)


def test_noise_free_log_gives_base_parameters_and_friction(clean_fit, ur5_plant, ur5_robot,
                                                            ur5_friction_values,
                                                            plant_friction):
    truth = clean_fit.space.parameters_of(ur5_plant, ur5_friction_values)
    scale = np.maximum(np.abs(truth), 1e-3 * np.max(np.abs(truth)))
    assert np.max(np.abs(clean_fit.theta - truth) / scale) < 1e-6
    names = clean_fit.space.names
    for joint in ur5_robot.joint_names:
        np.testing.assert_allclose(clean_fit.theta[names.index(f"{joint}.F_v")], plant_friction[0],
                                   rtol=1e-6)
        np.testing.assert_allclose(clean_fit.theta[names.index(f"{joint}.F_c")], plant_friction[1],
                                   rtol=1e-6)
    assert clean_fit.poorly_identified() == []


def test_physical_fit_keeps_every_link_physical(clean_fit):
    fit = clean_fit.physical
    assert fit is not None and np.all(fit.min_eigenvalues > 0.0)
    friction = fit.theta_parent[-2 * clean_fit.robot.n:]
    assert np.all(friction >= 0.0)
    # The plant is physical: the constrained fit loses nothing on the held-out part.
    torque = np.sqrt(np.mean(clean_fit.held_tau ** 2, axis=0))
    assert np.all(clean_fit.physical_held_rms <= 1e-5 * torque)


def test_identified_urdf_loads_in_pinocchio_and_mujoco(clean_fit, ur5_plant, plant_friction,
                                                        tmp_path):
    path = tmp_path / "identified.urdf"
    path.write_text(urdf_text(clean_fit))
    robot = load_robot(str(path))
    np.testing.assert_allclose(robot.model.damping, plant_friction[0], rtol=1e-6)
    np.testing.assert_allclose(robot.model.friction, plant_friction[1], rtol=1e-6)
    pinocchio = RigidBodyDynamics(robot)
    mujoco = MuJoCoDynamics(robot)
    rng = np.random.default_rng(0)
    for _ in range(5):
        q, dq, ddq = rng.standard_normal((3, robot.n))
        expected = ur5_plant.inverse_dynamics(q, dq, ddq)
        scale = np.linalg.norm(expected)
        np.testing.assert_allclose(pinocchio.inverse_dynamics(q, dq, ddq), expected,
                                   rtol=0, atol=1e-6 * scale)
        np.testing.assert_allclose(mujoco.inverse_dynamics(q, dq, ddq), expected,
                                   rtol=0, atol=1e-6 * scale)


def test_noisy_log_without_accelerations(ur5_robot, ur5_clean_log, ur5_plant,
                                        ur5_friction_values):
    noisy = with_sensor_noise(ur5_clean_log, seed=0)
    fit = identify(noisy, ur5_robot)
    assert fit.states.derived == ("dq", "ddq")
    truth = fit.space.parameters_of(ur5_plant, ur5_friction_values)
    names = fit.space.names
    friction = [k for k, name in enumerate(names) if name.endswith((".F_v", ".F_c"))]
    np.testing.assert_allclose(fit.theta[friction], truth[friction], rtol=0.1)
    # The reported standard deviations are of the size of the actual errors.
    z = np.abs(fit.theta - truth) / fit.wls.std
    assert np.median(z) < 3.0
    assert np.all(z[friction] < 5.0)
    # The physically consistent fit predicts held-out torques as well as least squares.
    assert np.linalg.norm(fit.physical_held_raw_rms) <= 1.1 * np.linalg.norm(fit.held_raw_rms)


def test_log_that_moves_one_joint_only_is_poorly_identified(ur5_robot, ur5_one_joint_log):
    fit = identify(ur5_one_joint_log, ur5_robot, IdentifySettings(physical=False))
    poorly = dict(fit.poorly_identified())
    assert "wrist_3_joint.F_c" in poorly and "shoulder_pan_joint.F_v" not in poorly
