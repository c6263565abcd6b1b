"""MuJoCo implementation of the dynamics interface: an independent plant.

The robot's own URDF is compiled by MuJoCo's URDF parser (not converted from
the Pinocchio model), so a run on this plant checks the whole chain — URDF
parsing, inertia handling and the dynamics algorithms — against a second
implementation. Requires the optional dependency ``mujoco``
(``pip install adaptive_rfpt[mujoco]``).

How the URDF is prepared for MuJoCo (:func:`mujoco_urdf`):

- ``<visual>`` and ``<collision>`` elements are removed (no meshes to find,
  no contacts), and a ``<mujoco><compiler inertiafromgeom="false"
  discardvisual="true" balanceinertia="false" fusestatic="true"/></mujoco>``
  element makes MuJoCo take every body's inertia from its ``<inertial>``.
- Joints locked in the :class:`~adaptive_rfpt.robots.Robot` (the panda's
  fingers) become ``fixed``; Pinocchio locks them at the neutral position,
  which is 0 for revolute and prismatic joints, i.e. the fixed joint's origin.
- Position limits are dropped (they would be disabled anyway).
- A moving link without mass (the cart-beam-hamper's beam) gets the smallest
  inertia MuJoCo compiles: mass :data:`MASSLESS_MASS` = 2 mjMINVAL
  (MuJoCo demands more than mjMINVAL = 1e-15 for moving bodies) and
  principal moments :data:`MASSLESS_INERTIA` = 1e-14 kg m² (the smallest the
  URDF parser's ``fullinertia`` eigenvalue check accepts), at the link's
  ``<inertial>`` origin. For the cart-beam-hamper that origin is the beam's
  pivot, so H gains exactly ``diag(2e-15, 1e-14, 0)`` (model order: cart,
  beam, hamper) and ``C dq + g`` does not change.

Settings of the compiled model: gravity from the Robot; contacts, joint
limits and every other constraint disabled (``mjDSBL_CONSTRAINT``), joint
damping, friction loss and stiffness zeroed and springs/dampers disabled
(Pinocchio's forward dynamics ignores them too); armature set to the
Pinocchio model's ``armature`` (zero except for robots whose loader sets
rotor parameters, e.g. talos_arm) so both engines model the same plant.

Quantities: ``H`` from ``mj_fullM`` after ``mj_fwdPosition``; ``C dq + g``
= ``qfrc_bias``; ``g`` = ``qfrc_bias`` at ``dq = 0``; the Christoffel
``C(q, dq)`` by polarization of the quadratic velocity term
``N(x) = qfrc_bias(q, x) − g(q)``: ``C(q, dq) e_j = ½[N(dq + e_j) − N(dq) −
N(e_j)]``; inverse dynamics by ``mj_inverse``; forward dynamics by
``mj_forward`` with the torque as ``qfrc_applied``. Arrays are in the
Pinocchio model's joint order (matched by joint name).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..robots import CartBeamHamperParameters, Robot, bundled_urdf_path, cart_beam_hamper_urdf
from .interface import Dynamics, SingularInertiaError

try:  # the optional dependency
    import mujoco
except ImportError:  # pragma: no cover - exercised only without mujoco
    mujoco = None

#: Mass [kg] given to a moving link without mass (MuJoCo needs > mjMINVAL = 1e-15).
MASSLESS_MASS = 2e-15
#: Principal moments [kg m²] given to a moving link without rotational inertia.
MASSLESS_INERTIA = 1e-14


class MuJoCoUnavailableError(ImportError):
    """The optional dependency ``mujoco`` is not installed."""


def _require_mujoco():
    if mujoco is None:
        raise MuJoCoUnavailableError(
            "the MuJoCo plant needs the optional dependency mujoco: "
            "pip install 'adaptive_rfpt[mujoco]' (or pip install mujoco)"
        )
    return mujoco


def robot_urdf_text(robot: Robot) -> str:
    """The URDF text the robot was loaded from (from its :attr:`Robot.spec`)."""
    spec = robot.spec or {}
    if "perturbation" in spec:
        raise ValueError(
            "a perturbed robot has no URDF of its own; the MuJoCo plant is built from the "
            "plant's URDF (load the robot with load_robot)"
        )
    kind, source = spec.get("kind"), spec.get("source")
    if spec.get("root_pose") is not None:
        raise ValueError("the MuJoCo plant welds a floating base at the origin: leave "
                         "robot.root_pose out with plant_engine = 'mujoco'")
    if kind == "urdf_file" and str(source).lower().endswith(".xacro"):
        from ..robots.loader import expand_xacro

        return expand_xacro(Path(source), spec.get("package_path") or ())
    if kind == "bundled":
        if spec.get("parameters"):
            return cart_beam_hamper_urdf(CartBeamHamperParameters(**spec["parameters"]))
        return bundled_urdf_path(source).read_text(encoding="utf-8")
    if kind == "urdf_file":
        return Path(source).read_text(encoding="utf-8")
    if kind == "urdf_string":
        return str(source)
    if kind == "example_robot_data":
        return Path(_example_robot_data_urdf(source)).read_text(encoding="utf-8")
    raise ValueError(f"cannot find the URDF of robot {robot.name!r} (spec {spec!r})")


def _example_robot_data_urdf(name: str) -> str:
    from example_robot_data.robots_loader import ROBOTS
    from example_robot_data.utils import getModelPath

    loader = ROBOTS[name]
    relative = os.path.join(loader.path, loader.urdf_subpath, loader.urdf_filename)
    return os.path.join(getModelPath(relative), relative)


def mujoco_urdf(text: str, *, locked_joints=(), massless_links: bool = True) -> str:
    """The URDF ``text`` prepared for MuJoCo (see the module documentation)."""
    root = ET.fromstring(text)
    locked = set(locked_joints)
    for joint in root.iter("joint"):
        if joint.get("name") in locked:
            joint.set("type", "fixed")
            for tag in ("limit", "axis", "dynamics", "mimic", "safety_controller"):
                for child in joint.findall(tag):
                    joint.remove(child)
        # Limits are off anyway; equal bounds (URDF for "no limit") only make
        # MuJoCo print a warning.
        for limit in joint.findall("limit"):
            for key in ("lower", "upper"):
                limit.attrib.pop(key, None)
    moving_children = {
        joint.find("child").get("link")
        for joint in root.iter("joint")
        if joint.get("type") != "fixed" and joint.find("child") is not None
    }
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for child in link.findall(tag):
                link.remove(child)
        if massless_links and link.get("name") in moving_children:
            _give_minimal_inertia(link)
    for old in root.findall("mujoco"):
        root.remove(old)
    extension = ET.SubElement(root, "mujoco")
    ET.SubElement(
        extension,
        "compiler",
        {
            "inertiafromgeom": "false",
            "discardvisual": "true",
            "balanceinertia": "false",
            "fusestatic": "true",
            "angle": "radian",
        },
    )
    return ET.tostring(root, encoding="unicode")


def _give_minimal_inertia(link) -> None:
    inertial = link.find("inertial")
    if inertial is None:
        inertial = ET.SubElement(link, "inertial")
    mass = inertial.find("mass")
    if mass is None:
        mass = ET.SubElement(inertial, "mass", {"value": "0"})
    inertia = inertial.find("inertia")
    if inertia is None:
        inertia = ET.SubElement(inertial, "inertia")
    if float(mass.get("value", "0")) <= MASSLESS_MASS:
        mass.set("value", repr(MASSLESS_MASS))
    values = {k: float(inertia.get(k, "0")) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
    if not any(values.values()):
        for k in ("ixx", "iyy", "izz"):
            inertia.set(k, repr(MASSLESS_INERTIA))
        for k in ("ixy", "ixz", "iyz"):
            inertia.set(k, "0")


def locked_joint_names(robot: Robot) -> list[str]:
    """Joints the robot's loader locked (``spec['lock_joints']``)."""
    return list((robot.spec or {}).get("lock_joints") or [])


