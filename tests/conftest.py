"""Shared fixtures: robots and dynamics are loaded once per session (loading an
example-robot-data arm takes about half a second)."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_rfpt.dynamics import CartBeamHamperDynamics, RigidBodyDynamics
from adaptive_rfpt.robots import load_robot


@pytest.fixture(scope="session")
def cbh_robot():
    """The bundled cart-beam-hamper (true plant of the paper, g = 10)."""
    return load_robot("cart_beam_hamper")


@pytest.fixture(scope="session")
def cbh_dyn(cbh_robot):
    """Pinocchio dynamics of the bundled cart-beam-hamper URDF."""
    return RigidBodyDynamics(cbh_robot)


@pytest.fixture(scope="session")
def cbh_closed_form():
    """The closed-form paper model (docs/method.md §2) with the true values."""
    return CartBeamHamperDynamics()


@pytest.fixture(scope="session")
def ur5_robot():
    return load_robot("ur5")


@pytest.fixture(scope="session")
def ur5_dyn(ur5_robot):
    return RigidBodyDynamics(ur5_robot)


@pytest.fixture(scope="session")
def panda_robot():
    return load_robot("panda")


@pytest.fixture(scope="session")
def panda_dyn(panda_robot):
    return RigidBodyDynamics(panda_robot)


@pytest.fixture(params=["ur5", "panda"])
def arm_dyn(request):
    """Each of the two example-robot-data arms in turn."""
    return request.getfixturevalue(f"{request.param}_dyn")


@pytest.fixture(params=["ur5", "panda", "cart_beam_hamper"])
def any_dyn(request):
    """The two arms and the cart-beam-hamper URDF in turn."""
    name = "cbh" if request.param == "cart_beam_hamper" else request.param
    return request.getfixturevalue(f"{name}_dyn")


@pytest.fixture
def rng():
    """A seeded generator, fresh for every test."""
    return np.random.default_rng(20240611)


@pytest.fixture
def draw_state(rng):
    """``draw_state(dyn)`` -> (q, dq, ddq): q uniform in [-π, π] (narrowed to the
    position limits where they are tighter), dq and ddq standard normal."""

    def draw(dyn):
        n = dyn.n
        lower, upper = np.full(n, -np.pi), np.full(n, np.pi)
        robot = getattr(dyn, "robot", None)
        if robot is not None:
            lower = np.maximum(lower, np.nan_to_num(robot.lower_limits, nan=-np.pi))
            upper = np.minimum(upper, np.nan_to_num(robot.upper_limits, nan=np.pi))
        return rng.uniform(lower, upper), rng.standard_normal(n), rng.standard_normal(n)

    return draw


def _child_pids(pid: int) -> set[int]:
    """The processes whose parent is ``pid`` and that are still running (Linux /proc)."""
    from pathlib import Path

    out = set()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            out.add(int(entry.name))
    return out


@pytest.fixture
def child_pids():
    """``child_pids(pid)``: the running child processes of ``pid`` (needs /proc)."""
    return _child_pids


def _user_loop(plant, controller, trajectory, *, cycles, dt, q0=None, dq0=None,
               use_applied=True):
    """A user's own loop around the controller's per-cycle API (explicit Euler, the
    plant's effort limits applied by hand). Returns the estimates the torques
    used and the torques the plant got, each one row per cycle."""
    from adaptive_rfpt.simulation import explicit_euler

    qN, dqN, _ = trajectory(0.0)
    q = np.array(qN if q0 is None else q0, dtype=float)
    dq = np.array(dqN if dq0 is None else dq0, dtype=float)
    z = plant.initial_state()
    limit = plant.torque_limit
    controller.reset(dt)
    thetas, taus = [], []
    for k in range(cycles):
        t = k * dt
        out = controller.step(q, dq, *trajectory(t))
        tau = out.tau if limit is None else np.minimum(np.maximum(out.tau, -limit), limit)
        ddq, _, dz = plant.acceleration(t, q, dq, z, tau)
        controller.update(ddq, tau if use_applied else None)
        thetas.append(out.theta)
        taus.append(tau)
        q, dq, z = explicit_euler(plant, t, dt, q, dq, z, tau, ddq, dz)
    return np.array(thetas), np.array(taus)


@pytest.fixture
def user_loop():
    """``user_loop(plant, controller, trajectory, cycles=, dt=, ...)``: see ``_user_loop``."""
    return _user_loop
