"""Continuous (unbounded revolute) joints, represented by their angle.

Pinocchio stores the configuration of a continuous joint as ``(cos θ, sin θ)``
(``nq = 2``, ``nv = 1``). adaptive_rfpt keeps one number per degree of
freedom everywhere (state, errors, trajectories, parameter spaces), so the
loader rebuilds such a model with an ordinary revolute joint in place of each
continuous one (:func:`with_revolute_joints`): same axis, placement, parent,
inertia, effort, velocity, friction, damping and armature, and no position
limits (``±inf``). Joint and frame ids do not change, so the visual geometry
stays valid.

The state advances as ``pin.integrate`` would, errors are angle differences:
``q_{n+1} = q_n + δt dq_n`` on the angle is exactly what ``pin.integrate`` does
on ``(cos θ, sin θ)`` of the original model; ``pin.difference`` of the
original model is the same angle difference wrapped to ``(-π, π]``, while
adaptive_rfpt's errors ``qN − q`` are not wrapped (a joint one turn behind
its reference has an error of 2π, and the controller drives it back a full
turn). :func:`angles_to_configuration` and :func:`configuration_to_angles`
convert between the two representations, e.g. to hand a state to code that
uses the original Pinocchio model.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

#: Pinocchio's unbounded revolute joints (``nq = 2``, ``nv = 1``).
UNBOUNDED_REVOLUTE = frozenset(
    {"JointModelRUBX", "JointModelRUBY", "JointModelRUBZ", "JointModelRevoluteUnboundedUnaligned"}
)
#: Joints whose configuration is one number that ``q + δt dq`` advances.
ONE_COORDINATE = frozenset(
    {
        "JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned",
        "JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned",
    }
)
_ALIGNED = {"JointModelRUBX": pin.JointModelRX, "JointModelRUBY": pin.JointModelRY,
            "JointModelRUBZ": pin.JointModelRZ}


def unbounded_joint_ids(model) -> list[int]:
    """Ids of the continuous (unbounded revolute) joints of ``model``."""
    return [i for i in range(1, model.njoints) if model.joints[i].shortname() in UNBOUNDED_REVOLUTE]


def _revolute_like(joint):
    """The bounded revolute joint model with the axis of an unbounded one."""
    kind = joint.shortname()
    if kind in _ALIGNED:
        return _ALIGNED[kind]()
    data = joint.createData()
    joint.calc(data, np.array([1.0, 0.0]))
    axis = np.array(data.S).reshape(6)[3:]  # angular part of the motion subspace
    return pin.JointModelRevoluteUnaligned(axis / np.linalg.norm(axis))


def with_revolute_joints(model) -> tuple[object, list[str]]:
    """``model`` with each continuous joint replaced by a revolute joint
    without position limits, and the names of the joints replaced.

    Returns ``(model, names)``; ``model`` itself when it has no continuous
    joint. Every joint of ``model`` must be revolute, prismatic or
    continuous. Every other field that Pinocchio keeps per joint or per
    degree of freedom is copied (limits, friction, damping, armature, rotor
    data, inertias, frames, reference configurations converted to angles).
    """
    others = [str(model.names[i]) for i in range(1, model.njoints)
              if model.joints[i].shortname() not in ONE_COORDINATE | UNBOUNDED_REVOLUTE]
    if others:
        raise ValueError(f"joints {others} are neither revolute, prismatic nor continuous")
    unbounded = set(unbounded_joint_ids(model))
    if not unbounded:
        return model, []
    new = pin.Model()
    new.name = model.name
    new.gravity = model.gravity
    for i in range(1, model.njoints):
        joint = model.joints[i]
        iq, nq, iv, nv = joint.idx_q, joint.nq, joint.idx_v, joint.nv
        if i in unbounded:
            joint_model = _revolute_like(joint)
            lower, upper, margin = np.array([-np.inf]), np.array([np.inf]), np.zeros(1)
        else:
            joint_model = joint
            lower = np.array(model.lowerPositionLimit[iq:iq + nq])
            upper = np.array(model.upperPositionLimit[iq:iq + nq])
            margin = np.array(model.positionLimitMargin[iq:iq + nq])
        dof = slice(iv, iv + nv)
        new_id = new.addJoint(
            int(model.parents[i]), joint_model, model.jointPlacements[i], str(model.names[i]),
            np.array(model.lowerEffortLimit[dof]), np.array(model.upperEffortLimit[dof]),
            np.array(model.lowerVelocityLimit[dof]), np.array(model.upperVelocityLimit[dof]),
            lower, upper, margin,
            np.array(model.lowerDryFrictionLimit[dof]), np.array(model.upperDryFrictionLimit[dof]),
            np.array(model.damping[dof]),
        )
        assert new_id == i, (new_id, i)  # parents come before children: ids are kept
        new.inertias[i] = model.inertias[i]
    for name in ("armature", "rotorInertia", "rotorGearRatio"):
        setattr(new, name, np.array(getattr(model, name)))
    for k in range(1, len(model.frames)):
        # append_inertia=False: the frames' inertias are already in the bodies.
        new.addFrame(pin.Frame(model.frames[k]), False)
    for entry in model.referenceConfigurations:
        new.referenceConfigurations[entry.key()] = configuration_to_angles(model, entry.data())
    return new, [str(model.names[i]) for i in sorted(unbounded)]


def angles_to_configuration(original, q) -> np.ndarray:
    """The configuration of the ``original`` Pinocchio model (``(cos θ, sin θ)``
    per continuous joint) of angles ``q``, shape (nv,) -> (nq,)."""
    q = np.asarray(q, dtype=float).reshape(original.nv)
    out = np.empty(original.nq)
    for i in range(1, original.njoints):
        joint = original.joints[i]
        if joint.shortname() in UNBOUNDED_REVOLUTE:
            angle = q[joint.idx_v]
            out[joint.idx_q], out[joint.idx_q + 1] = math.cos(angle), math.sin(angle)
        else:
            out[joint.idx_q:joint.idx_q + joint.nq] = q[joint.idx_v:joint.idx_v + joint.nv]
    return out


def configuration_to_angles(original, q) -> np.ndarray:
    """Angles (in ``(-π, π]`` for continuous joints) of a configuration of the
    ``original`` Pinocchio model, shape (nq,) -> (nv,)."""
    q = np.asarray(q, dtype=float).reshape(original.nq)
    out = np.empty(original.nv)
    for i in range(1, original.njoints):
        joint = original.joints[i]
        if joint.shortname() in UNBOUNDED_REVOLUTE:
            out[joint.idx_v] = math.atan2(q[joint.idx_q + 1], q[joint.idx_q])
        else:
            out[joint.idx_v:joint.idx_v + joint.nv] = q[joint.idx_q:joint.idx_q + joint.nq]
    return out


__all__ = [
    "ONE_COORDINATE",
    "UNBOUNDED_REVOLUTE",
    "angles_to_configuration",
    "configuration_to_angles",
    "unbounded_joint_ids",
    "with_revolute_joints",
]
