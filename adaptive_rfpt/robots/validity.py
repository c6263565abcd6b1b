"""Physical checks of a loaded model: invalid links and physically dubious ones.

:func:`model_problems` inspects a Pinocchio model (revolute and prismatic
joints) and returns two lists of messages, each naming the link (and the
joint that moves it) and the fix:

- *invalid* (the loader refuses the robot): a mass, centre of mass or
  inertia that is not finite or absurdly large (:data:`MAX_MAGNITUDE`); a
  negative mass; a joint that moves nothing,
  so that ``H(q)`` is singular for every ``q`` (its link and every link after
  it without mass and inertia, e.g. links without ``<inertial>``; a
  prismatic joint that moves no mass; a last link whose inertia about a
  revolute joint's axis is zero, such as a point mass on the axis); a zero
  (or non-finite) joint axis.
- *dubious* (the loader warns with :class:`PhysicallyDubiousWarning`): a
  negative principal moment of inertia about the centre of mass, principal
  moments that break the triangle inequality ``I_a <= I_b + I_c``, a lower
  position limit above the upper one.

A massless link that carries others (the paper plant's beam) is valid.
Pinocchio merges links fixed to each other into one body; a message names
the body by the link its joint moves.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

#: Relative tolerance of the zero, eigenvalue and triangle-inequality tests
#: (relative to the trace of the rotational inertia).
RELATIVE_TOLERANCE = 1e-12

_REVOLUTE = ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned")
_PRISMATIC = ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned")
_AXES = {"X": np.array([1.0, 0.0, 0.0]), "Y": np.array([0.0, 1.0, 0.0]),
         "Z": np.array([0.0, 0.0, 1.0])}


#: The largest magnitudes taken in a link's <inertial> (beyond them the dynamics
#: overflow, as the scenario keys' limit of 1e12 guards against).
MAX_MAGNITUDE = {"mass": 1e12, "centre of mass": 1e6, "inertia": 1e12}
UNITS = {"mass": "kg", "centre of mass": "m", "inertia": "kg m^2"}


class PhysicallyDubiousWarning(UserWarning):
    """A loaded robot has a link or a joint that is physically dubious."""


def link_names(model) -> list[str]:
    """Name of the link each joint moves (its first body frame), index = joint id
    (entry 0: the universe)."""
    names = [str(model.names[i]) for i in range(model.njoints)]
    found = [False] * model.njoints
    for frame in model.frames:
        joint = int(frame.parentJoint)
        if frame.type == pin.FrameType.BODY and not found[joint] and joint > 0:
            names[joint], found[joint] = str(frame.name), True
    return names


def joint_axis(joint) -> np.ndarray | None:
    """Unit-free axis of a revolute or prismatic joint model, shape (3,)."""
    kind = joint.shortname()
    if kind in _REVOLUTE[:3] or kind in _PRISMATIC[:3]:
        return _AXES[kind[-1]]
    if kind in (_REVOLUTE[3], _PRISMATIC[3]):
        return np.array(joint.extract().axis, dtype=float)
    return None


def model_problems(model) -> tuple[list[str], list[str]]:
    """``(invalid, dubious)`` messages for ``model``, whose joints have one
    coordinate each (revolute or prismatic; see the module documentation)."""
    invalid: list[str] = []
    dubious: list[str] = []
    links = link_names(model)
    covered: set[int] = set()
    for i in range(1, model.njoints):
        joint_name = str(model.names[i])
        where = f"link {links[i]!r} (moved by joint {joint_name!r})"
        inertia = model.inertias[i]
        mass, lever, rotational = (float(inertia.mass), np.array(inertia.lever),
                                   np.array(inertia.inertia))
        if not (np.isfinite(mass) and np.all(np.isfinite(lever))
                and np.all(np.isfinite(rotational))):
            invalid.append(f"{where} has a mass, centre of mass or inertia that is not finite "
                           f"(mass {mass!r}): give its <inertial> finite values")
            continue
        if mass < 0.0:
            invalid.append(f"{where} has the negative mass {mass!r} kg: a mass is >= 0")
            continue
        largest = {"mass": mass, "centre of mass": float(np.max(np.abs(lever))),
                   "inertia": float(np.max(np.abs(rotational)))}
        absurd = [f"{what} {value:.3g} {UNITS[what]}" for what, value in largest.items()
                  if value > MAX_MAGNITUDE[what]]
        if absurd:
            invalid.append(f"{where} has an absurd {', '.join(absurd)} (the limits: "
                           + ", ".join(f"{what} {MAX_MAGNITUDE[what]:g} {UNITS[what]}"
                                       for what in MAX_MAGNITUDE)
                           + "): fix its <inertial>")
            continue
        axis = joint_axis(model.joints[i])
        if axis is not None and not (np.all(np.isfinite(axis)) and np.linalg.norm(axis) > 0.0):
            invalid.append(f"joint {joint_name!r} has the axis {axis.tolist()}: give its <axis "
                           "xyz> a non-zero direction")
            continue
        moving = None if i in covered else _moves_something(model, i, axis)
        if moving is not None:
            invalid.append(_moves_nothing_message(model, i, links, moving))
            if moving == NO_INERTIA:  # one message for the whole massless subtree
                covered.update(int(k) for k in model.subtrees[i])
        dubious.extend(_inertia_doubts(where, mass, rotational))
        k = model.joints[i].idx_q
        lower, upper = float(model.lowerPositionLimit[k]), float(model.upperPositionLimit[k])
        if np.isfinite(lower) and np.isfinite(upper) and lower > upper:
            dubious.append(f"joint {joint_name!r} has its lower position limit {lower:g} above "
                           f"its upper limit {upper:g}: swap them in the URDF's <limit>")
    return invalid, dubious


#: The reason of :func:`_moves_something` for a subtree without mass and inertia.
NO_INERTIA = "no mass and no inertia (a missing or zero <inertial>)"


def _moves_nothing_message(model, i: int, links: list[str], reason: str) -> str:
    """The message for joint ``i`` that moves nothing; a massless subtree of several
    joints is one message that counts them."""
    joint = str(model.names[i])
    subtree = [int(k) for k in model.subtrees[i]]
    if reason != NO_INERTIA:
        return (f"joint {joint!r} moves nothing: {reason}, so the inertia matrix H is "
                f"singular: give link {links[i]!r} an <inertial> with a positive mass (and "
                f"inertia), or make the joint fixed, or lock it (lock_joints = [{joint!r}])")
    if len(subtree) == 1:
        return (f"joint {joint!r} moves nothing: its link has {reason}, so the inertia "
                f"matrix H is singular: give link {links[i]!r} an <inertial> with a positive "
                f"mass (and inertia), or make the joint fixed, or lock it "
                f"(lock_joints = [{joint!r}])")
    names = [str(model.names[k]) for k in subtree]
    shown = ", ".join(names[:6]) + (", ..." if len(names) > 6 else "")
    return (f"joint {joint!r} moves nothing: its link and every link after it have {reason}; "
            f"{len(names)} joints move nothing ({shown}), so the inertia matrix H is singular: "
            "give these links an <inertial> with a positive mass (and inertia), or lock the "
            "joints (lock_joints)")


def _moves_something(model, i: int, axis) -> str | None:
    """Why joint ``i`` moves nothing (None if it moves some inertia)."""
    subtree = list(model.subtrees[i])
    inertias = [model.inertias[k] for k in subtree]
    total_mass = sum(float(x.mass) for x in inertias)
    if total_mass <= 0.0 and not any(np.any(np.array(x.inertia)) for x in inertias):
        return NO_INERTIA
    kind = model.joints[i].shortname()
    if kind in _PRISMATIC and total_mass <= 0.0:
        return "it slides links without mass"
    if kind in _REVOLUTE and len(subtree) == 1:
        inertia = inertias[0]
        c, m = np.array(inertia.lever), float(inertia.mass)
        about_origin = np.array(inertia.inertia) + m * (c @ c * np.eye(3) - np.outer(c, c))
        a = axis / np.linalg.norm(axis)
        if a @ about_origin @ a <= RELATIVE_TOLERANCE * np.trace(about_origin):
            return "its last link has no inertia about the joint's axis"
    return None


def _inertia_doubts(where: str, mass: float, rotational: np.ndarray) -> list[str]:
    if mass == 0.0 and not np.any(rotational):
        return []  # a massless link (e.g. the paper plant's beam)
    moments = np.linalg.eigvalsh(0.5 * (rotational + rotational.T))
    slack = RELATIVE_TOLERANCE * max(float(np.abs(moments).sum()), np.finfo(float).tiny)
    shown = np.array2string(moments, precision=4)
    if moments[0] < -slack:
        return [f"{where} has a negative principal moment of inertia ({shown} kg m^2 about "
                "its centre of mass): check the <inertia> of the URDF"]
    if moments[2] > moments[0] + moments[1] + slack:
        return [f"{where} has principal moments of inertia {shown} kg m^2 that break the "
                "triangle inequality I_a <= I_b + I_c of a rigid body: check the <inertia> "
                "of the URDF"]
    return []


__all__ = [
    "RELATIVE_TOLERANCE",
    "PhysicallyDubiousWarning",
    "joint_axis",
    "link_names",
    "model_problems",
]
