"""The one-cycle API: ClosedLoop.step/run, simulate on top of it, and the controller's
own per-cycle API giving the same numbers bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_rfpt.controllers import (
    CONTROLLERS,
    InertiaSafeguard,
    LyapunovTuning,
    RFPTDeformation,
    RobotController,
    make_controller,
)
from adaptive_rfpt.disturbances import LuGreFriction, ViscousCoulombFriction
from adaptive_rfpt.dynamics import RigidBodyDynamics, make_parameter_space, paper_space
from adaptive_rfpt.robots import load_robot
from adaptive_rfpt.scenarios import PAPER_GAINS, get_scenario
from adaptive_rfpt.simulation import (
    ARRAYS,
    JOINT_ARRAYS,
    ClosedLoop,
    Plant,
    get_integrator,
    simulate,
)
from adaptive_rfpt.trajectories import SumOfSines

DT = 1e-4
AMPS = [[0.3, 0.1], [0.2, 0.1], [0.3, 0.05], [0.2, 0.1], [0.3, 0.1], [0.2, 0.1]]
FREQS = [[0.7, 2.3], [1.1, 3.1], [0.5, 1.7], [0.9, 2.9], [1.3, 0.4], [0.6, 1.9]]
OFFSETS = [0.0, -1.0, 1.2, -0.5, 0.8, 0.0]


def _gains(name):
    import inspect

    accepted = inspect.signature(CONTROLLERS[name]).parameters
    return {k: v for k, v in PAPER_GAINS.items() if k in accepted}


@pytest.fixture
def paper():
    return get_scenario("paper-lugre-rfpt").replace(duration=0.02).build()


def test_step_returns_the_rows_simulate_logs(paper):
    result = paper.run()
    loop = ClosedLoop(paper.plant, paper.controller, paper.trajectory, dt=DT)
    loop.reset(paper.q0, paper.dq0)
    outs = [loop.step() for _ in range(50)]
    assert loop.cycle == 50 and loop.t == pytest.approx(50 * DT)
    for name in JOINT_ARRAYS:
        np.testing.assert_array_equal(np.array([getattr(o, name) for o in outs]),
                                      getattr(result, name)[:50], err_msg=name)
    np.testing.assert_array_equal([o.theta for o in outs], result.theta_hat[:50])
    np.testing.assert_array_equal([o.t for o in outs], result.t[:50])


def test_run_continues_where_step_stopped(paper):
    result = paper.run()
    loop = ClosedLoop(paper.plant, paper.controller, paper.trajectory, dt=DT)
    loop.reset(paper.q0, paper.dq0)
    for _ in range(30):
        loop.step()
    from adaptive_rfpt.simulation import CycleLog

    log = CycleLog(170, 1, 3, 5, chunk=64)
    loop.run(170, log)
    assert log.rows == 170 and loop.cycle == 200
    np.testing.assert_array_equal(log.joint["q"], result.q[30:])
    np.testing.assert_array_equal(log.theta_hat, result.theta_hat[30:])


def test_misuse_gets_a_clear_error(paper):
    loop = ClosedLoop(paper.plant, paper.controller, paper.trajectory, dt=DT)
    with pytest.raises(RuntimeError, match="reset"):
        loop.step()
    loop.reset()
    loop.step()
    c = paper.controller
    c.step(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3))
    with pytest.raises(RuntimeError, match="stepped outside the loop"):
        loop.step()
    with pytest.raises(RuntimeError, match="before update"):
        c.step(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3))
    c.update(np.zeros(3))
    with pytest.raises(RuntimeError, match="needs a step"):
        c.update(np.zeros(3))
    fresh = make_controller("modified-slotine-li", c.space, c.theta0)
    with pytest.raises(RuntimeError, match="reset"):
        fresh.step(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3))
    with pytest.raises(TypeError, match="RobotController"):
        ClosedLoop(paper.plant, object(), paper.trajectory, dt=DT)
    with pytest.raises(ValueError, match="integrator"):
        ClosedLoop(paper.plant, c, paper.trajectory, dt=DT, integrator="leapfrog")


def _arm(dyn, name, *, safeguard=False, space_name="base", **options):
    physical = name.startswith("natural") or space_name == "log-cholesky"
    space = make_parameter_space("log-cholesky" if physical else space_name, dyn)
    controller = make_controller(name, space, space.true_parameters() * 1.1, **_gains(name))
    if safeguard and controller.tuning is not None and not physical:
        controller.safeguard = InertiaSafeguard(relative=0.1, every=3)
    friction = (ViscousCoulombFriction([1], viscous=2.0, coulomb=1.0),
                LuGreFriction([2], sigma0=1e3, sigma1=30.0, Fc=1.0, Fs=1.5, vs=0.1))
    plant = Plant(dyn, friction=friction, torque_limit=[150, 150, 150, 28, 28, 28])
    return plant, controller, SumOfSines(AMPS, FREQS, offsets=OFFSETS)


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_simulate_equals_the_controllers_own_per_cycle_api(name, ur5_dyn, user_loop):
    """Every controller on the ur5 (base space, friction, effort limits, a safeguard
    checking every 3rd step): simulate == a user's loop around step/update."""
    plant, controller, traj = _arm(ur5_dyn, name, safeguard=True)
    result = simulate(plant, controller, traj, duration=0.01)
    thetas, taus = user_loop(plant, controller, traj, cycles=100, dt=DT)
    np.testing.assert_array_equal(taus, result.tau)
    np.testing.assert_array_equal(thetas, result.theta_hat)
    if controller.safeguard is not None:
        assert controller.safeguard.checks == 33


