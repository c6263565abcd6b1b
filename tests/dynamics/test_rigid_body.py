"""RigidBodyDynamics: the interface, the regressors and forward dynamics."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from adaptive_rfpt.dynamics import (
    INERTIAL_PARAMETER_NAMES,
    RigidBodyDynamics,
    SingularInertiaError,
)
from adaptive_rfpt.robots import Robot, RobotLoadError, load_robot

N_STATES = 10


def scale_of(dyn, q):
    return max(1.0, np.abs(dyn.inertia(q)).max())


# -- the interface -------------------------------------------------------------------------
def test_inverse_dynamics_is_h_ddq_plus_c_dq_plus_g(any_dyn, draw_state):
    for _ in range(N_STATES):
        q, dq, ddq = draw_state(any_dyn)
        H, C, g = any_dyn.inertia(q), any_dyn.coriolis(q, dq), any_dyn.gravity(q)
        tau = any_dyn.inverse_dynamics(q, dq, ddq)
        atol = 1e-9 * scale_of(any_dyn, q)
        np.testing.assert_allclose(tau, H @ ddq + C @ dq + g, rtol=0, atol=atol)
        np.testing.assert_allclose(any_dyn.nonlinear_effects(q, dq), C @ dq + g, rtol=0, atol=atol)
        np.testing.assert_allclose(
            g, any_dyn.inverse_dynamics(q, 0 * dq, 0 * ddq), rtol=0, atol=atol
        )


def test_inertia_is_symmetric_positive_definite(any_dyn, draw_state):
    for _ in range(N_STATES):
        q, _, _ = draw_state(any_dyn)
        H = any_dyn.inertia(q)
        assert H.shape == (any_dyn.n, any_dyn.n)
        np.testing.assert_allclose(H, H.T, rtol=0, atol=1e-12)
        assert np.linalg.eigvalsh(H).min() > 1e-6


def test_results_are_copies_not_views_of_the_workspace(ur5_dyn, draw_state):
    q1, dq1, ddq1 = draw_state(ur5_dyn)
    q2, dq2, ddq2 = draw_state(ur5_dyn)
    first = [
        ur5_dyn.inertia(q1),
        ur5_dyn.coriolis(q1, dq1),
        ur5_dyn.gravity(q1),
        ur5_dyn.inverse_dynamics(q1, dq1, ddq1),
        ur5_dyn.forward_dynamics(q1, dq1, ddq1),
        ur5_dyn.regressor(q1, dq1, ddq1),
        ur5_dyn.slotine_li_regressor(q1, dq1, dq2, ddq1),
    ]
    saved = [a.copy() for a in first]
    ur5_dyn.inertia(q2)
    ur5_dyn.coriolis(q2, dq2)
    ur5_dyn.gravity(q2)
    ur5_dyn.inverse_dynamics(q2, dq2, ddq2)
    ur5_dyn.forward_dynamics(q2, dq2, ddq2)
    ur5_dyn.regressor(q2, dq2, ddq2)
    ur5_dyn.slotine_li_regressor(q2, dq2, dq1, ddq2)
    for a, b in zip(first, saved, strict=True):
        np.testing.assert_array_equal(a, b)


def test_joint_names_and_gravity(ur5_dyn, ur5_robot, cbh_dyn):
    assert ur5_dyn.joint_names == ur5_robot.joint_names
    assert ur5_dyn.n == 6
    np.testing.assert_array_equal(ur5_dyn.gravity_vector, [0, 0, -9.81])
    np.testing.assert_array_equal(cbh_dyn.gravity_vector, [0, 0, -10.0])


# -- Ḣ − 2C is skew-symmetric ------------------------------------------------------------
def test_hdot_minus_2c_is_skew_symmetric(any_dyn, draw_state):
    eps = 1e-5
    for _ in range(N_STATES):
        q, dq, _ = draw_state(any_dyn)
        # dH/dt along the motion, by central differences of H along dq.
        Hdot = (any_dyn.inertia(q + eps * dq) - any_dyn.inertia(q - eps * dq)) / (2 * eps)
        N = Hdot - 2.0 * any_dyn.coriolis(q, dq)
        np.testing.assert_allclose(N + N.T, 0.0, rtol=0, atol=1e-6 * scale_of(any_dyn, q))
        assert np.abs(Hdot).max() > 1e-3  # the check is not vacuous


def test_coriolis_is_christoffel_consistent(any_dyn, draw_state):
    """C(q, a) b == C(q, b) a: the property the Slotine-Li polarization needs."""
    for _ in range(N_STATES):
        q, a, b = draw_state(any_dyn)
        np.testing.assert_allclose(
            any_dyn.coriolis(q, a) @ b, any_dyn.coriolis(q, b) @ a, rtol=0, atol=1e-9
        )


# -- regressors ------------------------------------------------------------------------------
def test_inertial_parameters_and_names(any_dyn):
    phi = any_dyn.inertial_parameters()
    names = any_dyn.inertial_parameter_names()
    assert phi.shape == (10 * any_dyn.n,)
    assert len(names) == 10 * any_dyn.n
    assert names[:10] == [f"{any_dyn.joint_names[0]}.{p}" for p in INERTIAL_PARAMETER_NAMES]
    assert INERTIAL_PARAMETER_NAMES == (
        "m",
        "mcx",
        "mcy",
        "mcz",
        "Ixx",
        "Ixy",
        "Iyy",
        "Ixz",
        "Iyz",
        "Izz",
    )


def test_cart_beam_hamper_inertial_parameters(cbh_dyn):
    phi = dict(zip(cbh_dyn.inertial_parameter_names(), cbh_dyn.inertial_parameters(), strict=True))
    assert phi["cart.m"] == 30.0
    assert phi["hamper.m"] == 10.0
    np.testing.assert_allclose(phi["hamper.Iyy"], 20.0, rtol=0, atol=1e-12)
    for p in INERTIAL_PARAMETER_NAMES:
        assert phi[f"beam.{p}"] == 0.0  # massless beam
    for p in ("mcx", "mcy", "mcz"):
        assert phi[f"hamper.{p}"] == 0.0  # mass centre on the axle


def test_full_regressor_times_phi_is_rnea(any_dyn, draw_state):
    phi = any_dyn.inertial_parameters()
    for _ in range(N_STATES):
        q, dq, ddq = draw_state(any_dyn)
        R = any_dyn.regressor(q, dq, ddq)
        assert R.shape == (any_dyn.n, 10 * any_dyn.n)
        np.testing.assert_allclose(R @ phi, any_dyn.inverse_dynamics(q, dq, ddq), rtol=0, atol=1e-9)


def test_gravity_and_inertial_regressors_split_the_full_one(any_dyn, draw_state):
    phi = any_dyn.inertial_parameters()
    for _ in range(N_STATES):
        q, dq, ddq = draw_state(any_dyn)
        Ri, Rg = any_dyn.inertial_regressor(q, dq, ddq), any_dyn.gravity_regressor(q)
        np.testing.assert_allclose(Ri + Rg, any_dyn.regressor(q, dq, ddq), rtol=0, atol=1e-9)
        np.testing.assert_allclose(Rg @ phi, any_dyn.gravity(q), rtol=0, atol=1e-9)
        np.testing.assert_allclose(
            Ri @ phi, any_dyn.inverse_dynamics(q, dq, ddq) - any_dyn.gravity(q), rtol=0, atol=1e-9
        )


def test_slotine_li_regressor(arm_dyn, draw_state, rng):
    """Y(q, dq, v, dv) φ = H dv + C(q, dq) v + g, unlike the naive R(q, v, dv) φ."""
    phi = arm_dyn.inertial_parameters()
    worst_naive = 0.0
    for _ in range(N_STATES):
        q, dq, dv = draw_state(arm_dyn)
        v = rng.standard_normal(arm_dyn.n)
        H, g = arm_dyn.inertia(q), arm_dyn.gravity(q)
        expected = H @ dv + arm_dyn.coriolis(q, dq) @ v + g
        Y = arm_dyn.slotine_li_regressor(q, dq, v, dv)
        assert Y.shape == (arm_dyn.n, 10 * arm_dyn.n)
        np.testing.assert_allclose(Y @ phi, expected, rtol=0, atol=1e-9)
        np.testing.assert_allclose(
            arm_dyn.inertial_slotine_li_regressor(q, dq, v, dv) @ phi,
            expected - g,
            rtol=0,
            atol=1e-9,
        )
        naive = arm_dyn.regressor(q, v, dv) @ phi  # gives C(q, v) v, not C(q, dq) v
        worst_naive = max(worst_naive, np.abs(naive - expected).max())
    assert worst_naive > 1e-3


def test_slotine_li_with_v_equal_dq_is_the_regressor(any_dyn, draw_state):
    for _ in range(N_STATES):
        q, dq, ddq = draw_state(any_dyn)
        np.testing.assert_allclose(
            any_dyn.slotine_li_regressor(q, dq, dq, ddq),
            any_dyn.regressor(q, dq, ddq),
            rtol=0,
            atol=1e-9,
        )


# -- forward dynamics ------------------------------------------------------------------------
def test_forward_dynamics_inverts_inverse_dynamics(any_dyn, draw_state):
    for _ in range(N_STATES):
        q, dq, ddq = draw_state(any_dyn)
        tau = any_dyn.inverse_dynamics(q, dq, ddq)
        np.testing.assert_allclose(any_dyn.forward_dynamics(q, dq, tau), ddq, rtol=0, atol=1e-9)
        # and the other way round, from a torque
        tau = np.random.default_rng(1).standard_normal(any_dyn.n)
        ddq = any_dyn.forward_dynamics(q, dq, tau)
        np.testing.assert_allclose(
            any_dyn.inverse_dynamics(q, dq, ddq), tau, rtol=0, atol=1e-9 * scale_of(any_dyn, q)
        )


def test_forward_dynamics_on_a_singular_model(massless_tip_urdf):
    # load_robot refuses this model (its tip joint moves nothing): build it directly.
    with pytest.raises(RobotLoadError, match="joint 'j2' moves nothing"):
        load_robot(massless_tip_urdf)
    model = pin.buildModelFromXML(massless_tip_urdf)
    dyn = RigidBodyDynamics(Robot(name="massless_tip", model=model,
                                  visual_model=pin.GeometryModel()))
    q, dq, tau = np.array([0.3, -0.2]), np.array([0.1, 0.4]), np.array([0.5, 0.2])
    H = dyn.inertia(q)
    np.testing.assert_allclose(H[1], 0.0, rtol=0, atol=0)  # zero row: singular
    assert np.linalg.matrix_rank(H) == 1
    # Pinocchio's ABA itself returns non-finite values here, silently.
    raw = pin.aba(dyn.model, dyn.model.createData(), q, dq, tau)
    assert not np.all(np.isfinite(raw))
    with pytest.raises(SingularInertiaError, match="not finite"):
        dyn.forward_dynamics(q, dq, tau)


def test_forward_dynamics_with_nan_torque(ur5_dyn):
    q = np.zeros(6)
    tau = np.array([0.0, np.nan, 0.0, 0.0, 0.0, 0.0])
    with pytest.raises(SingularInertiaError, match="non-finite input"):
        ur5_dyn.forward_dynamics(q, q, tau)


def test_singular_inertia_error_is_a_floating_point_error():
    assert issubclass(SingularInertiaError, FloatingPointError)
