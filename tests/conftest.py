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


def _load_benchmark(name: str):
    """The script ``benchmarks/<name>.py`` as a module."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "benchmarks" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"{name}_benchmark", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def load_benchmark():
    """``load_benchmark(name)``: the script ``benchmarks/<name>.py`` as a module."""
    return _load_benchmark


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


def urdf_joint(name: str, kind: str, parent: str, child: str, *, axis="0 1 0", origin=None,
               lower="-3", upper="3", effort="10", velocity="10") -> str:
    """A ``<joint>`` element of ``kind`` (revolute, prismatic) from ``parent`` to ``child``."""
    at = "" if origin is None else f'<origin xyz="{origin}"/>'
    return (f'  <joint name="{name}" type="{kind}">\n'
            f'    <parent link="{parent}"/><child link="{child}"/>{at}<axis xyz="{axis}"/>\n'
            f'    <limit lower="{lower}" upper="{upper}" effort="{effort}" '
            f'velocity="{velocity}"/>\n  </joint>\n')


def urdf_robot(name: str, links: dict[str, str], joints: list[str]) -> str:
    """URDF text of the robot ``name``: ``links`` (name -> its ``<inertial>`` text, empty
    for none), then the ``joints`` (:func:`urdf_joint`)."""
    body = "".join(f'  <link name="{link}">{inertial}</link>\n' for link, inertial in links.items())
    return f'<?xml version="1.0"?>\n<robot name="{name}">\n{body}{"".join(joints)}</robot>\n'


def two_link_urdf(axis="0 1 0", lower="-2", upper_inertial=None, tool_inertial=None) -> str:
    """A revolute joint ``shoulder`` (axis ``axis``, lower limit ``lower``) carrying the
    link ``upper`` and a prismatic joint ``slide`` carrying ``tool``; the links'
    ``<inertial>`` elements (text, or the arguments of :func:`urdf_inertial` as a
    dict) default to 1 kg and 0.5 kg."""
    links = {"base": "", "upper": _inertial_text(upper_inertial, {}),
             "tool": _inertial_text(tool_inertial, {"mass": "0.5"})}
    return urdf_robot("two", links, [
        urdf_joint("shoulder", "revolute", "base", "upper", axis=axis, lower=lower, upper="2"),
        urdf_joint("slide", "prismatic", "upper", "tool", axis="1 0 0", origin="0 0 0.5",
                   lower="-0.1", upper="0.1", velocity="1"),
    ])


#: A one-joint pendulum: 1 kg at 0.5 m below the revolute joint ``swing`` (axis y).
PENDULUM_URDF = urdf_robot("pendulum", {"base": "", "bob": urdf_inertial(xyz="0 0 0.5")},
                           [urdf_joint("swing", "revolute", "base", "bob")])
#: Two revolute joints, the last one's link massless: the inertia matrix is singular.
MASSLESS_TIP_URDF = urdf_robot(
    "massless_tip",
    {"base": "", "l1": urdf_inertial(ixx="0.1", iyy="0.1", izz="0.1", xyz="0 0 0.5"),
     "l2": urdf_inertial(mass="0", ixx="0", iyy="0", izz="0", xyz="0 0 0")},
    [urdf_joint("j1", "revolute", "base", "l1"),
     urdf_joint("j2", "revolute", "l1", "l2", origin="0 0 1")])


@pytest.fixture(scope="session")
def pendulum_urdf() -> str:
    """:data:`PENDULUM_URDF`, the URDF text of a one-joint pendulum."""
    return PENDULUM_URDF


@pytest.fixture(scope="session")
def massless_tip_urdf() -> str:
    """:data:`MASSLESS_TIP_URDF`: a two-joint chain whose inertia matrix is singular."""
    return MASSLESS_TIP_URDF


@pytest.fixture(scope="session")
def two_links():
    """``two_links(axis=, lower=, upper_inertial=, tool_inertial=)``: the URDF text of
    :func:`two_link_urdf`."""
    return two_link_urdf


@pytest.fixture(scope="session")
def inertial():
    """``inertial(mass=, ixx=, iyy=, izz=, xyz=)``: :func:`urdf_inertial`."""
    return urdf_inertial


# -- robots users bring: small outside-style robot descriptions ---------------------------
def _inertial(mass: float, x: float, ixx: float, iyy: float, izz: float) -> str:
    return (f'<inertial><origin xyz="{x} 0 0"/><mass value="{mass}"/><inertia ixx="{ixx}" '
            f'ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/></inertial>')


def _revolute(name: str, parent: str, child: str, axis: str = "0 0 1", x: float = 0.0,
              limit: str = 'effort="20" velocity="2"', extra: str = "") -> str:
    return (f'<joint name="{name}" type="revolute"><parent link="{parent}"/>'
            f'<child link="{child}"/><origin xyz="{x} 0 0"/><axis xyz="{axis}"/>'
            f'<limit lower="-3" upper="3" {limit}/>{extra}</joint>')


#: A two-link arm in the style of outside robot descriptions: joint damping and friction
#: on the shoulder, a last link "J5" without <inertial> that shares its joint's name,
#: limits written as zero on that joint, meshes named by package:// URIs (upper.stl
#: ships with the package, fore.obj does not) and a box on the base.
OUTSIDE_ARM = (
    '<?xml version="1.0"?>\n<robot name="outside_arm">'
    '<link name="base"><visual><geometry><box size="0.1 0.1 0.05"/></geometry></visual></link>'
    + _revolute("J1", "base", "upper", extra='<dynamics damping="0.5" friction="0.2"/>')
    + '<link name="upper">' + _inertial(2.0, 0.2, 0.002, 0.03, 0.03)
    + '<visual><geometry><mesh filename="package://outside_arm/meshes/upper.stl"/></geometry>'
      '</visual></link>'
    + _revolute("J2", "upper", "fore", axis="0 1 0", x=0.4, limit='effort="10" velocity="0.3"')
    + '<link name="fore">' + _inertial(1.0, 0.15, 0.001, 0.01, 0.01)
    + '<visual><geometry><mesh filename="package://outside_arm/meshes/fore.obj"/></geometry>'
      '</visual></link>'
    + _revolute("J5", "fore", "J5", axis="1 0 0", x=0.3, limit='effort="0" velocity="0"')
    + '<link name="J5"><visual><geometry><sphere radius="0.02"/></geometry></visual></link>'
    + '</robot>\n'
)

#: An ASCII STL of one triangle [m].
TRIANGLE_STL = """solid triangle
facet normal 0 0 1
outer loop
vertex 0 0 0
vertex 0.3 0 0
vertex 0 0.05 0
endloop
endfacet
endsolid triangle
"""


class OutsideRobots:
    """Paths of the outside-style robots written into one folder ``root``:
    ``workspace/outside_arm/{urdf/outside_arm.urdf, meshes/upper.stl}`` (a package
    laid out as ROS does), ``elsewhere.urdf`` (the same URDF outside its package)
    and ``workspace/outside_arm/urdf/arm.urdf.xacro`` (a xacro file that includes a
    macro file through ``$(find outside_arm)``)."""

    def __init__(self, root):
        from pathlib import Path

        self.root = Path(root)
        self.workspace = self.root / "workspace"
        package = self.workspace / "outside_arm"
        (package / "urdf").mkdir(parents=True)
        (package / "meshes").mkdir()
        (package / "meshes" / "upper.stl").write_text(TRIANGLE_STL)
        self.urdf = package / "urdf" / "outside_arm.urdf"
        self.urdf.write_text(OUTSIDE_ARM)
        self.elsewhere = self.root / "elsewhere.urdf"
        self.elsewhere.write_text(OUTSIDE_ARM)
        (package / "urdf" / "parts.xacro").write_text(
            '<?xml version="1.0"?>\n<robot xmlns:xacro="http://www.ros.org/wiki/xacro">'
            '<xacro:macro name="rod" params="name mass length">'
            '<link name="${name}"><inertial><origin xyz="${length/2} 0 0"/>'
            '<mass value="${mass}"/><inertia ixx="${mass*1e-3}" ixy="0" ixz="0" '
            'iyy="${mass*length**2/12}" iyz="0" izz="${mass*length**2/12}"/></inertial>'
            '</link></xacro:macro></robot>\n')
        self.xacro = package / "urdf" / "arm.urdf.xacro"
        self.xacro.write_text(
            '<?xml version="1.0"?>\n<robot name="xacro_arm" '
            'xmlns:xacro="http://www.ros.org/wiki/xacro">'
            '<xacro:include filename="$(find outside_arm)/urdf/parts.xacro"/>'
            '<xacro:property name="L" value="0.4"/><link name="base"/>'
            '<xacro:rod name="upper" mass="2" length="${L}"/>'
            '<xacro:rod name="fore" mass="1" length="${L/2}"/>'
            + _revolute("shoulder", "base", "upper")
            + _revolute("elbow", "upper", "fore", axis="0 1 0", x="${L}")
            + '</robot>\n')


@pytest.fixture
def outside_robots(tmp_path):
    """:class:`OutsideRobots` written into a fresh folder."""
    return OutsideRobots(tmp_path)


# -- identification: a perturbed plant with friction following a Fourier motion --------


def fourier_motion(robot, harmonics: int = 5, base: float = 0.1, seed: int = 1,
                   scale: float = 0.25):
    """A seeded 5-harmonic Fourier motion (base ``base`` Hz) around the middle of the
    limits (``q_i = c_i + Σ_l A_il sin(2π l base t + φ_il)``)."""
    from adaptive_rfpt.trajectories import SumOfSines

    n = robot.n
    rng = np.random.default_rng(seed)
    order = np.arange(1, harmonics + 1)
    amplitudes = rng.uniform(0.2, 1.0, (n, harmonics)) * scale / np.sqrt(order)
    phases = rng.uniform(0.0, 2.0 * np.pi, (n, harmonics))
    frequencies = np.tile(2.0 * np.pi * base * order, (n, 1))
    lower = np.maximum(robot.lower_limits, -np.pi)
    upper = np.minimum(robot.upper_limits, np.pi)
    return SumOfSines(amplitudes, frequencies, phases, 0.5 * (lower + upper))


@pytest.fixture(scope="session")
def plant_friction():
    """Viscous and Coulomb friction of every joint of the logged plants [N m s/rad, N m]."""
    return (1.5, 0.8)


@pytest.fixture(scope="session")
def ur5_friction_values(ur5_robot, plant_friction):
    """That friction as the parameter spaces name it (``<joint>.F_v``, ``<joint>.F_c``)."""
    return ({f"{j}.F_v": plant_friction[0] for j in ur5_robot.joint_names}
            | {f"{j}.F_c": plant_friction[1] for j in ur5_robot.joint_names})


@pytest.fixture(scope="session")
def ur5_plant(ur5_robot):
    """ur5 with seeded random inertia errors (the plant a log comes from)."""
    from adaptive_rfpt.robots.perturbation import perturbed

    return RigidBodyDynamics(perturbed(ur5_robot, sigma=0.2, com_sigma=0.01, seed=3))


@pytest.fixture(scope="session")
def ur5_clean_log(ur5_robot, ur5_plant, plant_friction):
    """8 s at 500 Hz of the perturbed ur5 with friction following a Fourier motion
    exactly (its inverse dynamics), with exact dq and ddq."""
    from adaptive_rfpt.identification.synthetic import inverse_dynamics_log

    return inverse_dynamics_log(ur5_plant, fourier_motion(ur5_robot), 8.0, 500.0,
                                friction={j: plant_friction for j in ur5_robot.joint_names})


@pytest.fixture(scope="session")
def ur5_one_joint_log(ur5_robot, ur5_plant, plant_friction):
    """Like ``ur5_clean_log`` with every joint but the first at rest: a log that
    cannot identify most parameters."""
    from adaptive_rfpt.identification.synthetic import inverse_dynamics_log
    from adaptive_rfpt.trajectories import SumOfSines

    motion = fourier_motion(ur5_robot)
    amplitudes = motion.amplitudes.copy()
    amplitudes[1:] = 0.0
    still = SumOfSines(amplitudes, motion.frequencies, motion.phases, motion.offsets)
    return inverse_dynamics_log(ur5_plant, still, 8.0, 500.0,
                                friction={j: plant_friction for j in ur5_robot.joint_names})