@pytest.mark.parametrize("name", ["modified-slotine-li-rfpt", "slotine-li",
                                  "natural-slotine-li-rfpt", "composite-slotine-li-rfpt"])
def test_physical_coordinates_equal_the_per_cycle_api(name, ur5_dyn, user_loop):
    """The log-Cholesky coordinates (Gram-Schmidt, Lyapunov, composite) and the natural
    step in the compiled cycle: simulate == a user's loop around step/update."""
    plant, controller, traj = _arm(ur5_dyn, name, space_name="log-cholesky")
    result = simulate(plant, controller, traj, duration=0.01)
    thetas, taus = user_loop(plant, controller, traj, cycles=100, dt=DT)
    np.testing.assert_array_equal(taus, result.tau)
    np.testing.assert_array_equal(thetas, result.theta_hat)
    assert np.ptp(result.theta_hat, axis=0).max() > 0.0  # the estimate moved


def test_other_settings_equal_the_per_cycle_api(cbh_dyn, user_loop):
    """Full gain matrices, Lyapunov tuning with the RFPT (its own regressor), computed
    torque with a tuning law, a Python trajectory and an external force."""
    space = paper_space(cbh_dyn)
    theta0 = np.array([50.0, 175.0, 50.0, 80.0, 400.0])
    Lambda = np.array([[10.0, 1.0, 0.0], [1.0, 8.0, 0.5], [0.0, 0.5, 6.0]])
    K_D = np.array([[100.0, 5.0, 0.0], [5.0, 80.0, 0.0], [0.0, 0.0, 90.0]])
    sines = get_scenario("paper-nominal").build().trajectory
    controllers = [
        RobotController(space, theta0, Lambda=Lambda, K_D=K_D, rfpt=RFPTDeformation(),
                        tuning=LyapunovTuning(np.linspace(1.0, 3.0, 5))),
        RobotController(space, theta0, structure="computed-torque",
                        tuning=LyapunovTuning(2.0), rfpt=RFPTDeformation(fallback="reset")),
    ]
    plant = Plant(cbh_dyn, external_force=lambda t: np.array([np.sin(t), 0.0, 1.0]))
    for controller in controllers:
        for traj in (sines, lambda t: sines(t)):  # compiled and Python references
            result = simulate(plant, controller, traj, duration=0.01)
            thetas, taus = user_loop(plant, controller, traj, cycles=100, dt=DT)
            np.testing.assert_array_equal(taus, result.tau)
            np.testing.assert_array_equal(thetas, result.theta_hat)


