"""Adaptive control of the example-robot-data arms and of a user URDF.

The two long ur5 runs go to two worker processes.
"""

from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from adaptive_rfpt.controllers import CONTROLLERS, make_controller
from adaptive_rfpt.controllers.safeguard import InertiaSafeguard
from adaptive_rfpt.dynamics import make_parameter_space
from adaptive_rfpt.robots import STANDARD_ARMS
from adaptive_rfpt.scenarios import ARM_GAINS, DEFAULT_SAFEGUARD, Scenario, get_scenario
from adaptive_rfpt.simulation import simulate

#: key -> (built-in scenario, overrides)
RUNS = {
    "ur5-rfpt": ("ur5", {"duration": 10.0}),
    "ur5-no-rfpt": ("ur5", {"duration": 3.0, "controller": "modified-slotine-li"}),
}


def _run(key):
    name, overrides = RUNS[key]
    return key, get_scenario(name).run(log_every=10, **overrides)


@pytest.fixture(scope="module")
def ur5_runs():
    with ProcessPoolExecutor(max_workers=2) as pool:
        return dict(pool.map(_run, RUNS))


def test_ur5_tracks_precisely_with_a_wrong_model(ur5_runs):
    r = ur5_runs["ur5-rfpt"]
    assert r.status == "completed"
    assert r.metadata["scenario"]["model"] == {"mass_scale": 1.5}
    assert r.metadata["scenario"]["parameter_space"] == "base"
    assert np.max(r.max_abs_error(1.0)) < 2e-3


def test_ur5_learns_its_base_parameters(ur5_runs):
    r = ur5_runs["ur5-rfpt"]
    perr = r.parameter_error()
    np.testing.assert_allclose(perr[0], 0.5, rtol=1e-6)  # the 1.5x model
    assert perr[-1] <= 0.7 * perr[0], (perr[0], perr[-1])


def test_ur5_rfpt_beats_the_plain_modified_slotine_li(ur5_runs):
    with_rfpt = np.max(ur5_runs["ur5-rfpt"].max_abs_error(1.0, 3.0))
    without = np.max(ur5_runs["ur5-no-rfpt"].max_abs_error(1.0, 3.0))
    assert without > 3.0 * with_rfpt, (without, with_rfpt)


def test_panda_with_locked_fingers_runs_without_divergence():
    r = get_scenario("panda").run(duration=2.0)
    assert r.status == "completed" and r.n == 7
    assert np.max(r.max_abs_error(0.5)) < 2e-3
    assert r.metadata["safeguard"]["failures"] == 0


#: The arms of the every-controller test: the standard arms and one whose
#: joints are continuous (loaded as revolute joints on their angle).
EVERY_CONTROLLER_ARMS = (*STANDARD_ARMS, "double_pendulum_continuous")


@pytest.fixture(scope="module", params=EVERY_CONTROLLER_ARMS)
def arm_build(request):
    return Scenario(
        name=request.param, robot={"name": request.param}, model={"mass_scale": 1.5},
        gains=dict(ARM_GAINS), trajectory={"type": "excitation"}, duration=0.05,
        parameter_space="base",
    ).build()


@pytest.mark.parametrize("controller", list(CONTROLLERS))
def test_every_controller_runs_on_every_arm(arm_build, controller):
    from adaptive_rfpt.scenarios import controller_gains

    gains = {**ARM_GAINS, "K_D": arm_build.controller.K_D}
    space, theta0 = arm_build.controller.space, arm_build.controller.theta0
    physical = controller.startswith("natural")  # its space, no safeguard (method.md §16)
    if physical:
        space = make_parameter_space("log-cholesky", space.dynamics)
        theta0 = space.true_parameters()
    c = make_controller(controller, space, theta0, **controller_gains(controller, gains))
    if c.tuning is not None and not physical:
        c.safeguard = InertiaSafeguard(**DEFAULT_SAFEGUARD)
    # Θ in the controller's own space (the base space's Θ has another length)
    theta_true = space.parameters_of(arm_build.plant.dynamics) if physical else \
        arm_build.theta_true
    r = simulate(arm_build.plant, c, arm_build.trajectory, duration=0.05, log_every=10,
                 theta_true=theta_true)
    assert r.status == "completed"
    assert r.parameter_error().shape == (len(r.t),)
    assert np.all(np.isfinite(r.theta_hat))
    assert np.max(np.abs(r.e)) < 0.05


