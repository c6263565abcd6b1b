"""``identified.urdf``: the robot's URDF with identified inertials and joint friction.

Each moving joint's child link gets the link parameters ``φ`` of that joint
(Pinocchio's: inertia about the joint frame, which is the child link's
frame) as an ``<inertial>`` (mass, centre of mass, inertia about it); links
fixed to it (which Pinocchio merges into its body) lose their ``<inertial>``
so the total stays ``φ``. Joints the loader locked become ``fixed`` (locked at
0, the joint's origin). Each joint with friction estimates gets
``<dynamics damping="F_v" friction="F_c"/>`` [N m s/rad, N m] (Pinocchio's
``model.damping`` and ``model.friction``; MuJoCo's damping and friction loss).
Armature is not a URDF quantity: it stays in ``parameters.toml``.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence

import numpy as np


def link_inertial(phi: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """``(mass, c, I_c)`` of one link's ``φ`` (10,): the centre of mass [m] and the
    rotational inertia about it [kg m²] (3, 3)."""
    m = float(phi[0])
    ixx, ixy, iyy, ixz, iyz, izz = phi[4:10]
    inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    if m <= 0.0:
        return 0.0, np.zeros(3), inertia
    c = np.asarray(phi[1:4], dtype=float) / m
    return m, c, inertia - m * (float(c @ c) * np.eye(3) - np.outer(c, c))


def _number(x: float) -> str:
    return repr(float(x))


def _set_inertial(link: ET.Element, phi: np.ndarray) -> None:
    for old in link.findall("inertial"):
        link.remove(old)
    m, c, inertia = link_inertial(phi)
    inertial = ET.Element("inertial")
    ET.SubElement(inertial, "origin", {"xyz": " ".join(_number(x) for x in c), "rpy": "0 0 0"})
    ET.SubElement(inertial, "mass", {"value": _number(m)})
    keys = {"ixx": (0, 0), "ixy": (0, 1), "ixz": (0, 2), "iyy": (1, 1), "iyz": (1, 2),
            "izz": (2, 2)}
    ET.SubElement(inertial, "inertia", {k: _number(inertia[i, j]) for k, (i, j) in keys.items()})
    link.insert(0, inertial)


def identified_urdf(text: str, joint_names: Sequence[str], phi: np.ndarray, *,
                    friction: Mapping[str, tuple[float, float]] | None = None,
                    locked_joints: Sequence[str] = (), name_suffix: str = "_identified") -> str:
    """The URDF ``text`` with the link parameters ``phi`` (10 n,) of the moving
    ``joint_names`` (model order) and ``friction`` (joint -> ``(F_v, F_c)``)."""
    root = ET.fromstring(text)
    locked = set(locked_joints)
    joints = {j.get("name"): j for j in root.findall("joint")}
    links = {link.get("name"): link for link in root.findall("link")}
    for name in locked:
        joint = joints.get(name)
        if joint is not None:
            joint.set("type", "fixed")
            for tag in ("limit", "axis", "dynamics", "mimic", "safety_controller"):
                for child in joint.findall(tag):
                    joint.remove(child)
    fixed_children: dict[str, list[str]] = {}
    for joint in root.findall("joint"):
        if joint.get("type") == "fixed":
            parent, child = joint.find("parent"), joint.find("child")
            if parent is not None and child is not None:
                fixed_children.setdefault(parent.get("link"), []).append(child.get("link"))
    phi = np.asarray(phi, dtype=float).reshape(len(joint_names), 10)
    for k, name in enumerate(joint_names):
        joint = joints.get(name)
        if joint is None:
            raise ValueError(f"the URDF has no joint {name!r}")
        child = joint.find("child").get("link")
        _set_inertial(links[child], phi[k])
        stack = list(fixed_children.get(child, []))
        while stack:  # links fixed to this one: merged into φ by Pinocchio
            attached = stack.pop()
            for old in links[attached].findall("inertial"):
                links[attached].remove(old)
            stack.extend(fixed_children.get(attached, []))
        if friction and name in friction:
            for old in joint.findall("dynamics"):
                joint.remove(old)
            viscous, coulomb = friction[name]
            ET.SubElement(joint, "dynamics", {"damping": _number(viscous),
                                              "friction": _number(coulomb)})
    root.set("name", f"{root.get('name', 'robot')}{name_suffix}")
    ET.indent(root)
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


__all__ = ["identified_urdf", "link_inertial"]
