"""The controllers of docs/method.md §6 against the dynamics they stand on."""

import numpy as np
import pytest

from adaptive_rfpt.controllers import (
    CONTROLLERS,
    GainError,
    computed_torque,
    fixed_model_rfpt,
    make_controller,
    modified_slotine_li,
    modified_slotine_li_rfpt,
    slotine_li,
)
from adaptive_rfpt.dynamics import BaseSpace, FullSpace, make_parameter_space, paper_space


@pytest.fixture
def state(rng):
    return [rng.standard_normal(3) for _ in range(5)]


def test_slotine_li_torque_with_true_model(cbh_dyn, state):
    """Q = H dv + C(q, dq) v + g + K_D S when Θ^ = Θ."""
    space = paper_space(cbh_dyn)
    ctrl = modified_slotine_li(space, space.true_parameters(), Lambda=3.0, K_D=7.0)
    ctrl.reset(1e-3)
    q, dq, qN, dqN, ddqN = state
    out = ctrl.step(q, dq, qN, dqN, ddqN)
    s = out.signals
    expected = (
        cbh_dyn.inertia(q) @ s.dv + cbh_dyn.coriolis(q, dq) @ s.v + cbh_dyn.gravity(q) + 7.0 * s.S
    )
    np.testing.assert_allclose(out.tau, expected, rtol=1e-10, atol=1e-9)
    np.testing.assert_array_equal(out.a, s.dv)


def test_computed_torque_and_rfpt_torque(cbh_dyn, state):
    """Q = H^ a + C^ dq + g^ with a = ddq_des (computed torque) or r (RFPT)."""
    space = paper_space(cbh_dyn)
    q, dq, qN, dqN, ddqN = state
    for ctrl in (
        computed_torque(space, space.true_parameters()),
        fixed_model_rfpt(space, space.true_parameters()),
    ):
        ctrl.reset(1e-3)
        out = ctrl.step(q, dq, qN, dqN, ddqN)
        np.testing.assert_allclose(
            out.tau, cbh_dyn.inverse_dynamics(q, dq, out.a), rtol=1e-10, atol=1e-9
        )
        np.testing.assert_array_equal(out.a, out.signals.ddq_des)  # r_0 = ddq_des_0


def test_geometric_tuning_learns_exactly_with_exact_response(cbh_dyn, state):
    """With the true response and no unmodelled force, b = Z (Θ − Θ^): the step
    moves Θ^ towards Θ along the rows of Z (error never grows)."""
    space = paper_space(cbh_dyn)
    theta = space.true_parameters()
    ctrl = modified_slotine_li(space, theta * 1.5, alpha=1.0)
    dt = 1e-2
    ctrl.reset(dt)
    q, dq, qN, dqN, ddqN = state
    out = ctrl.step(q, dq, qN, dqN, ddqN)
    ddq = cbh_dyn.forward_dynamics(q, dq, out.tau)
    ctrl.update(ddq)
    Z = space.regressor(q, dq, ddq)
    before, after = Z @ (theta * 1.5 - theta), Z @ (ctrl.theta - theta)
    # each cycle removes the fraction dt·α of the error seen through Z
    np.testing.assert_allclose(after, (1 - dt) * before, rtol=1e-6, atol=1e-8)


def test_xi_integrates_error(cbh_dyn, state):
    space = paper_space(cbh_dyn)
    ctrl = modified_slotine_li_rfpt(space, space.true_parameters())
    ctrl.reset(0.01)
    q, dq, qN, dqN, ddqN = state
    out = ctrl.step(q, dq, qN, dqN, ddqN)
    ctrl.update(np.zeros(3))
    np.testing.assert_allclose(ctrl.metric.xi, 0.01 * out.signals.e)
    assert ctrl.rfpt.realized is not None


def test_update_needs_step(cbh_dyn):
    space = paper_space(cbh_dyn)
    ctrl = modified_slotine_li(space, 1.5 * space.true_parameters())
    with pytest.raises(RuntimeError, match="reset"):
        ctrl.step(*[np.zeros(3)] * 5)
    ctrl.reset(1e-3)
    with pytest.raises(RuntimeError, match="step"):
        ctrl.update(np.zeros(3))
    theta = ctrl.theta.copy()
    ctrl.step(*[np.ones(3)] * 5)
    with pytest.raises(RuntimeError, match="before update"):  # a lost tuning step otherwise
        ctrl.step(*[np.ones(3)] * 5)
    ctrl.update(np.zeros(3))
    assert not np.array_equal(ctrl.theta, theta)  # the one step was tuned


def test_only_compiled_tuning_laws(cbh_dyn):
    from adaptive_rfpt.controllers import RobotController, TuningLaw

    class MyLaw(TuningLaw):
        def step(self, theta, *, Y, S, Z, tau):
            return np.zeros_like(theta)

    space = paper_space(cbh_dyn)
    ctrl = RobotController(space, space.true_parameters(), tuning=MyLaw())
    with pytest.raises(TypeError, match="GeometricTuning, a LyapunovTuning, a NaturalTuning or a "
                                        "CompositeTuning"):
        ctrl.reset(1e-3)


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_every_controller_on_any_space_and_robot(name, ur5_dyn, rng):
    """Each controller gives a finite torque on ur5 with the base space (the natural
    law: the log-cholesky space, the only one it runs in)."""
    if name.startswith("natural"):
        space = make_parameter_space("log-cholesky", ur5_dyn)
    else:
        space = BaseSpace(FullSpace(ur5_dyn), samples=60)
    ctrl = make_controller(name, space, space.true_parameters())
    ctrl.reset(1e-3)
    out = ctrl.step(*[rng.standard_normal(6) for _ in range(5)])
    assert out.tau.shape == (6,) and np.all(np.isfinite(out.tau))
    ctrl.update(rng.standard_normal(6))
    assert np.all(np.isfinite(ctrl.theta))


@pytest.mark.parametrize(
    "factory, gains, match",
    [
        (modified_slotine_li, {"Lambda": -1.0}, "Lambda"),
        (modified_slotine_li, {"alpha": -1.0}, "alpha"),
        (modified_slotine_li, {"K_D": np.diag([1.0, -1.0, 1.0])}, "K_D"),
        (
            modified_slotine_li,
            {"K_D": np.array([[1.0, 2.0, 0], [2.0, 1.0, 0], [0, 0, 1.0]])},
            "K_D",
        ),
        (modified_slotine_li_rfpt, {"A_c": 0.0}, "A_c"),
        (fixed_model_rfpt, {"A_c": -1.0}, "A_c"),
        (slotine_li, {"Gamma": 0.0}, "Gamma"),
    ],
)
def test_invalid_gains(cbh_dyn, factory, gains, match):
    space = paper_space(cbh_dyn)
    with pytest.raises(GainError, match=match):
        factory(space, space.true_parameters(), **gains)


def test_wrong_theta_length_and_unknown_controller(cbh_dyn):
    space = paper_space(cbh_dyn)
    with pytest.raises(ValueError, match="theta0 has 4 entries but the parameter space has 5"):
        modified_slotine_li(space, np.ones(4))
    with pytest.raises(ValueError, match="unknown controller 'pid'.*modified-slotine-li-rfpt"):
        make_controller("pid", space, np.ones(5))
    with pytest.raises(ValueError, match="takes the gains"):
        make_controller("computed-torque", space, np.ones(5), K_D=3.0)
