"""The MuJoCo plant equals the Pinocchio plant (an independent implementation)."""

import numpy as np
import pytest

mujoco = pytest.importorskip(
    "mujoco", reason="the optional MuJoCo plant needs mujoco (pip install adaptive_rfpt[mujoco])"
)

from adaptive_rfpt.dynamics import RigidBodyDynamics  # noqa: E402
from adaptive_rfpt.dynamics.mujoco_dynamics import (  # noqa: E402
    MASSLESS_INERTIA,
    MASSLESS_MASS,
    MuJoCoDynamics,
    mujoco_urdf,
    robot_urdf_text,
)
from adaptive_rfpt.robots import STANDARD_ARMS, load_robot  # noqa: E402
from adaptive_rfpt.scenarios import get_scenario  # noqa: E402

TOL = 1e-9


def _states(robot, count, seed=5):
    rng = np.random.default_rng(seed)
    n = robot.n
    for _ in range(count):
        yield (rng.uniform(-2.0, 2.0, n), rng.standard_normal(n), rng.standard_normal(n),
               5.0 * rng.standard_normal(n))


@pytest.fixture(scope="module")
def engines(request):
    cache = {}

    def get(name):
        if name not in cache:
            robot = load_robot(name)
            cache[name] = (robot, RigidBodyDynamics(robot), MuJoCoDynamics(robot))
        return cache[name]

    return get


@pytest.mark.parametrize("name", ["cart_beam_hamper", "ur5"])
def test_mass_matrix_and_bias_forces_equal_pinocchio(engines, name):
    robot, pin_dyn, mj_dyn = engines(name)
    assert mj_dyn.joint_names == pin_dyn.joint_names
    np.testing.assert_allclose(mj_dyn.gravity_vector, pin_dyn.gravity_vector)
    for q, dq, ddq, tau in _states(robot, 25):
        np.testing.assert_allclose(mj_dyn.inertia(q), pin_dyn.inertia(q), rtol=0, atol=TOL)
        np.testing.assert_allclose(
            mj_dyn.nonlinear_effects(q, dq), pin_dyn.nonlinear_effects(q, dq), rtol=0, atol=TOL
        )
        np.testing.assert_allclose(mj_dyn.gravity(q), pin_dyn.gravity(q), rtol=0, atol=TOL)
        np.testing.assert_allclose(mj_dyn.coriolis(q, dq), pin_dyn.coriolis(q, dq), atol=TOL)
        np.testing.assert_allclose(
            mj_dyn.inverse_dynamics(q, dq, ddq), pin_dyn.inverse_dynamics(q, dq, ddq), atol=TOL
        )
        np.testing.assert_allclose(
            mj_dyn.forward_dynamics(q, dq, tau), pin_dyn.forward_dynamics(q, dq, tau),
            rtol=1e-9, atol=TOL,
        )


def test_massless_beam_gets_the_smallest_inertia_mujoco_accepts(engines):
    """The beam carries exactly MASSLESS_MASS at its pivot and MASSLESS_INERTIA:
    H changes by diag(m, I_yy, 0) in model order, C dq + g not at all."""
    robot, pin_dyn, mj_dyn = engines("cart_beam_hamper")
    m = mj_dyn.mj_model
    beam = m.body("beam_link").id
    assert m.body_mass[beam] == MASSLESS_MASS
    np.testing.assert_array_equal(m.body_inertia[beam], [MASSLESS_INERTIA] * 3)
    q = np.array([0.3, 0.7, -0.4])
    dH = mj_dyn.inertia(q) - pin_dyn.inertia(q)
    np.testing.assert_allclose(dH, np.diag([MASSLESS_MASS, MASSLESS_INERTIA, 0.0]), atol=2e-13)
    # a truly massless beam is refused by MuJoCo
    text = robot_urdf_text(robot)
    with pytest.raises(ValueError, match="mjMINVAL"):
        mujoco.MjModel.from_xml_string(mujoco_urdf(text, massless_links=False))


@pytest.mark.parametrize("name", [a for a in STANDARD_ARMS if a != "ur5"])
def test_every_standard_arm_matches(engines, name):
    robot, pin_dyn, mj_dyn = engines(name)
    for q, dq, _, tau in _states(robot, 5, seed=9):
        np.testing.assert_allclose(mj_dyn.inertia(q), pin_dyn.inertia(q), rtol=0, atol=TOL)
        np.testing.assert_allclose(
            mj_dyn.nonlinear_effects(q, dq), pin_dyn.nonlinear_effects(q, dq), rtol=0, atol=TOL
        )
        ddq = pin_dyn.forward_dynamics(q, dq, tau)
        np.testing.assert_allclose(mj_dyn.forward_dynamics(q, dq, tau), ddq, rtol=1e-7,
                                   atol=1e-7 * np.abs(ddq).max())


def test_paper_scenario_on_mujoco_matches_pinocchio():
    base = get_scenario("paper-nominal-rfpt").replace(duration=2.0, log_every=10)
    ref = base.run()
    built = base.replace(plant_engine="mujoco").build()
    assert isinstance(built.plant.dynamics, MuJoCoDynamics)
    assert isinstance(built.controller.space.dynamics, RigidBodyDynamics)
    mj = built.run()
    assert mj.status == "completed"
    np.testing.assert_allclose(mj.theta_true, ref.theta_true, rtol=1e-10)
    scale = np.abs(ref.e).max()
    diff = np.abs(mj.e - ref.e).max()
    # The plants' accelerations differ by ~1e-14 relative; integrated over
    # 2 s that stays below the resolution of q (measured: 0 at 2 s).
    assert diff < 1e-6 * scale + 1e-12, (diff, scale)
    np.testing.assert_allclose(mj.theta_hat, ref.theta_hat, rtol=1e-8, atol=1e-8)


def test_rotor_armature_is_the_models_on_both_engines(engines):
    """talos_arm's rotors (docs/method.md §15): both engines report the armature they
    add to H, so joint columns with armature="auto" are the same over either."""
    from adaptive_rfpt.dynamics import make_parameter_space

    robot, pin_dyn, mj_dyn = engines("talos_arm")
    np.testing.assert_array_equal(pin_dyn.rotor_armature, np.asarray(robot.model.armature))
    np.testing.assert_array_equal(mj_dyn.rotor_armature, pin_dyn.rotor_armature)
    assert np.count_nonzero(mj_dyn.rotor_armature) == 6
    q = np.zeros(robot.n)
    no_rotors = RigidBodyDynamics(robot).inertia(q) - np.diag(pin_dyn.rotor_armature)
    np.testing.assert_allclose(mj_dyn.inertia(q) - no_rotors, np.diag(mj_dyn.rotor_armature),
                               atol=TOL)
    names = make_parameter_space("full", pin_dyn).names
    assert sum(name.endswith(".I_a") for name in names) == 6