def test_talos_arm_tracks_with_its_armature_columns():
    """talos_arm's rotors (armature 0.1 kg m² on six joints) are in the default base
    space: with a 1.5x model it tracks (before: 400 rad off, saturated)."""
    built = Scenario(name="talos", robot={"name": "talos_arm"}, model={"mass_scale": 1.5},
                     gains=dict(ARM_GAINS), trajectory={"type": "excitation"}, duration=1.0,
                     log_every=10).build()
    assert [kind for _, kind, _ in built.controller.space.joint_columns] == ["armature"] * 6
    r = built.run()
    assert r.status == "completed"
    assert np.max(r.max_abs_error(0.1)) < 1e-3
    assert not any(r.metadata["saturation"]["saturated_cycles"])


def test_a_user_urdf_path_gets_the_base_space(tmp_path):
    from adaptive_rfpt.dynamics.mujoco_dynamics import _example_robot_data_urdf

    path = tmp_path / "my_arm.urdf"
    path.write_text(open(_example_robot_data_urdf("ur5")).read())
    scenario = Scenario(
        name="user", robot={"name": str(path)}, model={"perturbation": {
            "mass_scale": 1.2, "sigma": 0.1, "com_sigma": 0.005, "seed": 2}},
        gains=dict(ARM_GAINS), trajectory={"type": "excitation"}, duration=0.1, log_every=10,
    )
    assert scenario.parameter_space == "base"
    built = scenario.build()
    assert built.robot.spec["kind"] == "urdf_file"
    r = built.run()
    assert r.status == "completed"
    np.testing.assert_allclose(r.theta_true, built.theta_true)
    assert len(r.theta_true) == built.controller.space.dim
    assert np.max(np.abs(r.e)) < 5e-3


def test_ur5_lugre_builtin_feels_friction():
    r = get_scenario("ur5-lugre").run(duration=0.5)
    assert r.status == "completed"
    elbow = r.joint("elbow_joint")
    assert np.max(np.abs(r.friction[:, elbow])) > 1.0
    assert np.max(r.max_abs_error(0.2)) < 5e-3


def test_a_continuous_joint_robot_tracks_and_replays(tmp_path):
    """double_pendulum_continuous: a run on the joint angles, and its replay puts
    every link where Pinocchio's original (cos θ, sin θ) model puts it."""
    import base64
    import contextlib
    import io
    import re

    import example_robot_data
    import pinocchio as pin
    import umsgpack

    from adaptive_rfpt.robots.continuous_joints import angles_to_configuration
    from adaptive_rfpt.visualization import write_replay_html
    from adaptive_rfpt.visualization.frames import frame_indices

    built = Scenario(
        name="dpc", robot={"name": "double_pendulum_continuous"}, model={"mass_scale": 1.5},
        gains=dict(ARM_GAINS), trajectory={"type": "excitation"}, duration=0.5, log_every=10,
    ).build()
    assert built.robot.continuous_joints == ["joint1", "joint2"]
    r = built.run()
    assert r.status == "completed"
    assert np.max(r.max_abs_error(0.1)) < 1e-3
    page = write_replay_html(r, tmp_path / "dpc.html", robot=built.robot, fps=30.0)
    block = re.search(r"var commands = \[(.*?)\];", page.read_text(), re.S).group(1)
    commands = [umsgpack.unpackb(base64.b64decode(b)) for b in re.findall(r'"([A-Za-z0-9+/=]+)"',
                                                                         block)]
    (anim,) = [c for c in commands if c["type"] == "set_animation"]
    tracks = {(clip["path"], track["name"]): track["keys"]
              for clip in anim["animations"] for track in clip["clip"]["tracks"]}
    with contextlib.redirect_stdout(io.StringIO()):
        original = example_robot_data.load("double_pendulum_continuous")
    data, geometry = original.model.createData(), pin.GeometryData(original.visual_model)
    frames = frame_indices(r.t, 30.0)
    checked = 0
    for k, row in enumerate(frames):
        q = angles_to_configuration(original.model, r.q[row])
        pin.updateGeometryPlacements(original.model, data, original.visual_model, geometry, q)
        for g, obj in enumerate(original.visual_model.geometryObjects):
            keys = tracks.get((f"/meshcat/robot/visuals/{obj.name}", ".position"))
            if keys is None:  # a link that never moves
                continue
            np.testing.assert_allclose(keys[k]["value"], geometry.oMg[g].translation, atol=1e-9)
            x, y, z, w = tracks[(f"/meshcat/robot/visuals/{obj.name}", ".quaternion")][k]["value"]
            rotation = pin.Quaternion(w, x, y, z).toRotationMatrix()
            np.testing.assert_allclose(rotation, geometry.oMg[g].rotation, atol=1e-9)
            checked += 1
    assert checked >= 2 * len(frames)