@pytest.mark.parametrize("integrator", ["semi-implicit-euler", "rk4"])
def test_integrators_equal_their_public_functions(paper, integrator):
    result = simulate(paper.plant, paper.controller, paper.trajectory, duration=0.005,
                      integrator=integrator, q0=paper.q0, dq0=paper.dq0)
    step = get_integrator(integrator)
    c, plant, traj = paper.controller, paper.plant, paper.trajectory
    c.reset(DT)
    q, dq, z = np.array(paper.q0, float), np.array(paper.dq0, float), plant.initial_state()
    for k in range(50):
        t = k * DT
        np.testing.assert_array_equal(q, result.q[k])
        out = c.step(q, dq, *traj(t))
        ddq, _, dz = plant.acceleration(t, q, dq, z, out.tau)
        c.update(ddq)
        q, dq, z = step(plant, t, DT, q, dq, z, out.tau, ddq, dz)


def test_compiled_rk4_equals_the_public_function_with_an_external_force(paper):
    """The loop's RK4 stages (friction, the external force at each stage's time) are the
    public rk4's, bit for bit."""
    plant = Plant(paper.plant.dynamics, friction=paper.plant.friction,
                  external_force=lambda t: np.array([50.0 * np.sin(300.0 * t), 0.0, -20.0]))
    c, traj = paper.controller, paper.trajectory
    result = simulate(plant, c, traj, duration=0.005, integrator="rk4", q0=paper.q0,
                      dq0=paper.dq0)
    step = get_integrator("rk4")
    c.reset(DT)
    q, dq, z = np.array(paper.q0, float), np.array(paper.dq0, float), plant.initial_state()
    for k in range(50):
        t = k * DT
        np.testing.assert_array_equal(q, result.q[k])
        np.testing.assert_array_equal(dq, result.dq[k])
        out = c.step(q, dq, *traj(t))
        ddq, force, dz = plant.acceleration(t, q, dq, z, out.tau)
        np.testing.assert_array_equal(force, result.friction[k])
        c.update(ddq)
        q, dq, z = step(plant, t, DT, q, dq, z, out.tau, ddq, dz)
    assert np.any(z != 0.0)  # the friction states moved


def _one_joint_robots(pendulum_urdf):
    cart = load_robot("cart_beam_hamper", lock_joints=["beam", "hamper"])
    return {"cart": cart, "pendulum": load_robot(pendulum_urdf)}


@pytest.mark.parametrize("space_name", ["full", "base", "log-cholesky"])
@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_every_controller_runs_a_one_joint_robot(name, space_name, pendulum_urdf):
    for key, robot in _one_joint_robots(pendulum_urdf).items():
        dyn = RigidBodyDynamics(robot)
        space = make_parameter_space(space_name, dyn)
        theta = space.true_parameters()
        if name.startswith("natural") and space_name != "log-cholesky":
            with pytest.raises(ValueError, match="log-cholesky"):
                make_controller(name, space, theta, **_gains(name))
            continue
        controller = make_controller(name, space, theta * 1.2, **_gains(name))
        traj = SumOfSines([[0.2, 0.05]], [[1.0, 3.0]])
        result = simulate(Plant(dyn), controller, traj, duration=0.5, log_every=10)
        assert result.status == "completed" and result.q.shape == (500, 1), (key, name)
        # a 20 % model error: the errors stay small
        assert np.max(result.max_abs_error(0.2)) < 5e-3, (key, name, result.max_abs_error())
        assert np.all(np.isfinite(result.theta_hat))


def test_simulate_metadata_says_compiled_and_keeps_its_keys(paper):
    result = paper.run()
    meta = result.metadata
    from adaptive_rfpt.kernels import NUMBA_ENABLED

    assert meta["compiled"] is NUMBA_ENABLED and "fast" not in meta
    for key in ("dt", "duration", "integrator", "log_every", "controller", "version",
                "initial_state", "theta_true", "rfpt_monitor", "rfpt_warnings",
                "wall_time", "real_time_factor"):
        assert key in meta, key
    # the old keyword is accepted and changes nothing
    again = simulate(paper.plant, paper.controller, paper.trajectory, duration=0.02,
                     q0=paper.q0, dq0=paper.dq0, fast=False, theta_true=paper.theta_true)
    for key in ARRAYS:
        np.testing.assert_array_equal(getattr(again, key), getattr(result, key), err_msg=key)