class MuJoCoDynamics(Dynamics):
    """H, C, g, inverse and forward dynamics of a :class:`Robot` computed by MuJoCo.

    ``robot``: the robot (its URDF is found from :attr:`Robot.spec`, or given
    as ``urdf``); ``armature``: per-joint reflected rotor inertia (default:
    the Pinocchio model's). Owns one ``MjData``: not thread-safe.
    """

    def __init__(self, robot: Robot, *, urdf: str | None = None, armature=None):
        mj = _require_mujoco()
        self.robot = robot
        self.joint_names = list(robot.joint_names)
        text = robot_urdf_text(robot) if urdf is None else urdf
        xml = mujoco_urdf(text, locked_joints=locked_joint_names(robot))
        try:
            self.mj_model = mj.MjModel.from_xml_string(xml)
        except Exception as exc:
            raise ValueError(f"MuJoCo cannot compile the URDF of {robot.name!r}: {exc}") from None
        m = self.mj_model
        names = [m.joint(i).name for i in range(m.njnt)]
        if sorted(names) != sorted(self.joint_names):
            raise ValueError(
                f"MuJoCo's joints {names} differ from the robot's {self.joint_names}"
            )
        # MuJoCo's dof (and qpos) index of each joint in Pinocchio's order.
        self._index = np.array([int(m.jnt_dofadr[m.joint(name).id]) for name in self.joint_names])
        qpos_index = np.array([int(m.jnt_qposadr[m.joint(name).id]) for name in self.joint_names])
        if m.nq != m.nv or not np.array_equal(qpos_index, self._index):
            raise ValueError("the MuJoCo model needs one coordinate per degree of freedom")
        m.opt.gravity[:] = robot.gravity
        m.opt.disableflags |= (
            int(mj.mjtDisableBit.mjDSBL_CONSTRAINT)
            | int(mj.mjtDisableBit.mjDSBL_CONTACT)
            | int(mj.mjtDisableBit.mjDSBL_LIMIT)
            | int(mj.mjtDisableBit.mjDSBL_SPRING)
            | int(mj.mjtDisableBit.mjDSBL_DAMPER)
            | int(mj.mjtDisableBit.mjDSBL_FRICTIONLOSS)
        )
        m.dof_damping[:] = 0.0
        m.dof_frictionloss[:] = 0.0
        m.jnt_stiffness[:] = 0.0
        m.jnt_limited[:] = 0
        arm = np.asarray(robot.model.armature if armature is None else armature, dtype=float)
        m.dof_armature[:] = 0.0
        m.dof_armature[self._index] = np.broadcast_to(arm, (self.n,))
        self._armature = np.array(np.broadcast_to(arm, (self.n,)), dtype=float)
        self.data = mj.MjData(m)
        self._M = np.zeros((m.nv, m.nv))
        self._mj = mj

    @property
    def rotor_armature(self) -> np.ndarray:
        """The armature MuJoCo adds to the joints' inertia [kg m² or kg], shape (n,)."""
        return self._armature.copy()

    @property
    def gravity_vector(self) -> np.ndarray:
        """The model's gravity [m/s^2], shape (3,)."""
        return np.array(self.mj_model.opt.gravity)

    # -- helpers ------------------------------------------------------------------------
    def _set(self, q, dq) -> None:
        d = self.data
        d.qpos[self._index] = q
        d.qvel[self._index] = dq
        d.qfrc_applied[:] = 0.0

    def _bias(self) -> np.ndarray:
        """``qfrc_bias`` (model order) for the state set in ``data`` (positions computed)."""
        self._mj.mj_fwdVelocity(self.mj_model, self.data)
        return np.array(self.data.qfrc_bias[self._index])

    def _full_inertia(self) -> np.ndarray:
        mj = self._mj
        try:
            mj.mj_fullM(self.mj_model, self.data, self._M)
        except TypeError:  # MuJoCo < 4: mj_fullM(m, dst, qM)
            mj.mj_fullM(self.mj_model, self._M, self.data.qM)
        return self._M[np.ix_(self._index, self._index)].copy()

    # -- stepping (a simulated robot, adaptive_rfpt.realtime.mujoco_robot) ---------------
    def place(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Put ``data`` at ``q, dq`` (n,) with no force applied (``mj_forward``)."""
        self._set(q, dq)
        self._mj.mj_forward(self.mj_model, self.data)

    def advance(self, steps: int) -> None:
        """Integrate ``data`` by ``steps`` MuJoCo steps (``opt.timestep`` each) with
        its ``qfrc_applied`` held."""
        step, m, d = self._mj.mj_step, self.mj_model, self.data
        for _ in range(steps):
            step(m, d)

    # -- the interface ------------------------------------------------------------------
    def inertia(self, q: np.ndarray) -> np.ndarray:
        self._set(q, 0.0)
        self._mj.mj_fwdPosition(self.mj_model, self.data)
        return self._full_inertia()

    def nonlinear_effects(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """``C(q, dq) dq + g(q)`` = MuJoCo's ``qfrc_bias``, shape (n,)."""
        self._set(q, dq)
        self._mj.mj_fwdPosition(self.mj_model, self.data)
        return self._bias()

    def gravity(self, q: np.ndarray) -> np.ndarray:
        return self.nonlinear_effects(q, np.zeros(self.n))

    def coriolis(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        dq = np.asarray(dq, dtype=float)
        self._set(q, 0.0)
        self._mj.mj_fwdPosition(self.mj_model, self.data)
        d, idx = self.data, self._index

        def quadratic(x):
            d.qvel[idx] = x
            return self._bias()

        g = quadratic(np.zeros(self.n))
        n_dq = quadratic(dq) - g
        C = np.empty((self.n, self.n))
        eye = np.eye(self.n)
        for j in range(self.n):
            C[:, j] = 0.5 * ((quadratic(dq + eye[j]) - g) - n_dq - (quadratic(eye[j]) - g))
        return C

    def inverse_dynamics(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        self._set(q, dq)
        self.data.qacc[self._index] = ddq
        self._mj.mj_inverse(self.mj_model, self.data)
        return np.array(self.data.qfrc_inverse[self._index])

    def forward_dynamics(self, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> np.ndarray:
        self._set(q, dq)
        self.data.qfrc_applied[self._index] = tau
        self._mj.mj_forward(self.mj_model, self.data)
        ddq = np.array(self.data.qacc[self._index])
        if not np.all(np.isfinite(ddq)):
            raise SingularInertiaError(
                f"MuJoCo's forward dynamics is not finite at q={np.asarray(q)}, "
                f"dq={np.asarray(dq)}, tau={np.asarray(tau)}"
            )
        return ddq


__all__ = [
    "MASSLESS_INERTIA",
    "MASSLESS_MASS",
    "MuJoCoDynamics",
    "MuJoCoUnavailableError",
    "mujoco_urdf",
    "robot_urdf_text",
]
