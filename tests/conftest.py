"""Shared fixtures: robots and dynamics are loaded once per session (loading an
example-robot-data arm takes about half a second)."""

from __future__ import annotations

import contextlib
import io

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


# -- bad input: the command line's contract --------------------------------------------


def _refuses_input(argv: list[str], fragment: str) -> str:
    """Run the command line on bad input and assert its contract: exit 2, one error
    line holding ``fragment``, no traceback, no internal error. Returns stderr."""
    from adaptive_rfpt.cli import main

    err_stream = io.StringIO()
    with contextlib.redirect_stderr(err_stream), contextlib.redirect_stdout(io.StringIO()):
        code = main(argv)
    err = err_stream.getvalue()
    assert code == 2, (argv, code, err)
    assert "Traceback" not in err and "internal error" not in err, err
    assert sum("error:" in line for line in err.splitlines()) == 1, err  # one error line
    assert fragment in err, (fragment, err)
    return err


@pytest.fixture
def refuses_input():
    """``refuses_input(argv, fragment)``: see ``_refuses_input``."""
    return _refuses_input


# -- small URDFs ---------------------------------------------------------------------------


def urdf_inertial(mass="1", ixx="0.01", iyy="0.01", izz="0.01", xyz="0 0 0.2") -> str:
    """An ``<inertial>`` element: ``mass`` [kg] at ``xyz`` [m], a diagonal inertia [kg m²]."""
    return (f'<inertial><origin xyz="{xyz}"/><mass value="{mass}"/>'
            f'<inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/></inertial>')


def _inertial_text(given, default: dict) -> str:
    if given is None:
        return urdf_inertial(**default)
    return urdf_inertial(**given) if isinstance(given, dict) else given


def two_link_urdf(axis="0 1 0", lower="-2", upper_inertial=None, tool_inertial=None) -> str:
    """A revolute joint ``shoulder`` (axis ``axis``, lower limit ``lower``) carrying the
    link ``upper`` and a prismatic joint ``slide`` carrying ``tool``; the links'
    ``<inertial>`` elements (text, or the arguments of :func:`urdf_inertial` as a
    dict) default to 1 kg and 0.5 kg."""
    upper = _inertial_text(upper_inertial, {})
    tool = _inertial_text(tool_inertial, {"mass": "0.5"})
    return f"""<?xml version="1.0"?>
<robot name="two">
  <link name="base"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/><axis xyz="{axis}"/>
    <limit lower="{lower}" upper="2" effort="10" velocity="10"/>
  </joint>
  <link name="upper">{upper}</link>
  <joint name="slide" type="prismatic">
    <parent link="upper"/><child link="tool"/><origin xyz="0 0 0.5"/><axis xyz="1 0 0"/>
    <limit lower="-0.1" upper="0.1" effort="10" velocity="1"/>
  </joint>
  <link name="tool">{tool}</link>
</robot>
"""


#: A one-joint pendulum: 1 kg at 0.5 m below the revolute joint ``swing`` (axis y).
PENDULUM_URDF = """<?xml version="1.0"?>
<robot name="pendulum">
  <link name="base"/>
  <joint name="swing" type="revolute">
    <parent link="base"/><child link="bob"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="10"/>
  </joint>
  <link name="bob">
    <inertial>
      <origin xyz="0 0 0.5"/><mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
</robot>
"""


@pytest.fixture(scope="session")
def pendulum_urdf() -> str:
    """:data:`PENDULUM_URDF`, the URDF text of a one-joint pendulum."""
    return PENDULUM_URDF


@pytest.fixture(scope="session")
def two_links():
    """``two_links(axis=, lower=, upper_inertial=, tool_inertial=)``: the URDF text of
    :func:`two_link_urdf`."""
    return two_link_urdf


@pytest.fixture(scope="session")
def inertial():
    """``inertial(mass=, ixx=, iyy=, izz=, xyz=)``: :func:`urdf_inertial`."""
    return urdf_inertial
